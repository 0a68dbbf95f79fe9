"""Actuator forces by virtual work against an independent Newton–Euler solve, statics, power
balance, gradients, batching and bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import CENTER, random_platform, random_poses

import gsp_jax
from gsp_jax import actuator_forces, actuator_forces_batch, force_analysis

G = gsp_jax.STANDARD_GRAVITY
# Two float64 solves of the same well-conditioned 6x6 system (cond < 1e3 here).
SOLVE_RTOL = 1e-9


def _rates(seed, num):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(num, 6)), rng.normal(size=(num, 6)) * 3, rng.normal(size=(num, 6)) * 20


def _rot_np(angles):
    psi, theta, phi = angles

    def rz(a):
        return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

    def rx(a):
        return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])

    return rz(psi) @ rx(theta) @ rz(phi)


def _euler_angular_rates(angles, rates, accels):
    """World-frame angular velocity and acceleration of Rz(ψ)Rx(θ)Rz(φ), by hand.

    ω = ψ̇ z0 + θ̇ n + φ̇ k1 with the line of nodes n = Rz(ψ) x0 and k1 = Rz(ψ)Rx(θ) z0; each axis
    turns with the rotations before it: ṅ = ψ̇ z0 × n, k̇1 = (ψ̇ z0 + θ̇ n) × k1.
    """
    psi, theta, _ = angles
    z0 = np.array([0.0, 0.0, 1.0])
    n = np.array([np.cos(psi), np.sin(psi), 0.0])
    k1 = np.array([np.sin(psi) * np.sin(theta), -np.cos(psi) * np.sin(theta), np.cos(theta)])
    omega = rates[0] * z0 + rates[1] * n + rates[2] * k1
    n_dot = rates[0] * np.cross(z0, n)
    k1_dot = np.cross(rates[0] * z0 + rates[1] * n, k1)
    epsilon = accels[0] * z0 + accels[1] * n + accels[2] * k1 + rates[1] * n_dot + rates[2] * k1_dot
    return omega, epsilon


def _newton_euler(platform, position, R, acc, omega, epsilon, wrench, g):
    """Actuator forces by plain NumPy Newton–Euler about the centre of mass, all in the world
    frame, written without Ψ or autodiff: Σ Q_i u_i = required force, Σ Q_i (B_i - C) × u_i =
    required moment about C."""
    m = float(platform.mass)
    c_world = R @ np.asarray(platform.com)
    I_world = R @ np.asarray(platform.inertia) @ R.T
    a_com = acc + np.cross(epsilon, c_world) + np.cross(omega, np.cross(omega, c_world))
    force_needed = m * a_com - m * np.array([0, 0, -g]) - wrench[:3]
    # The external force acts at P, which is -c_world from the centre of mass.
    moment_needed = I_world @ epsilon + np.cross(omega, I_world @ omega)
    moment_needed = moment_needed - wrench[3:] - np.cross(-c_world, wrench[:3])
    arms = np.asarray(platform.platform_anchors) @ R.T  # P -> B_i, world
    legs = position + arms - np.asarray(platform.base_anchors)
    u = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    A = np.vstack([u.T, np.cross(arms - c_world, u).T])
    return np.linalg.solve(A, np.concatenate([force_needed, moment_needed]))


def _rel_err(a, b):
    return np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b))


@pytest.mark.filterwarnings("ignore:near-singular states")  # random samples include some
def test_matches_independent_newton_euler():
    """≥ 1000 random states on 10 random platforms (offset COM, full anisotropic inertia),
    θ = 0 exactly in some, against Newton–Euler: 1e-9 relative."""
    checked, worst = 0, 0.0
    for seed in range(10):
        platform = random_platform(10 + seed)
        num = 110
        poses = random_poses(20 + seed, num, level=10)
        rho_dot, rho_ddot, wrench = _rates(seed, num)
        result = force_analysis(platform, poses, rho_dot, rho_ddot, external_wrench=wrench)
        Q = actuator_forces_batch(platform, poses, rho_dot, rho_ddot, external_wrench=wrench)
        # The same force program inside two compiled programs (forces alone, and with the
        # singular values), fused each its own way: equal up to the order of sums (measured:
        # 3e-13 relative).
        scale = np.max(np.abs(np.asarray(Q)), axis=1, keepdims=True)
        assert np.max(np.abs(np.asarray(Q - result.forces)) / scale) < 1e-11
        for i in np.nonzero(np.asarray(result.condition_number) < 1e3)[0]:
            rho = np.asarray(poses[i])
            R = _rot_np(rho[3:])
            omega, epsilon = _euler_angular_rates(rho[3:], rho_dot[i, 3:], rho_ddot[i, 3:])
            ref = _newton_euler(platform, rho[:3], R, rho_ddot[i, :3], omega, epsilon, wrench[i], G)
            worst = max(worst, _rel_err(Q[i], ref))
            checked += 1
    assert checked >= 1000
    assert worst < SOLVE_RTOL


def test_accuracy_near_singularity(paper):
    """Towards the paper's point 4 (homogenised cond 1.4e2 ... 1.3e8, and 6.3e8 at the point):
    ``jit(vmap(actuator_forces))`` against LAPACK's pivoted LU in the independent Newton–Euler
    solve. Both are backward stable, so they differ by about cond * eps: measured at most
    0.18 cond * eps (2.3e-9 relative at cond 1.3e8, 8.6e-9 at the point)."""
    eps = np.finfo(np.float64).eps
    p3, p4 = np.asarray(gsp_jax.paper_poses())[2:4]
    poses = np.stack([p3 + (1 - 10.0**-k) * (p4 - p3) for k in range(7)] + [p4])
    rho_dot, rho_ddot, _ = (x[: len(poses)] for x in _rates(7, 8))
    cond = np.asarray(force_analysis(paper, poses, rho_dot, rho_ddot).condition_number)
    assert cond[0] < 200 and cond[-2] > 1e8 and cond[-1] > 5e8
    Q = jax.jit(jax.vmap(actuator_forces, (None, 0, 0, 0)))(paper, poses, rho_dot, rho_ddot)
    no_wrench = np.zeros(6)
    for i, rho in enumerate(poses):
        R = _rot_np(rho[3:])
        omega, epsilon = _euler_angular_rates(rho[3:], rho_dot[i, 3:], rho_ddot[i, 3:])
        ref = _newton_euler(paper, rho[:3], R, rho_ddot[i, :3], omega, epsilon, no_wrench, G)
        assert _rel_err(Q[i], ref) < 10 * cond[i] * eps, (i, cond[i], _rel_err(Q[i], ref))


@pytest.mark.parametrize("frame", ["world", "body"])
def test_twist_entry_matches_newton_euler(frame):
    rng = np.random.default_rng(5)
    platform = random_platform(3)
    for rho in np.asarray(random_poses(9, 30, level=5)):
        R = _rot_np(rho[3:])
        omega, epsilon, acc = rng.normal(size=3), rng.normal(size=3) * 5, rng.normal(size=3) * 5
        wrench = rng.normal(size=6) * 10
        ref = _newton_euler(platform, rho[:3], R, acc, omega, epsilon, wrench, G)
        if frame == "body":
            omega, epsilon = R.T @ omega, R.T @ epsilon
        Q = gsp_jax.actuator_forces_twist(
            platform, rho[:3], R, acc, omega, epsilon, frame=frame, external_wrench=wrench
        )
        assert _rel_err(Q, ref) < SOLVE_RTOL


def test_paper_method_agrees_with_twist_method():
    platform = random_platform(4)
    poses = random_poses(30, 300)
    rho_dot, rho_ddot, wrench = _rates(3, 300)
    twist = actuator_forces_batch(platform, poses, rho_dot, rho_ddot, external_wrench=wrench)
    paper = actuator_forces_batch(
        platform, poses, rho_dot, rho_ddot, external_wrench=wrench, method="paper"
    )
    q = jax.vmap(gsp_jax.leg_lengths, (None, 0))(platform, poses)
    dpsi_drho = jax.vmap(lambda q, r: gsp_jax.jacobians(platform, q, r)[1])(q, poses)
    cond = np.linalg.cond(np.asarray(dpsi_drho))
    regular = cond < 1e6
    assert regular.sum() > 250
    err = np.abs(np.asarray(paper - twist)).max(1) / np.abs(np.asarray(twist)).max(1)
    assert np.max(err[regular]) < 1e-9


def test_statics_level_platform_holds_its_weight(paper):
    rho = jnp.array([0.1, -0.2, 2.4, 0.3, 0.0, -0.2])
    zeros = jnp.zeros(6)
    Q = actuator_forces(paper, rho, zeros, zeros)
    u = gsp_jax.leg_vectors(paper, rho) / gsp_jax.leg_lengths(paper, rho)[:, None]
    weight = float(paper.mass) * G
    np.testing.assert_allclose(Q @ u, [0.0, 0.0, weight], rtol=0, atol=1e-12 * weight)
    arms = paper.platform_anchors @ gsp_jax.rotation_matrix(rho[3:]).T
    np.testing.assert_allclose(Q @ jnp.cross(arms, u), jnp.zeros(3), atol=1e-12 * weight)


def test_statics_symmetric_platform_every_leg_pushes():
    platform = gsp_jax.semi_regular_platform(2.0, 1.0, 0.2, 0.3, mass=30.0)
    home = jnp.array([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    Q = actuator_forces(platform, home, jnp.zeros(6), jnp.zeros(6))
    u_z = 1.5 / gsp_jax.leg_lengths(platform, home)
    # Three-fold symmetry: equal forces, each carrying a sixth of the weight upward.
    np.testing.assert_allclose(Q, 30.0 * G / (6 * u_z), rtol=1e-12)


def test_gravity_off_and_external_wrench(paper):
    rho = jnp.asarray(CENTER)
    zeros = jnp.zeros(6)
    np.testing.assert_allclose(
        actuator_forces(paper, rho, zeros, zeros, gravity=0.0), zeros, atol=0
    )
    # A wrench equal to the weight, applied upward at P, cancels gravity.
    lift = jnp.array([0, 0, float(paper.mass) * G, 0, 0, 0])
    np.testing.assert_allclose(
        actuator_forces(paper, rho, zeros, zeros, external_wrench=lift), zeros, atol=1e-10
    )


def test_vmap_maps_in_blocks_with_unchanged_values_and_derivatives():
    """Over more than one block, jax.vmap(actuator_forces) takes its custom batching rule (equal
    blocks, one padded state); values, grad through the vmap and jacfwd inside it equal the
    plain, unblocked computation."""
    from gsp_jax import Loads
    from gsp_jax.internal import BLOCK, state_forces

    platform = random_platform(8)
    n = BLOCK + 101
    rho = random_poses(4, n)
    rho_dot = 0.1 * jnp.cos(jnp.arange(6.0 * n).reshape(n, 6))
    rho_ddot = 0.2 * jnp.sin(jnp.arange(6.0 * n).reshape(n, 6))
    gravity = jnp.asarray(gsp_jax.STANDARD_GRAVITY)

    def plain(pl, r, rd, rdd):
        return state_forces(pl, r, rd, rdd, Loads(jnp.zeros(6), gravity), method="twist")

    def blocked(pl, r, rd, rdd):
        return actuator_forces(pl, r, rd, rdd)

    def loss(fn):
        def total(mass, r):
            pl = platform.replace(mass=mass)
            return jnp.sum(jax.vmap(fn, (None, 0, 0, 0))(pl, r, rho_dot, rho_ddot) ** 2)

        return jax.jit(jax.value_and_grad(total, argnums=(0, 1)))

    ours, ref = loss(blocked)(platform.mass, rho), loss(plain)(platform.mass, rho)
    np.testing.assert_allclose(ours[0], ref[0], rtol=1e-11)
    np.testing.assert_allclose(ours[1][0], ref[1][0], rtol=1e-10)
    np.testing.assert_allclose(
        ours[1][1], ref[1][1], rtol=1e-9, atol=1e-9 * np.abs(ref[1][1]).max()
    )
    forces = jax.jit(jax.vmap(blocked, (None, 0, 0, 0)))(platform, rho, rho_dot, rho_ddot)
    expected = jax.jit(jax.vmap(plain, (None, 0, 0, 0)))(platform, rho, rho_dot, rho_ddot)
    np.testing.assert_allclose(forces, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    jac = jax.jit(jax.vmap(jax.jacfwd(blocked, argnums=1), (None, 0, 0, 0)))
    jac_plain = jax.jit(jax.vmap(jax.jacfwd(plain, argnums=1), (None, 0, 0, 0)))
    np.testing.assert_allclose(
        jac(platform, rho[:50], rho_dot[:50], rho_ddot[:50]),
        jac_plain(platform, rho[:50], rho_dot[:50], rho_ddot[:50]),
        rtol=1e-10,
        atol=1e-10,
    )
