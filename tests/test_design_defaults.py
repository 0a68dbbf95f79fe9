"""Scale-free design defaults and the optimiser's verdict: bounds from the start platform at
two scales, the optimiser stepping in units of the start's length, constraints judged from
the geometry, and `gsp-jax optimise` refusing to call a design optimised when it is not."""

import numpy as np
import pytest

import gsp_jax
from gsp_jax import default_objective
from gsp_jax.internal import constraint_report, least_spacing, verdict


def _desktop():
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3)
    return platform.replace(mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25)


@pytest.mark.parametrize("make", [gsp_jax.paper_platform, _desktop])
def test_default_bounds_are_fractions_of_the_start(make):
    platform = make()
    objective = default_objective(platform, peak_force_weight=0.1)
    pairs = [
        np.linalg.norm(p[i] - p[j])
        for p in (np.asarray(platform.base_anchors), np.asarray(platform.platform_anchors))
        for i in range(6)
        for j in range(i + 1, 6)
    ]
    assert least_spacing(platform) == pytest.approx(min(pairs), rel=1e-12)
    assert objective.min_spacing == pytest.approx(0.5 * min(pairs), rel=1e-12)
    stroke = np.min(np.asarray(platform.leg_max) - np.asarray(platform.leg_min))
    assert objective.stroke_margin == pytest.approx(0.01 * stroke, rel=1e-12)
    L = float(gsp_jax.characteristic_length(platform))
    z = np.asarray(platform.base_anchors)[:, 2]
    assert objective.base_height == pytest.approx((z.min() - 0.05 * L, z.max() + 0.05 * L))
    # The start meets every default bound it is judged on.
    summary = {"leg_min_used": platform.leg_min, "leg_max_used": platform.leg_max}
    summary["near_singular_intervals"] = []
    report = constraint_report(platform, objective, {**summary, "within_stroke": True})
    assert all(c["met"] for c in report.values()), report


def test_optimiser_steps_in_units_of_the_length_scale():
    """Adam in units of L with the learning rate divided by L takes the same steps as in
    metres (Adam is invariant to the parameters' scale, up to its epsilon)."""
    platform = gsp_jax.paper_platform()
    problem = gsp_jax.design_problem(
        platform, poses=gsp_jax.paper_poses()[1:4], external_wrench=gsp_jax.PAPER_EXTERNAL_WRENCH
    )
    layout = gsp_jax.FreeLayout.from_platform(platform)
    objective = gsp_jax.DesignObjective(peak_force_weight=0.1, min_spacing=0.3)
    L = float(gsp_jax.characteristic_length(platform))
    metres = gsp_jax.optimise_design(
        problem, layout, objective, gsp_jax.Optimiser(learning_rate=0.02, steps=10)
    )
    scaled = gsp_jax.optimise_design(
        problem,
        layout,
        objective,
        gsp_jax.Optimiser(learning_rate=0.02 / L, steps=10),
        length_scale=L,
    )
    moved = np.abs(np.asarray(metres.layout.base_anchors - layout.base_anchors)).max()
    assert moved > 0.05  # it did move, by metres
    np.testing.assert_allclose(scaled.layout.base_anchors, metres.layout.base_anchors, atol=1e-6)
    np.testing.assert_allclose(scaled.final.objective, metres.final.objective, rtol=1e-7)
    with pytest.raises(ValueError, match="length_scale"):
        gsp_jax.optimise_design(problem, layout, objective, length_scale=0.0)


def test_constraints_are_judged_from_the_geometry():
    platform = _desktop()
    objective = default_objective(platform, peak_force_weight=0.1)
    summary = {"leg_min_used": [0.16] * 6, "leg_max_used": [0.24] * 6, "within_stroke": True}
    summary["near_singular_intervals"] = []
    # Two platform anchors brought within the least spacing, one pushed past the radius bound.
    anchors = np.asarray(platform.platform_anchors).copy()
    anchors[1] = anchors[0] + [0.001, 0.0, 0.0]
    anchors[3, :2] *= 1.5
    broken = platform.replace(platform_anchors=anchors)
    report = constraint_report(broken, objective, summary)
    assert not report["anchor_spacing"]["met"] and not report["platform_radius"]["met"]
    assert report["base_radius"]["met"] and report["stroke"]["met"]
    terms = {"objective": {"start": 2.0, "final": 1.0}}
    assert verdict(terms, report) == (
        False,
        "the best design breaks anchor_spacing, platform_radius",
    )
    good = constraint_report(platform, objective, summary)
    assert verdict(terms, good)[0]
    same = {"objective": {"start": 2.0, "final": 2.0}}
    assert verdict(same, good) == (False, "no design beats the start's objective (2 >= 2)")
    out = constraint_report(platform, objective, {**summary, "within_stroke": False})
    assert not out["stroke"]["met"]


