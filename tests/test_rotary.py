"""Rotary (servo crank and rod) legs: the closed-form inverse against Newton's forward
kinematics, jacfwd's Jacobians against finite differences, the torques against a Newton–Euler
balance of the platform and its two-force rods, the cranks' and rods' inertia against
Lagrange's equations and forward dynamics, and the flags at the rods' reach and the cranks'
dead centres. MuJoCo's check is `test_mujoco_rotary`.
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from rotary_machines import HOME, desktop_rotary, motion

import gsp_jax
from gsp_jax import Rotary

G = gsp_jax.STANDARD_GRAVITY


@pytest.fixture(scope="module")
def states():
    return motion(seed=1, n=6)


def test_inverse_kinematics_round_trips_through_forward_kinematics(states):
    """q from the closed form, then the pose back by Newton: the same pose to 1e-12 m (a
    desktop machine: 1e-11 of its size), on both assembly branches."""
    rho = states[0]
    for branch in ("nearest", "other"):
        platform = desktop_rotary(branch=branch)
        q = jax.vmap(gsp_jax.actuator_coordinates, (None, 0))(platform, rho)
        residual = jax.vmap(gsp_jax.psi, (None, 0, 0))(platform, q, rho)
        assert np.max(np.abs(np.asarray(residual))) < 1e-15  # m², |l|² ~ 0.02 m²
        for k in range(2):
            fk = gsp_jax.forward_kinematics(platform, q[k], rho[k] + 0.003)
            assert bool(fk.converged)
            np.testing.assert_allclose(np.asarray(fk.rho), rho[k], atol=1e-12)
    # FK's implicit derivative in the crank angles against central differences (1e-7 rad)
    platform = desktop_rotary()
    q0 = gsp_jax.actuator_coordinates(platform, rho[0])
    guess = jnp.asarray(rho[0] + 0.003)

    def position(q):
        return gsp_jax.forward_kinematics(platform, q, guess).position

    jac = np.asarray(jax.jacfwd(position)(q0))
    steps = [(position(q0 + 1e-7 * e) - position(q0 - 1e-7 * e)) / 2e-7 for e in np.eye(6)]
    np.testing.assert_allclose(jac, np.stack([np.asarray(c) for c in steps], 1), atol=1e-7)
    nearest = gsp_jax.actuator_coordinates(desktop_rotary(), rho[0])
    other = gsp_jax.actuator_coordinates(desktop_rotary(branch="other"), rho[0])
    assert np.all(np.abs(np.asarray(nearest)) < np.abs(np.asarray(other)))


def test_jacobians_match_finite_differences(states):
    """jacfwd's ∂Ψ/∂q (diagonal) and ∂Ψ/∂ρ against central differences (step 1e-6)."""
    platform = desktop_rotary()
    rho = jnp.asarray(states[0][0])
    q = gsp_jax.actuator_coordinates(platform, rho)
    dq, drho = gsp_jax.jacobians(platform, q, rho)
    h = 1e-6

    def central(f, x):
        cols = [(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(6)]
        return np.stack([np.asarray(c) for c in cols], axis=1)

    fd_q = central(lambda c: gsp_jax.psi(platform, c, rho), q)
    fd_rho = central(lambda r: gsp_jax.psi(platform, q, r), rho)
    np.testing.assert_allclose(np.asarray(dq), fd_q, atol=1e-9)
    np.testing.assert_allclose(np.asarray(drho), fd_rho, atol=1e-9)
    assert np.count_nonzero(np.asarray(dq) - np.diag(np.diag(np.asarray(dq)))) == 0


def _newton_euler(platform, rho, rho_dot, rho_ddot):
    """Motor torques from the platform's Newton–Euler equations with massless two-force rods,
    written without Ψ or the virtual work: the rods' tensions t_i along r_i = B_i - C_i balance
    ``m (a_c - g)`` and ``I α + ω × I ω`` about the centre of mass; a massless crank then
    needs ``Q_i = ((C_i - a_i) × t_i r̂_i) · u_i``."""

    def rotation(angles):
        psi, theta, phi = angles

        def rz(a):
            c, s = jnp.cos(a), jnp.sin(a)
            return jnp.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

        c, s = jnp.cos(theta), jnp.sin(theta)
        rx = jnp.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        return rz(psi) @ rx @ rz(phi)

    def rotation_at(t):
        return rotation(rho[3:] + rho_dot[3:] * t + 0.5 * rho_ddot[3:] * t**2)

    def rates(t):
        return jax.jvp(rotation_at, (t,), (1.0,))

    (R, R_dot), (_, R_ddot) = jax.jvp(rates, (0.0,), (1.0,))
    omega_hat = R_dot @ R.T
    omega = jnp.array([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
    alpha_hat = R_ddot @ R.T - omega_hat @ omega_hat
    alpha = jnp.array([alpha_hat[2, 1], alpha_hat[0, 2], alpha_hat[1, 0]])
    com = R @ platform.com
    a_com = rho_ddot[:3] + jnp.cross(alpha, com) + jnp.cross(omega, jnp.cross(omega, com))
    inertia = R @ platform.inertia @ R.T
    B = rho[None, :3] + platform.platform_anchors @ R.T
    q = gsp_jax.actuator_coordinates(platform, rho)
    act = platform.actuation
    w = jnp.cross(act.crank_axes, act.crank_zero)
    arm = act.crank_length[:, None] * (
        jnp.cos(q)[:, None] * act.crank_zero + jnp.sin(q)[:, None] * w
    )
    C = platform.base_anchors + arm
    r_hat = (B - C) / jnp.linalg.norm(B - C, axis=-1, keepdims=True)
    gravity = jnp.array([0.0, 0.0, -G])
    A = jnp.concatenate([r_hat.T, jnp.cross(B - (rho[:3] + com)[None], r_hat).T])
    b = jnp.concatenate(
        [
            platform.mass * (a_com - gravity),
            inertia @ alpha + jnp.cross(omega, inertia @ omega),
        ]
    )
    tension = jnp.linalg.solve(A, b)
    return jnp.sum(jnp.cross(arm, tension[:, None] * r_hat) * act.crank_axes, axis=-1)


@pytest.mark.parametrize("method", ["twist", "paper"])
def test_torques_match_newton_euler(states, method):
    """Both methods' torques equal the Newton–Euler ones to 1e-12 N m (they are ~0.05 N m)."""
    platform = desktop_rotary()
    Q = np.asarray(gsp_jax.actuator_forces_batch(platform, *states, method=method))
    reference = np.asarray(
        jax.vmap(lambda *s: _newton_euler(platform, *s))(*map(jnp.asarray, states))
    )
    assert np.max(np.abs(Q)) > 0.01
    np.testing.assert_allclose(Q, reference, rtol=0, atol=1e-12)


def test_moving_parts_agree_with_lagrange_and_forward_dynamics(states):
    """With crank inertia and rod mass: the virtual work's torques (the parts' inertia pulled
    back through the closed-form inverse) equal Lagrange's equations (the parts' energies,
    differentiated twice) to 1e-12 N m, and differ from the massless ones by more than 1 %;
    forward dynamics driven by them from the first state follows it (RK4, 2 ms)."""
    massive = desktop_rotary(crank_inertia=2e-5, rod_mass=0.01)
    rho, rho_dot, rho_ddot = (jnp.asarray(x) for x in states)
    Q = np.asarray(gsp_jax.actuator_forces_batch(massive, rho, rho_dot, rho_ddot))
    lagrange = np.asarray(
        jax.vmap(lambda *s: gsp_jax.actuator_forces_lagrange(massive, *s))(rho, rho_dot, rho_ddot)
    )
    np.testing.assert_allclose(Q, lagrange, rtol=0, atol=1e-12)
    massless = np.asarray(gsp_jax.actuator_forces_batch(desktop_rotary(), rho, rho_dot, rho_ddot))
    assert np.max(np.abs(Q - massless)) > 0.01 * np.max(np.abs(Q))

    # A motion of constant pose acceleration, its torques fed to forward dynamics.
    r0, v0, a0 = rho[0], rho_dot[0], rho_ddot[0]
    dt, steps = 2e-4, 10

    def torques(t):
        return gsp_jax.actuator_forces(massive, r0 + v0 * t + 0.5 * a0 * t**2, v0 + a0 * t, a0)

    _, path, _ = gsp_jax.forward_dynamics(massive, r0, v0, torques, dt=dt, steps=steps)
    t_end = dt * steps
    expected = r0 + v0 * t_end + 0.5 * a0 * t_end**2
    np.testing.assert_allclose(np.asarray(path[-1]), np.asarray(expected), atol=1e-10)


def test_gradients_reach_every_geometric_parameter(states):
    """d(sum of torques)/d(crank length, rod length, pivots) by autodiff against central
    differences: every rotary parameter is a leaf the design optimiser can move."""
    platform = desktop_rotary()
    rho, rho_dot, rho_ddot = (jnp.asarray(x[0]) for x in states)

    def total(h, L, pivots):
        actuation = dataclasses.replace(platform.actuation, crank_length=h, rod_length=L)
        changed = platform.replace(base_anchors=pivots, actuation=actuation)
        return jnp.sum(gsp_jax.actuator_forces(changed, rho, rho_dot, rho_ddot) ** 2)

    h0, L0, a0 = (
        platform.actuation.crank_length,
        platform.actuation.rod_length,
        platform.base_anchors,
    )
    grads = jax.grad(total, argnums=(0, 1, 2))(h0, L0, a0)
    eps = 1e-7
    for k, (x0, g) in enumerate(zip((h0, L0, a0), grads, strict=True)):
        direction = np.random.default_rng(k).normal(size=np.shape(x0))
        args = [h0, L0, a0]
        args[k] = x0 + eps * direction
        up = total(*args)
        args[k] = x0 - eps * direction
        down = total(*args)
        fd = (up - down) / (2 * eps)
        np.testing.assert_allclose(float(jnp.sum(g * direction)), float(fd), rtol=1e-6)


def test_unreachable_poses_are_flagged_and_refused():
    """A pose the rods cannot reach: force_analysis flags it (not reachable, not within
    stroke, not ok) with finite numbers; actuator_forces refuses it naming the legs."""
    platform = desktop_rotary()
    far = HOME + np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.0])  # 5 cm above: beyond h + L
    zero = np.zeros(6)
    analysis = gsp_jax.force_analysis(
        platform, np.stack([HOME, far]), np.zeros((2, 6)), np.zeros((2, 6))
    )
    assert np.array_equal(np.asarray(analysis.reachable), [True, False])
    assert np.array_equal(np.asarray(analysis.within_stroke), [True, False])
    assert np.array_equal(np.asarray(analysis.ok), [True, False])
    assert np.all(np.isfinite(np.asarray(analysis.forces)))
    with pytest.raises(ValueError, match=r"legs 1, 2, 3, 4, 5, 6 unable to close their loop"):
        gsp_jax.actuator_forces(platform, far, zero, zero)
    with pytest.raises(ValueError, match="unable to close their loop"):
        gsp_jax.actuator_forces_batch(
            platform, np.stack([HOME, far]), np.zeros((2, 6)), np.zeros((2, 6))
        )


def test_authority_falls_to_zero_at_the_cranks_dead_centre():
    """Raising the plate towards h + L straightens every crank along its rod: the authority
    (sine of the rod–crank angle, from ∂Ψ/∂q) falls towards 0 and is flagged below
    1/threshold, while the platform's own condition number stays moderate."""
    platform = desktop_rotary()
    heights = np.linspace(0.12, 0.16, 81)  # 0.5 mm apart, past the rods' reach
    rho = np.tile(HOME, (heights.size, 1))
    rho[:, 2] = heights
    zero = np.zeros_like(rho)
    analysis = gsp_jax.force_analysis(platform, rho, zero, zero, threshold=50.0)
    reached = np.asarray(analysis.reachable)
    assert reached[0] and not reached[-1] and np.all(np.diff(reached.astype(int)) <= 0)
    authority = np.asarray(analysis.actuator_authority)[reached]
    peak = int(np.argmax(authority))
    assert authority[0] > 0.5 and np.all(np.diff(authority[peak:]) < 0)
    assert authority[-1] < 0.1  # the last 0.5 mm before the dead centre
    singular = np.asarray(analysis.actuator_singular)[reached]
    assert np.array_equal(singular, authority < 1 / 50)
    assert np.all(np.asarray(analysis.condition_number)[reached] < 10)


def test_crank_limits_bound_the_readings():
    """The servo range bounds the readings ``q + leg_offsets``: a tilt that turns a crank past
    0.4 rad is outside a ±0.4 rad servo, inside the default ±1.4 rad one."""
    wide = desktop_rotary()
    act = wide.actuation
    narrow = wide.replace(
        actuation=Rotary.create(
            act.crank_axes, act.crank_zero, 0.028, 0.13, crank_limits=(-0.4, 0.4)
        )
    )
    tilted = HOME + np.array([0.0, 0.0, 0.0, 0.0, 0.25, 0.0])
    q = np.asarray(gsp_jax.actuator_coordinates(wide, tilted))
    assert np.max(np.abs(q)) > 0.4
    zero = np.zeros(6)
    assert bool(gsp_jax.force_analysis(wide, tilted, zero, zero).within_stroke)
    assert not bool(gsp_jax.force_analysis(narrow, tilted, zero, zero).within_stroke)


@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(crank_axes=np.tile([0.0, 0.0, 2.0], (6, 1))), "crank_axes: row 1 is not a unit"),
        (
            dict(crank_zero=np.tile([0.0, 1.0, 0.0], (6, 1))),
            "crank_zero: row 1 is not perpendicular",
        ),
        (dict(crank_length=-0.01), "crank_length: must be > 0"),
        (dict(crank_limits=(0.5, -0.5)), "crank_limits: .min, max. with min < max"),
        (dict(rod_mass=-1.0), "rod_mass: must be >= 0"),
        (dict(branch="left"), "branch: one of"),
    ],
)
def test_bad_geometry_is_refused_by_name(changes, message):
    act = desktop_rotary().actuation
    args = (
        dict(
            crank_axes=np.asarray(act.crank_axes),
            crank_zero=np.asarray(act.crank_zero),
            crank_length=0.028,
            rod_length=0.13,
        )
        | changes
    )
    with pytest.raises(ValueError, match=message):
        Rotary.create(
            args.pop("crank_axes"),
            args.pop("crank_zero"),
            args.pop("crank_length"),
            args.pop("rod_length"),
            **args,
        )


