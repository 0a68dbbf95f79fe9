"""Design optimisation: layouts, the differentiable objective, the optax loop, the paper demo."""

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest
from jax.test_util import check_grads

import gsp_jax
from gsp_jax import PAPER_EXTERNAL_WRENCH, internal

#: Relative agreement of the optimiser's own figures with a fresh evaluation: the same
#: arithmetic on a platform rebuilt from its file, so rounding only.
FRESH_RTOL = 1e-9

HOME = jnp.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def _rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_semi_regular_layout_geometry():
    layout = gsp_jax.SemiRegularLayout(*map(jnp.asarray, (2.0, 1.0, 0.2, 0.3, 1.5)))
    base, plat = layout.anchors(jnp.asarray(2.0))
    np.testing.assert_allclose(np.linalg.norm(base[:, :2], axis=1), 2.0, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(plat[:, :2], axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(base[:, 2], 0.5, rtol=1e-14)  # home_z - height
    np.testing.assert_allclose(plat[:, 2], 0.0, atol=1e-15)
    ang_b = np.arctan2(base[:, 1], base[:, 0])
    np.testing.assert_allclose(ang_b[1] - ang_b[0], 0.4, rtol=1e-12)  # a base pair
    ang_p = np.arctan2(plat[:, 1], plat[:, 0])
    np.testing.assert_allclose(ang_p[2] - ang_p[1], 0.6, rtol=1e-12)  # a platform pair
    same = gsp_jax.semi_regular_platform(2.0, 1.0, 0.2, 0.3)
    np.testing.assert_allclose(same.platform_anchors, plat, atol=1e-15)


def test_cubic_layout_is_the_cubic_configuration():
    """Legs along three mutually orthogonal directions, two legs each; at the home pose with
    the cube centre on the axis, sum u uᵀ = 2 I (translational stiffness 2k of unit legs)."""
    layout = gsp_jax.CubicLayout(jnp.asarray(1.2), jnp.array([0.0, 0.0, 0.3]), jnp.asarray(0.8))
    home_z = 1.0
    base, plat = layout.anchors(jnp.asarray(home_z))
    np.testing.assert_allclose(base[:, 2], home_z - 0.8, atol=1e-14)
    np.testing.assert_allclose(plat[:, 2], 0.0, atol=1e-14)
    legs = np.asarray(plat) + np.array([0, 0, home_z]) - np.asarray(base)
    u = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    dots = np.abs(u @ u.T)
    np.testing.assert_allclose(dots, np.round(dots), atol=1e-12)  # 0 or 1
    assert np.sum(np.round(dots)) == 12  # each direction shared by exactly two legs
    np.testing.assert_allclose(u.T @ u, 2 * np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(legs, axis=1), np.linalg.norm(legs[0]), rtol=1e-12)
    # Each leg lies on a cube edge line: its direction is a cube axis, at 35.26° elevation.
    np.testing.assert_allclose(u[:, 2], 1 / np.sqrt(3), rtol=1e-12)


def test_symmetric_layout_is_three_fold():
    layout = gsp_jax.SymmetricLayout.from_platform(gsp_jax.paper_platform())
    base, plat = (np.asarray(x) for x in layout.anchors(0.0))
    turn = _rot_z(2 * np.pi / 3)
    np.testing.assert_allclose(base[2:4], base[0:2] @ turn.T, atol=1e-14)
    np.testing.assert_allclose(plat[4:6], plat[2:4] @ turn.T, atol=1e-14)
    np.testing.assert_allclose(base[:2], gsp_jax.paper_platform().base_anchors[:2])


def test_initial_layouts_match_the_platform(paper):
    home_z = 2.8
    for kind in gsp_jax.LAYOUTS:
        layout = gsp_jax.initial_layout(kind, paper, home_z)
        platform = gsp_jax.layout_platform(layout, paper, home_z)
        base_r = np.linalg.norm(platform.base_anchors[:, :2], axis=1)
        plat_r = np.linalg.norm(platform.platform_anchors[:, :2], axis=1)
        if kind != "cubic":  # the cube's base radius follows from its height
            np.testing.assert_allclose(base_r.mean(), 2.0, rtol=1e-3)
        np.testing.assert_allclose(plat_r.mean(), 1.6, rtol=1e-3)
    with pytest.raises(ValueError, match="layout: expected one of"):
        gsp_jax.initial_layout("hexagonal", paper, home_z)


def test_smooth_max_bounds():
    x = jnp.array([0.3, 2.0, 1.9, -4.0])
    for T in (1.0, 0.1, 0.01):
        s = gsp_jax.smooth_max(x, T)
        assert 2.0 <= s <= 2.0 + T * np.log(x.size) + 1e-15
    np.testing.assert_allclose(gsp_jax.smooth_max(x, 1e-3), 2.0, atol=1e-12)


def _small_problem(platform, samples=4):
    track = gsp_jax.fit_spline(
        jnp.array([0.0, 1.0, 2.0]),
        jnp.array(
            [
                [0.0, 0.0, 1.0, 0.0, 0.1, 0.0],
                [0.1, -0.05, 1.1, 0.2, 0.2, -0.1],
                [-0.05, 0.04, 1.05, 0.1, 0.15, 0.05],
            ]
        ),
    )
    # No state at the symmetric home pose: there the condition number of a symmetric design is
    # not differentiable (its extreme singular values are repeated).
    offset = jnp.array([0.02, -0.01, 0.03, 0.1, 0.05, -0.05])
    return gsp_jax.design_problem(
        platform, track, samples_per_interval=samples, poses=(HOME + offset)[None]
    )


LAYOUT_CASES = {
    "semi-regular": lambda p: gsp_jax.SemiRegularLayout(
        *map(jnp.asarray, (2.0, 1.0, 0.2, 0.3, 1.0))
    ),
    "cubic": lambda p: gsp_jax.CubicLayout(
        jnp.asarray(1.5), jnp.array([0.05, -0.02, 0.1]), jnp.asarray(1.0)
    ),
    "free": gsp_jax.FreeLayout.from_platform,
    "symmetric": gsp_jax.SymmetricLayout.from_platform,
}


@pytest.mark.parametrize("kind", sorted(LAYOUT_CASES))
def test_objective_gradients(kind):
    """check_grads (forward and reverse, against finite differences) of the full objective:
    condition, peak and RMS force terms and active stroke, spacing and size penalties."""
    platform = gsp_jax.semi_regular_platform(
        1.8, 1.0, 0.25, 0.35, mass=20.0, leg_min=0.9, leg_max=1.6
    )
    layout = LAYOUT_CASES[kind](platform)
    problem = _small_problem(platform)
    objective = gsp_jax.DesignObjective(
        peak_force_weight=0.5,
        rms_force_weight=0.3,
        temperature=0.2,
        min_spacing=0.45,  # active for the pairs 0.4-0.7 m apart
        base_radius=(1.0, 1.7),  # active: the base anchors sit at 1.8 m (semi-regular)
        platform_radius=(0.5, 1.5),
        stroke_margin=0.02,
    )

    @jax.jit
    def f(lay):
        return gsp_jax.design_objective(lay, problem, objective)

    assert np.isfinite(f(layout))  # the program check_grads compiles anyway
    # eps 1e-6: the squared-hinge penalties are C1 only, so differences converge as O(eps).
    check_grads(f, (layout,), order=1, modes=("fwd", "rev"), atol=1e-5, rtol=1e-5, eps=1e-6)


def test_objective_gradient_near_singularity(paper):
    """Near the paper's point 4 the log condition number is steep but its gradient is still
    the derivative: central differences agree to 1e-4 relative."""
    problem = gsp_jax.design_problem(paper, poses=gsp_jax.paper_poses()[3:4] + 1e-4)
    objective = gsp_jax.DesignObjective(min_spacing=0.0)
    layout = gsp_jax.FreeLayout.from_platform(paper)
    terms = jax.jit(lambda lay: gsp_jax.design_terms(lay, problem, objective))

    def f(lay):
        return terms(lay).objective

    assert terms(layout).worst_condition > 1e4
    grad = jax.grad(f)(layout)
    direction = jax.tree_util.tree_map(
        lambda x: jax.random.normal(jax.random.key(3), x.shape, x.dtype), layout
    )
    h = 1e-9
    plus, minus = (
        f(jax.tree_util.tree_map(lambda x, d, s=s: x + s * h * d, layout, direction))
        for s in (1, -1)
    )
    fd = (plus - minus) / (2 * h)
    analytic = sum(jnp.vdot(g, d) for g, d in zip(grad, direction, strict=True))
    np.testing.assert_allclose(analytic, fd, rtol=1e-4)


@pytest.fixture(scope="module")
def paper_run():
    """The demo at small size: the paper's layout and track, free anchors."""
    platform = gsp_jax.paper_platform()
    problem = gsp_jax.design_problem(
        platform,
        gsp_jax.paper_track(),
        samples_per_interval=10,
        external_wrench=PAPER_EXTERNAL_WRENCH,
    )
    objective = gsp_jax.DesignObjective(
        peak_force_weight=0.1,
        min_spacing=0.3,
        stroke_margin=0.05,
        base_radius=(1.0, 2.5),
        platform_radius=(0.8, 2.0),
        base_height=(-0.1, 0.1),
        platform_height=(-0.1, 0.1),
    )
    layout = gsp_jax.FreeLayout.from_platform(platform)
    optimiser = gsp_jax.Optimiser(learning_rate=0.02, steps=150)
    result = gsp_jax.optimise_design(problem, layout, objective, optimiser)
    return platform, problem, objective, result


def test_paper_layout_is_moved_clear_of_singularity(paper_run):
    """The paper's layout is singular at point 4 (cond ~6e8, a knot, so in every sampling);
    after 150 steps the whole track, checked 20 times denser than optimised, stays below 10."""
    platform, problem, objective, result = paper_run
    assert result.initial.worst_condition[0] > 1e8
    check = gsp_jax.check_trajectory(
        result.platform,
        gsp_jax.paper_track(),
        samples_per_interval=200,
        external_wrench=PAPER_EXTERNAL_WRENCH,
    )
    after = float(np.max(check.analysis.condition_number))
    assert after < 10
    assert result.initial.worst_condition[0] / after > 1e7  # the stated improvement factor
    assert check.ok and not check.near_singular_intervals
    assert float(np.max(np.abs(check.analysis.forces))) < 200  # from 3e9 N before
    history = np.asarray(result.history.objective[:, 0])
    assert history[-1] < history[0] - 15  # log cond fell from ~20 to ~1
    assert history[0] > history[50] > history[100] > history[-1]


def test_constraints_hold_at_the_end(paper_run):
    platform, problem, objective, result = paper_run
    final = result.final
    assert float(final.stroke_violation) == 0
    np.testing.assert_array_less(platform.leg_min, final.leg_min_used)
    np.testing.assert_array_less(final.leg_max_used, platform.leg_max)
    # Exterior penalties allow a small excursion past a bound: within 2 % here.
    assert final.min_base_spacing > 0.98 * objective.min_spacing
    assert final.min_platform_spacing > 0.98 * objective.min_spacing
    for anchors, (low, high), (zlo, zhi) in [
        (result.platform.base_anchors, objective.base_radius, objective.base_height),
        (result.platform.platform_anchors, objective.platform_radius, objective.platform_height),
    ]:
        r = np.linalg.norm(np.asarray(anchors)[:, :2], axis=1)
        assert np.all(r > 0.98 * low) and np.all(r < 1.02 * high)
        z = np.asarray(anchors)[:, 2]
        assert np.all(z > zlo - 0.02 * (zhi - zlo)) and np.all(z < zhi + 0.02 * (zhi - zlo))


def test_fresh_evaluation_agrees_with_the_optimiser(paper_run, tmp_path):
    """Rebuild the optimised platform from its file and sweep the same states from scratch."""
    platform, problem, objective, result = paper_run
    path = tmp_path / "optimised.json"
    import json

    path.write_text(json.dumps(gsp_jax.platform_to_dict(result.platform)))
    fresh = gsp_jax.load_platform(path)
    analysis = gsp_jax.force_analysis(
        fresh, problem.rho, problem.rho_dot, problem.rho_ddot, external_wrench=PAPER_EXTERNAL_WRENCH
    )
    np.testing.assert_allclose(
        np.max(analysis.condition_number), result.final.worst_condition, rtol=FRESH_RTOL
    )
    np.testing.assert_allclose(
        np.max(np.abs(analysis.forces)), result.final.peak_force, rtol=FRESH_RTOL
    )
    np.testing.assert_allclose(
        np.min(analysis.leg_lengths, axis=0), result.final.leg_min_used, rtol=FRESH_RTOL
    )


def test_multi_start_is_reproducible_from_a_seed():
    platform = gsp_jax.semi_regular_platform(
        1.8, 1.0, 0.25, 0.35, mass=20.0, leg_min=0.8, leg_max=1.8
    )
    problem = _small_problem(platform)
    layout = gsp_jax.SymmetricLayout.from_platform(platform)
    optimiser = gsp_jax.Optimiser(steps=20)

    def run(seed):
        return gsp_jax.optimise_design(
            problem, layout, optimiser=optimiser, num_starts=3, seed=seed, chunk=10
        )

    a, b, c = run(1), run(1), run(2)
    # Another learning rate, schedule and objective weights: the same compiled step (their
    # numbers are arguments).
    compiled = internal.run_steps._cache_size()
    # 25 steps in chunks of 10: the last chunk of 5 runs the same program too.
    other = gsp_jax.Optimiser(learning_rate=0.003, steps=25, final_fraction=0.2, clip_norm=0.5)
    weights = gsp_jax.DesignObjective(condition_weight=0.5, penalty_weight=50.0, temperature=0.1)
    d = gsp_jax.optimise_design(
        problem, layout, weights, optimiser=other, num_starts=3, seed=1, chunk=10
    )
    assert internal.run_steps._cache_size() == compiled
    assert d.history.objective.shape == (25, 3)
    assert not np.allclose(d.final_layouts.base_pair, a.final_layouts.base_pair)
    for x, y in zip(a.final_layouts, b.final_layouts, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.allclose(a.start_layouts.base_pair[1], c.start_layouts.base_pair[1])
    np.testing.assert_array_equal(a.start_layouts.base_pair[0], layout.base_pair)  # start 0
    assert a.history.objective.shape == (20, 3)
    # The terms at the start and at the end come from the step program; a separate
    # evaluation of those layouts agrees to rounding (another program, other fusions).
    evaluate = jax.vmap(
        lambda lay: gsp_jax.evaluate_design(lay, problem, gsp_jax.DesignObjective())
    )
    for got, layouts in [(a.initial, a.start_layouts), (a.final_each, a.final_layouts)]:
        for x, y in zip(got, evaluate(layouts), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-300)
    assert a.final.objective == np.min(a.final_each.objective)
    assert np.all(a.history.objective[-1] < a.history.objective[0])


def test_objectives_differing_only_in_numbers_share_one_program():
    """The objective's numbers are arguments of the compiled evaluation: a second objective
    of the same shape compiles nothing, and gives what a program with its numbers as
    constants gives."""
    platform = gsp_jax.semi_regular_platform(
        1.8, 1.0, 0.25, 0.35, mass=20.0, leg_min=0.8, leg_max=1.8
    )
    problem = _small_problem(platform)
    layout = gsp_jax.SymmetricLayout.from_platform(platform)
    a = gsp_jax.DesignObjective(peak_force_weight=0.1, base_radius=(1.0, 3.0), min_spacing=0.05)
    b = gsp_jax.DesignObjective(
        condition_weight=2.0,
        peak_force_weight=0.3,
        rms_force_weight=0.05,
        temperature=0.1,
        stroke_margin=0.3,
        min_spacing=0.5,
        base_radius=(1.9, 2.0),
        penalty_weight=10.0,
        joint_margin=0.1,
        clearance_margin=0.2,
    )
    terms_a = gsp_jax.evaluate_design(layout, problem, a)
    compiled = internal.evaluate_program._cache_size()
    terms_b = gsp_jax.evaluate_design(layout, problem, b)
    assert internal.evaluate_program._cache_size() == compiled
    constants = jax.jit(gsp_jax.design_terms, static_argnums=2)(layout, problem, b)
    for got, expected in zip(terms_b, constants, strict=True):
        np.testing.assert_allclose(got, expected, rtol=1e-13)
    # b's temperature, weights and bounds were used, not a's nor the shape's defaults.
    assert terms_b.smooth_log_condition != terms_a.smooth_log_condition
    assert terms_b.penalty > 10 * terms_a.penalty
    parts = (terms_b.smooth_log_condition, terms_b.smooth_log_peak_force, terms_b.log_rms_force)
    total = 2.0 * parts[0] + 0.3 * parts[1] + 0.05 * parts[2] + 10.0 * terms_b.penalty
    np.testing.assert_allclose(terms_b.objective, total, rtol=1e-14)


def test_optimiser_is_optax_cosine_decayed_adam_with_clipping():
    """Its update, steps past the end of the schedule and a skipped non-finite gradient
    included, against the same chain built from optax's own cosine_decay_schedule."""
    numbers = dict(learning_rate=0.02, steps=7, final_fraction=0.1, clip_norm=0.5)
    ours = gsp_jax.Optimiser(**numbers).transformation()
    schedule = optax.cosine_decay_schedule(0.02, 7, alpha=0.1)
    chain = optax.chain(optax.clip_by_global_norm(0.5), optax.adam(schedule))
    reference = optax.apply_if_finite(chain, 10)
    params = {"a": jnp.array([0.3, -0.2]), "b": jnp.asarray(1.5)}

    @jax.jit
    def run(params):
        def step(carry, k):
            (p, state_ours), (q, state_ref) = carry
            gradient = {"a": jnp.array([jnp.sin(k), 2.0]) * k, "b": jnp.cos(k)}
            gradient = jax.tree.map(lambda g: jnp.where(k == 4.0, jnp.nan, g), gradient)
            u, state_ours = ours.update(gradient, state_ours, p)
            v, state_ref = reference.update(gradient, state_ref, q)
            return (
                (optax.apply_updates(p, u), state_ours),
                (optax.apply_updates(q, v), state_ref),
            ), (
                u,
                v,
            )

        carry = ((params, ours.init(params)), (params, reference.init(params)))
        return jax.lax.scan(step, carry, jnp.arange(12.0))[1]

    with jax.numpy_dtype_promotion("standard"):
        u, v = run(params)
    for x, y in zip(jax.tree.leaves(u), jax.tree.leaves(v), strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-15, atol=0)
    assert np.all(u["b"][4] == 0)  # the NaN step skipped
    for bad, match in [
        (dict(steps=0), "steps"),
        (dict(steps=2.5), "steps"),
        (dict(learning_rate=0.0), "learning_rate"),
        (dict(final_fraction=1.5), "final_fraction"),
        (dict(clip_norm=-1.0), "clip_norm"),
    ]:
        with pytest.raises(ValueError, match=match):
            gsp_jax.Optimiser(**bad)


@pytest.mark.parametrize("kind", ["semi-regular", "cubic"])
def test_parametric_layouts_improve(kind):
    platform = gsp_jax.paper_platform()
    problem = gsp_jax.design_problem(platform, gsp_jax.paper_track(), samples_per_interval=5)
    layout = gsp_jax.initial_layout(kind, platform, problem.home_z)
    objective = gsp_jax.DesignObjective(base_radius=(1.0, 3.0), platform_radius=(0.5, 2.0))
    result = gsp_jax.optimise_design(
        problem, layout, objective, gsp_jax.Optimiser(learning_rate=0.02, steps=60)
    )
    assert result.final.objective < result.initial.objective[0] - 0.1
    assert type(result.layout) is type(layout)


def test_bad_design_input(paper):
    with pytest.raises(ValueError, match="condition"):
        gsp_jax.DesignObjective(condition="spectral")
    with pytest.raises(ValueError, match="temperature"):
        gsp_jax.DesignObjective(temperature=0.0)
    with pytest.raises(ValueError, match="base_radius"):
        gsp_jax.DesignObjective(base_radius=(2.0, 1.0))
    with pytest.raises(ValueError, match="give a trajectory, poses, or both"):
        gsp_jax.design_problem(paper)
    with pytest.raises(ValueError, match="poses"):
        gsp_jax.design_problem(paper, poses=np.zeros((3, 5)))
    with pytest.raises(ValueError, match="poses"):
        gsp_jax.design_problem(paper, poses=np.full((2, 6), np.nan))
    problem = gsp_jax.design_problem(paper, poses=gsp_jax.paper_poses())
    with pytest.raises(ValueError, match="num_starts"):
        gsp_jax.optimise_design(problem, gsp_jax.FreeLayout.from_platform(paper), num_starts=0)
    with pytest.raises(ValueError, match="base_anchors"):  # a NaN layout, built eagerly
        gsp_jax.layout_platform(
            gsp_jax.FreeLayout(jnp.full((6, 3), jnp.nan), paper.platform_anchors), paper
        )