def test_objective_forces_include_legs_and_friction():
    """The design objective's forces are force_analysis's with the same legs and friction,
    state by state; heavy legs and the friction each change the peak-force term. Along the
    paper's first three points (condition numbers below 400), so that rounding stays far
    below what the friction adds (about 1 % of the peak)."""
    platform = gsp_jax.paper_platform()
    spline = gsp_jax.fit_spline(np.arange(3.0), np.asarray(gsp_jax.paper_poses()[:3]))
    legs = gsp_jax.ILLUSTRATIVE_LEGS
    friction = gsp_jax.JointFriction(viscous=50.0, coulomb=20.0)
    options = dict(samples_per_interval=4, external_wrench=gsp_jax.PAPER_EXTERNAL_WRENCH)
    layout = gsp_jax.FreeLayout.from_platform(platform)
    objective = gsp_jax.DesignObjective(peak_force_weight=1.0)
    terms = {}
    for name, extra in [
        ("plain", {}),
        ("legs", {"legs": legs}),
        ("both", {"legs": legs, "friction": friction}),
    ]:
        problem = gsp_jax.design_problem(platform, spline, **options, **extra)
        terms[name] = gsp_jax.evaluate_design(layout, problem, objective)
    reference = gsp_jax.force_analysis(
        gsp_jax.layout_platform(layout, platform, problem.home_z),
        problem.rho,
        problem.rho_dot,
        problem.rho_ddot,
        external_wrench=gsp_jax.PAPER_EXTERNAL_WRENCH,
        legs=legs,
        friction=friction,
    )
    assert np.max(reference.condition_number) < 400
    peak = float(np.max(np.abs(reference.forces)))
    assert float(terms["both"].peak_force) == pytest.approx(peak, rel=1e-9)
    assert float(terms["both"].worst_condition) == pytest.approx(
        float(terms["plain"].worst_condition)
    )
    assert abs(float(terms["both"].peak_force) / float(terms["legs"].peak_force) - 1) > 1e-3
    assert abs(float(terms["legs"].peak_force) / float(terms["plain"].peak_force) - 1) > 0.01


def test_choose_design_takes_the_first_candidate_that_passes():
    """Candidates in order of objective: the best breaks the stroke (its base is three times
    as wide), the next passes and is taken; a passing candidate that does not beat the start's
    objective is not checked, and the best is then returned with its reason."""
    import jax
    import jax.numpy as jnp

    from gsp_jax.internal import choose_design

    platform = _desktop()
    t = np.linspace(0.0, 1.0, 5)
    poses = np.zeros((5, 6))
    poses[:, 2] = 0.2 + 0.005 * np.sin(np.pi * t)
    spline = gsp_jax.fit_spline(t, poses, boundary="natural")
    problem = gsp_jax.design_problem(platform, spline, samples_per_interval=2)
    objective = default_objective(platform, peak_force_weight=0.0)
    start = gsp_jax.FreeLayout.from_platform(platform)
    wide = start._replace(base_anchors=3 * start.base_anchors)

    def stacked(*layouts):
        return jax.tree_util.tree_map(lambda *x: jnp.stack(x), *layouts)

    def result(final_objectives):
        finals = stacked(wide, start)
        each = jax.vmap(lambda lay: gsp_jax.evaluate_design(lay, problem, objective))(finals)
        initial = jax.vmap(lambda lay: gsp_jax.evaluate_design(lay, problem, objective))(
            stacked(start)
        )
        return gsp_jax.DesignResult(
            layout=wide,
            platform=None,
            initial=initial._replace(objective=jnp.array([2.0])),
            final=None,
            final_each=each._replace(objective=jnp.asarray(final_objectives)),
            history=None,
            start_layouts=stacked(start),
            final_layouts=finals,
            best_start=0,
        )

    options = dict(samples_per_interval=2)
    choice = choose_design(result([0.5, 1.0]), problem, objective, spline, **options)
    assert (choice.start, choice.improved, choice.candidates_checked) == (1, True, 2)
    assert all(c["met"] for c in choice.constraints.values())
    np.testing.assert_allclose(choice.platform.base_anchors, platform.base_anchors)
    refused = choose_design(result([0.5, 3.0]), problem, objective, spline, **options)
    assert (refused.start, refused.improved, refused.candidates_checked) == (0, False, 1)
    assert "breaks" in refused.verdict and "stroke" in refused.verdict