def test_calibration_finds_the_servos_zeros():
    """A servo platform as built: each servo's zero off by up to 2° and the pivots and anchors by
    up to 0.5 mm. From exact readings at 30 poses about its mid-range pose, calibrate finds the
    zeros to 1e-9 rad and the anchors to 1e-9 m; from noisy ones, each zero within 4 of its
    standard deviations."""
    nominal = desktop_rotary()
    rng = np.random.default_rng(7)
    true = nominal.replace(
        base_anchors=nominal.base_anchors + rng.uniform(-5e-4, 5e-4, (6, 3)),
        platform_anchors=nominal.platform_anchors + rng.uniform(-5e-4, 5e-4, (6, 3)),
        leg_offsets=np.deg2rad(rng.uniform(-2.0, 2.0, 6)),
    )
    center = gsp_jax.mid_stroke_pose(nominal)
    np.testing.assert_allclose(
        np.asarray(gsp_jax.actuator_coordinates(nominal, center)), 0.0, atol=0.05
    )  # mid-range: the cranks near their zero
    poses = np.asarray(
        gsp_jax.sample_poses(
            jax.random.key(2), 120, jnp.asarray(center), translation=0.01, rotation=0.1
        )
    )
    poses = poses[np.asarray(gsp_jax.workspace_map(nominal, poses).good)][:30]
    assert len(poses) == 30
    q = jax.vmap(gsp_jax.actuator_coordinates, (None, 0))(true, jnp.asarray(poses))
    readings = np.asarray(gsp_jax.leg_readings(true, q))
    result = gsp_jax.calibrate(nominal, poses, readings)
    np.testing.assert_allclose(result.leg_offsets, np.asarray(true.leg_offsets), atol=1e-9)
    for name in ("base_anchors", "platform_anchors"):
        np.testing.assert_allclose(
            np.asarray(getattr(result.platform, name)), np.asarray(getattr(true, name)), atol=1e-9
        )
    # A hobby servo's 0.1° reading noise, the defaults otherwise: every zero identified (the
    # standard deviations' bound counts an angle by its crank tip's arc, not as metres: as
    # metres, 1 % of L, every zero was held at the nominal) and within 4 of its standard
    # deviations of the truth. (Some anchor combinations are too uncertain from these small
    # motions, and are said to be.)
    noise = np.deg2rad(0.1)
    noisy = readings + np.random.default_rng(8).normal(0.0, noise, readings.shape)
    result = gsp_jax.calibrate(nominal, poses, noisy, reading_std=noise)
    assert not any("offset" in text for text in result.unidentifiable)
    error = np.abs(result.leg_offsets - np.asarray(true.leg_offsets))
    assert np.all(error < 4 * result.leg_offset_std)
    assert np.all(result.leg_offset_std < np.deg2rad(0.3))  # 0.12-0.23° from these poses


