"""Power balance, gradients, batch shapes, dtypes, flags and bad input of the force solve."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from reference import CENTER, random_platform

import gsp_jax
from gsp_jax import actuator_forces, actuator_forces_batch, force_analysis

G = gsp_jax.STANDARD_GRAVITY


def smooth_trajectory(t):
    """A smooth analytic motion around CENTER, crossing θ = 0."""
    t = jnp.asarray(t)
    amplitude = jnp.array([0.15, 0.1, 0.2, 0.4, 0.5, 0.3])
    freq = jnp.array([1.1, 0.7, 1.3, 0.9, 0.6, 1.7])
    center = jnp.asarray(CENTER).at[4].set(0.1)
    return center + amplitude * jnp.sin(freq * t + jnp.arange(6.0))


def _derivatives(t):
    rho_dot = jax.jacfwd(smooth_trajectory)(t)
    rho_ddot = jax.jacfwd(jax.jacfwd(smooth_trajectory))(t)
    return smooth_trajectory(t), rho_dot, rho_ddot


def test_power_balance_along_smooth_trajectory():
    """Σ Q_i q̇_i = d/dt(kinetic + potential energy) - external power, to 1e-6 relative."""
    platform = random_platform(7)
    wrench = jnp.array([3.0, -2.0, 5.0, 1.0, -0.5, 2.0])

    def energy(t):
        rho = smooth_trajectory(t)
        rho_dot = jax.jacfwd(smooth_trajectory)(t)
        R, R_dot = jax.jvp(
            lambda s: gsp_jax.rotation_matrix(smooth_trajectory(s)[3:]), (t,), (1.0,)
        )
        W = R.T @ R_dot
        omega_body = jnp.array([W[2, 1], W[0, 2], W[1, 0]])
        v_com = rho_dot[:3] + R @ jnp.cross(omega_body, platform.com)
        z_com = rho[2] + (R @ platform.com)[2]
        kinetic = (
            0.5 * platform.mass * v_com @ v_com + 0.5 * omega_body @ platform.inertia @ omega_body
        )
        return kinetic + platform.mass * G * z_com, R @ omega_body, rho_dot[:3]

    @jax.jit
    @jax.vmap
    def balance(t):
        rho, rho_dot, rho_ddot = _derivatives(t)
        Q = actuator_forces(platform, rho, rho_dot, rho_ddot, external_wrench=wrench)
        _, q_dot = jax.jvp(
            lambda s: gsp_jax.leg_lengths(platform, smooth_trajectory(s)), (t,), (1.0,)
        )
        (_, omega_world, v_p), (e_dot, _, _) = jax.jvp(energy, (t,), (1.0,))
        external_power = wrench[:3] @ v_p + wrench[3:] @ omega_world
        return Q @ q_dot, e_dot - external_power, jnp.abs(Q) @ jnp.abs(q_dot), rho[4]

    actuator_power, energy_rate, scale, theta = balance(jnp.linspace(0.0, 6.0, 601))
    assert np.min(theta) < 0 < np.max(theta)  # the motion crosses the level pose
    np.testing.assert_array_less(np.abs(actuator_power - energy_rate), 1e-6 * scale)
    assert np.max(np.abs(actuator_power)) > 10.0  # the check is not vacuous


@pytest.mark.parametrize("theta", [0.35, 0.0])
def test_gradients(theta):
    platform = random_platform(8)
    rho = jnp.asarray(CENTER).at[4].set(theta)
    rho_dot = jnp.array([0.1, -0.2, 0.3, 0.5, -0.4, 0.6])
    rho_ddot = jnp.array([1.0, 0.5, -0.3, 2.0, 1.0, -1.5])

    @jax.jit
    def f(r, rd, rdd, anchors):
        return actuator_forces(platform.replace(base_anchors=anchors), r, rd, rdd)

    check_grads(f, (rho, rho_dot, rho_ddot, platform.base_anchors), order=2, modes=("fwd", "rev"))

    @jax.jit
    def g(com, inertia_change, mass):
        # A symmetric change of the inertia tensor, so every perturbed body is a valid one.
        inertia = platform.inertia + 0.5 * (inertia_change + inertia_change.T)
        moved = platform.replace(com=com, inertia=inertia, mass=mass)
        return actuator_forces(moved, rho, rho_dot, rho_ddot)

    check_grads(g, (platform.com, jnp.zeros((3, 3)), platform.mass), order=1, modes=("fwd", "rev"))


@pytest.mark.parametrize("batch_shape", [(), (1,), (3, 1, 2)])
def test_batch_shapes(paper, batch_shape):
    rng = np.random.default_rng(0)
    rho = CENTER + rng.uniform(-0.1, 0.1, (*batch_shape, 6))
    rho_dot, rho_ddot = rng.normal(size=(2, *batch_shape, 6))
    Q = actuator_forces_batch(paper, rho, rho_dot, rho_ddot)
    result = force_analysis(paper, rho, rho_dot, rho_ddot)
    assert Q.shape == (*batch_shape, 6)
    assert result.condition_number.shape == batch_shape
    assert result.power.shape == (*batch_shape, 6)
    flat = [
        actuator_forces(paper, r, rd, rdd)
        for r, rd, rdd in zip(
            rho.reshape(-1, 6), rho_dot.reshape(-1, 6), rho_ddot.reshape(-1, 6), strict=True
        )
    ]
    np.testing.assert_allclose(np.asarray(Q).reshape(-1, 6), np.stack(flat), rtol=1e-12)


def test_vmap_and_jit_agree_with_batch(paper):
    rng = np.random.default_rng(1)
    rho = jnp.asarray(CENTER + rng.uniform(-0.1, 0.1, (50, 6)))
    rho_dot, rho_ddot = jnp.asarray(rng.normal(size=(2, 50, 6)))
    user = jax.jit(jax.vmap(actuator_forces, (None, 0, 0, 0)))(paper, rho, rho_dot, rho_ddot)
    np.testing.assert_allclose(
        user, actuator_forces_batch(paper, rho, rho_dot, rho_ddot), rtol=1e-13
    )


@pytest.mark.parametrize("form", ["none", "shared", "per state", "broadcast"])
def test_batch_wrench_forms(paper, form):
    """No wrench and one shared wrench stay shared inside the batched kernel; one per state
    and a broadcastable one are spread per state: all four against per-state calls."""
    rng = np.random.default_rng(4)
    rho = jnp.asarray(CENTER + rng.uniform(-0.1, 0.1, (3, 4, 6)))
    rho_dot, rho_ddot = jnp.asarray(rng.normal(size=(2, 3, 4, 6)))
    wrench = {
        "none": None,
        "shared": jnp.arange(6.0) - 2.0,
        "per state": jnp.asarray(rng.normal(size=(3, 4, 6))),
        "broadcast": jnp.asarray(rng.normal(size=(3, 1, 6))),
    }[form]
    each = jnp.broadcast_to(jnp.zeros(6) if wrench is None else wrench, rho.shape)
    ref = jax.lax.map(
        lambda s: actuator_forces(paper, *s[:3], external_wrench=s[3]),
        tuple(x.reshape(-1, 6) for x in (rho, rho_dot, rho_ddot, each)),
    )
    ref = np.asarray(ref).reshape(3, 4, 6)
    Q = actuator_forces_batch(paper, rho, rho_dot, rho_ddot, external_wrench=wrench)
    analysis = force_analysis(paper, rho, rho_dot, rho_ddot, external_wrench=wrench)
    scale = np.abs(ref).max()  # components near zero differ by rounding of the large ones
    np.testing.assert_allclose(Q, ref, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(analysis.forces, ref, rtol=1e-10, atol=1e-10 * scale)
    assert bool(analysis.finite.all())


def test_leg_velocities_and_power(paper):
    t = jnp.asarray(0.4)
    rho, rho_dot, rho_ddot = _derivatives(t)
    result = force_analysis(paper, rho, rho_dot, rho_ddot)
    _, q_dot = jax.jvp(lambda s: gsp_jax.leg_lengths(paper, smooth_trajectory(s)), (t,), (1.0,))
    np.testing.assert_allclose(result.leg_velocities, q_dot, rtol=1e-12)
    np.testing.assert_allclose(result.power, result.forces * q_dot, rtol=1e-12)
    assert bool(result.ok)


def test_float32_in_float32_out():
    platform = gsp_jax.paper_platform(dtype=jnp.float32)
    rho = jnp.asarray(CENTER, jnp.float32)
    zeros = jnp.zeros(6, jnp.float32)
    assert actuator_forces(platform, rho, zeros, zeros).dtype == jnp.float32
    assert actuator_forces_batch(platform, rho[None], zeros[None], zeros[None]).dtype == jnp.float32
    result = force_analysis(platform, rho, zeros, zeros)
    assert result.forces.dtype == jnp.float32
    assert result.condition_number.dtype == jnp.float32


def test_batch_inputs_as_lists_numpy_or_jax(paper):
    """Lists and NumPy arrays reach the compiled kernel through NumPy, JAX arrays as they are:
    the same forces, and float32 states on a float32 platform stay float32."""
    rho, rho_dot, rho_ddot = (
        np.asarray(x) for x in jax.vmap(_derivatives)(jnp.linspace(0.0, 2.0, 5))
    )
    wrench = [1.0, -2.0, 3.0, 0.5, 0.0, -0.5]
    ref = actuator_forces_batch(
        paper,
        jnp.asarray(rho),
        jnp.asarray(rho_dot),
        jnp.asarray(rho_ddot),
        external_wrench=jnp.asarray(wrench),
        gravity=jnp.asarray(G),
    )
    for form in (np.asarray, lambda x: np.asarray(x).tolist()):
        got = actuator_forces_batch(
            paper, form(rho), form(rho_dot), form(rho_ddot), external_wrench=wrench, gravity=G
        )
        np.testing.assert_array_equal(got, ref)
        analysis = force_analysis(paper, form(rho), form(rho_dot), form(rho_ddot), threshold=1e3)
        assert analysis.condition_number.shape == (5,)
    platform = gsp_jax.paper_platform(dtype=jnp.float32)
    single = actuator_forces_batch(
        platform,
        rho.astype(np.float32),
        rho_dot.astype(np.float32),
        rho_ddot.astype(np.float32),
        gravity=G,
    )
    assert single.dtype == jnp.float32


def test_singular_point_is_flagged_and_warned(paper):
    point4 = gsp_jax.paper_poses()[3]
    zeros = jnp.zeros(6)
    result = force_analysis(paper, gsp_jax.paper_poses(), jnp.zeros((6, 6)), jnp.zeros((6, 6)))
    np.testing.assert_array_equal(result.near_singular, [False, False, False, True, False, False])
    assert result.condition_number[3] > 1e5
    assert np.max(np.abs(np.asarray(result.forces[3]))) > 1e5
    with pytest.warns(gsp_jax.NearSingularWarning, match="condition number"):
        actuator_forces(paper, point4, zeros, zeros)


def test_flags_inside_jit(paper):
    rho = jnp.stack([jnp.asarray(CENTER), jnp.asarray(CENTER).at[2].set(8.0)])
    rho = jnp.concatenate([rho, jnp.full((1, 6), jnp.nan)])
    zeros = jnp.zeros((3, 6))
    result = force_analysis(paper, rho, zeros, zeros)
    np.testing.assert_array_equal(result.within_stroke, [True, False, False])
    np.testing.assert_array_equal(result.finite, [True, True, False])
    np.testing.assert_array_equal(result.ok, [True, False, False])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rho": jnp.zeros(5)}, "rho: expected shape"),
        ({"rho": jnp.asarray(CENTER).at[0].set(jnp.nan)}, "rho: contains NaN"),
        ({"rho_dot": jnp.full(6, jnp.inf)}, "rho_dot: contains NaN or inf"),
        ({"rho_ddot": jnp.zeros((2, 6))}, "rho_ddot: expected shape"),
        ({"external_wrench": jnp.zeros(3)}, "external_wrench: expected"),
        ({"method": "euler"}, "method: expected 'twist' or 'paper'"),
        ({"rho": jnp.asarray(CENTER).at[2].set(9.0)}, "outside the stroke limits"),
    ],
)
def test_bad_input_raises(paper, kwargs, message):
    args = {"rho": jnp.asarray(CENTER), "rho_dot": jnp.zeros(6), "rho_ddot": jnp.zeros(6)} | kwargs
    with pytest.raises(ValueError, match=message):
        actuator_forces(paper, args.pop("rho"), args.pop("rho_dot"), args.pop("rho_ddot"), **args)


def test_bad_batch_input_raises(paper):
    with pytest.raises(ValueError, match="rho_dot: expected shape"):
        actuator_forces_batch(paper, jnp.zeros((4, 6)), jnp.zeros((3, 6)), jnp.zeros((4, 6)))
    with pytest.raises(
        ValueError, match=r"rho: NaN or inf in 4 of 4 states \(indices 0, 1, 2, 3\)"
    ):
        actuator_forces_batch(
            paper, jnp.full((4, 6), jnp.nan), jnp.zeros((4, 6)), jnp.zeros((4, 6))
        )
    with pytest.raises(ValueError, match="frame: expected"):
        gsp_jax.actuator_forces_twist(
            paper, jnp.zeros(3), jnp.eye(3), jnp.zeros(3), jnp.zeros(3), jnp.zeros(3), frame="local"
        )


@pytest.mark.parametrize("entry", ["pose", "twist"])
def test_an_eager_call_is_one_compiled_program(paper, entry, caplog):
    """An eager single-state call runs its forces and checks as one program (op by op it
    compiled about 170 programs of one operation each, and took 60 ms a call), with the value
    of the traced route."""
    rho, rho_dot, rho_ddot = jnp.asarray(CENTER), jnp.full(6, 0.1), jnp.full(6, 0.05)
    motion = gsp_jax.motion_from_pose(rho, rho_dot, rho_ddot) if entry == "twist" else None

    def call(platform):
        if entry == "pose":
            return actuator_forces(platform, rho, rho_dot, rho_ddot)
        twist = (motion.omega_body, motion.epsilon_body)  # the platform frame, the default
        kinematics = (motion.position, motion.rotation, motion.acceleration, *twist)
        return gsp_jax.actuator_forces_twist(platform, *kinematics, velocity=motion.velocity)

    jax.clear_caches()
    with jax.log_compiles(), caplog.at_level("WARNING", logger="jax._src.dispatch"):
        eager = call(paper)
    compiled = [r.getMessage() for r in caplog.records if "Finished XLA compilation" in r.message]
    assert 1 <= len(compiled) <= 10, compiled
    np.testing.assert_allclose(eager, jax.jit(call)(paper), rtol=1e-13)


@pytest.mark.parametrize("entry", ["singularity_measures", "mass_matrix", "lagrange"])
def test_an_eager_cross_check_is_one_compiled_program(paper, entry, caplog):
    """The single-state cross-checks run eagerly as one program each (op by op they compiled
    78, 168 and 220 programs of one operation and took 20, 166 and 611 ms a call), with the
    values of the traced route."""
    rho, rho_dot, rho_ddot = jnp.asarray(CENTER), jnp.full(6, 0.1), jnp.full(6, 0.05)
    calls = {
        "singularity_measures": lambda platform: gsp_jax.singularity_measures(platform, rho),
        "mass_matrix": lambda platform: gsp_jax.mass_matrix(
            platform, rho, gsp_jax.ILLUSTRATIVE_LEGS
        ),
        "lagrange": lambda platform: gsp_jax.actuator_forces_lagrange(
            platform, rho, rho_dot, rho_ddot
        ),
    }
    call = calls[entry]
    jax.clear_caches()
    with jax.log_compiles(), caplog.at_level("WARNING", logger="jax._src.dispatch"):
        eager = call(paper)
    compiled = [r.getMessage() for r in caplog.records if "Finished XLA compilation" in r.message]
    assert 1 <= len(compiled) <= 3, compiled
    traced = jax.jit(call)(paper)
    for a, b in zip(
        jax.tree_util.tree_leaves(eager), jax.tree_util.tree_leaves(traced), strict=True
    ):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b)))