def test_servo_requirements_by_hand():
    """A 1 N m, 10 rad/s servo through a 2:1 gearbox at 80 %: driving 0.5 N m at 2 rad/s needs
    0.5 / (2 · 0.8) = 0.3125 N m at 4 rad/s, where the line gives 1 · (1 - 0.4) = 0.6 N m; the
    load back-driving it needs 0.5 · 0.8 / 2 = 0.2 N m; beyond the no-load speed nothing is
    available (line use infinite)."""
    servo = gsp_jax.Servo(stall_torque=1.0, no_load_speed=10.0, gear_ratio=2.0, efficiency=0.8)
    Q = np.array([0.5, 0.5, 0.5, 0.0, 0.1, 0.0])
    q_dot = np.array([2.0, -2.0, 6.0, 0.0, 0.0, 0.0])
    req = gsp_jax.servo_requirements(servo, Q, q_dot, np.zeros(6))
    np.testing.assert_allclose(np.asarray(req.speed)[:3], [4.0, -4.0, 12.0])
    np.testing.assert_allclose(np.asarray(req.torque)[:2], [0.3125, 0.2])
    np.testing.assert_allclose(np.asarray(req.available)[:3], [0.6, 0.6, 0.0])
    np.testing.assert_allclose(np.asarray(req.line_use)[:2], [0.3125 / 0.6, 0.2 / 0.6])
    assert np.isinf(np.asarray(req.line_use)[2])
    with pytest.raises(ValueError, match="Servo.efficiency: must be in"):
        gsp_jax.servo_requirements(servo._replace(efficiency=1.5), Q, q_dot, q_dot)


def test_servos_turn_with_their_pivots():
    """Pivots moved 30° about z take their servos with them (axes and zero directions turned
    alike, still perpendicular); the optimiser's layout of the unmoved machine leaves them."""
    platform = desktop_rotary()
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    act = platform.actuation
    moved = act.moved(platform.base_anchors, platform.base_anchors @ Rz.T)
    np.testing.assert_allclose(
        np.asarray(moved.crank_axes), np.asarray(act.crank_axes) @ Rz.T, atol=1e-15
    )
    np.testing.assert_allclose(
        np.asarray(moved.crank_zero), np.asarray(act.crank_zero) @ Rz.T, atol=1e-15
    )
    layout = gsp_jax.initial_layout("free", platform, HOME[2])
    again = gsp_jax.layout_platform(layout, platform, HOME[2]).actuation
    np.testing.assert_allclose(np.asarray(again.crank_axes), np.asarray(act.crank_axes), atol=1e-15)


def test_joint_angles_and_clearance_are_the_rods():
    """The base joint angle is the rod's (from the crank tip C_i to B_i) against the mounting
    axis turned with the crank (+z at q = 0, about u_i by q_i); the clearance is between rods."""
    platform = desktop_rotary()
    rho = HOME + np.array([0.004, -0.003, 0.002, 0.05, 0.1, -0.05])
    analysis = gsp_jax.force_analysis(platform, rho, np.zeros(6), np.zeros(6))
    q = np.asarray(analysis.leg_lengths)
    act = platform.actuation
    u, d = np.asarray(act.crank_axes), np.asarray(act.crank_zero)
    tips = np.asarray(platform.base_anchors) + 0.028 * (
        np.cos(q)[:, None] * d + np.sin(q)[:, None] * np.cross(u, d)
    )
    B = np.asarray(gsp_jax.leg_vectors(platform, rho)) + np.asarray(platform.base_anchors)
    rods = (B - tips) / np.linalg.norm(B - tips, axis=-1, keepdims=True)
    z = np.array([0.0, 0.0, 1.0])
    axes = [  # Rodrigues: z turned about u_i by q_i
        z * np.cos(a) + np.cross(k, z) * np.sin(a) + k * (k @ z) * (1 - np.cos(a))
        for k, a in zip(u, q, strict=True)
    ]
    expected = np.arccos(np.clip(np.sum(rods * np.array(axes), -1), -1, 1))
    np.testing.assert_allclose(np.asarray(analysis.base_joint_angles), expected, atol=1e-7)
    grid = np.linspace(0, 1, 401)[:, None]
    points = tips[:, None] + grid[None] * (B - tips)[:, None]  # (6, 401, 3) along each rod
    gaps = [
        np.min(np.linalg.norm(points[i][:, None] - points[j][None], axis=-1))
        for i in range(6)
        for j in range(i + 1, 6)
    ]
    np.testing.assert_allclose(float(analysis.leg_clearance), min(gaps), rtol=1e-3)
