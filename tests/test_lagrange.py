"""Lagrange's equations (energies written once, M and h by autodiff) against virtual work, and
forward dynamics: free fall, energy conservation, and the inverse -> forward round trip."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import random_platform, random_poses

import gsp_jax

#: Two formulations of the same dynamics in float64, relative to the largest force.
AGREEMENT = 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_lagrange_equals_virtual_work(seed):
    platform = random_platform(seed)
    rho = random_poses(seed, 60)
    rho = rho[np.abs(np.asarray(rho[:, 4])) > 0.05]  # Euler coordinates: away from θ = 0
    key1, key2, key3 = jax.random.split(jax.random.key(seed), 3)
    rho_dot = jax.random.normal(key1, rho.shape)
    rho_ddot = jax.random.normal(key2, rho.shape)
    wrench = 10 * jax.random.normal(key3, (6,))
    ours = jax.vmap(
        lambda r, rd, rdd: gsp_jax.actuator_forces_lagrange(
            platform, r, rd, rdd, external_wrench=wrench
        )
    )(rho, rho_dot, rho_ddot)
    ref = gsp_jax.force_analysis(platform, rho, rho_dot, rho_ddot, external_wrench=wrench)
    scale = np.max(np.abs(np.asarray(ref.forces)), axis=1, keepdims=True)
    ok = np.asarray(ref.condition_number) < 1e4
    assert ok.sum() > 30
    np.testing.assert_array_less(np.abs(np.asarray(ours - ref.forces))[ok] / scale[ok], AGREEMENT)


def test_mass_matrix_is_the_kinetic_energy(paper):
    rho = jnp.asarray(gsp_jax.paper_poses()[2])
    M = gsp_jax.mass_matrix(paper, rho)
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.linalg.eigvalsh(np.asarray(M)).min() > 0
    rho_dot = jnp.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    np.testing.assert_allclose(
        0.5 * rho_dot @ M @ rho_dot, gsp_jax.kinetic_energy(paper, rho, rho_dot), rtol=1e-13
    )
    np.testing.assert_allclose(M[:3, :3], 15.0 * np.eye(3), atol=1e-12)  # com at P


def _no_forces(t):
    return jnp.zeros(6, t.dtype)


def test_free_fall_and_energy_conservation():
    platform = random_platform(5)
    rho0 = jnp.array([0.1, 0.2, 2.0, 0.3, 0.6, -0.2])
    t, rho, _ = gsp_jax.forward_dynamics(
        platform, rho0, jnp.zeros(6), _no_forces, dt=1e-3, steps=200
    )
    np.testing.assert_allclose(rho[-1, :2], rho0[:2], atol=1e-12)
    # The centre of mass falls freely; P follows it with the rotation unchanged.
    np.testing.assert_allclose(
        rho[-1, 2] - rho0[2], -0.5 * gsp_jax.STANDARD_GRAVITY * t[-1] ** 2, rtol=1e-10
    )
    np.testing.assert_allclose(rho[-1, 3:], rho0[3:], atol=1e-12)
    spin = jnp.array([0.0, 0.0, 0.0, 1.5, -0.8, 2.0])
    _, rho, rho_dot = gsp_jax.forward_dynamics(
        platform, rho0, spin, _no_forces, dt=5e-4, steps=1000
    )
    energy = jax.vmap(
        lambda r, rd: (
            gsp_jax.kinetic_energy(platform, r, rd) + gsp_jax.potential_energy(platform, r)
        )
    )(rho, rho_dot)
    assert np.all(np.abs(np.asarray(rho[:, 4])) > 0.05)  # stayed away from θ = 0
    np.testing.assert_allclose(energy, energy[0], rtol=1e-9)


def test_inverse_then_forward_reproduces_the_trajectory(paper):
    """Forces from the virtual-work inverse dynamics along the paper track, integrated by the
    Lagrangian forward dynamics from the track's state at t = 1 s for 0.3 s: the track comes
    back, and what is left is RK4's error (it falls 16-fold per halved step), amplified by the
    open-loop instability of a platform on force-controlled legs (about tenfold per 0.1 s)."""
    track = gsp_jax.paper_track()

    def forces(t):
        rho, rho_dot, rho_ddot = gsp_jax.evaluate_spline(track, t)
        return gsp_jax.actuator_forces(paper, rho, rho_dot, rho_ddot)

    t0 = 1.0
    rho0, rho_dot0, _ = gsp_jax.evaluate_spline(track, jnp.asarray(t0))
    errors = []
    for dt, steps in [(1e-3, 300), (5e-4, 600)]:
        t, rho, rho_dot = gsp_jax.forward_dynamics(
            paper, rho0, rho_dot0, forces, dt=dt, steps=steps, t0=t0
        )
        planned, planned_dot, _ = gsp_jax.sample_spline(track, t)
        errors.append(float(np.max(np.abs(np.asarray(rho - planned)))))
    assert errors[1] < 2e-7  # m and rad, after 0.3 s
    assert 12 < errors[0] / errors[1] < 20  # fourth order
    np.testing.assert_allclose(rho_dot, planned_dot, atol=1e-5)  # m/s, rad/s


def test_bad_input(paper):
    with pytest.raises(ValueError, match="steps must be >= 1"):
        gsp_jax.forward_dynamics(paper, jnp.zeros(6), jnp.zeros(6), _no_forces, dt=0.0, steps=5)
    with pytest.raises(ValueError, match="rho0"):
        gsp_jax.forward_dynamics(paper, jnp.zeros(5), jnp.zeros(6), _no_forces, dt=1e-3, steps=5)
    with pytest.raises(ValueError, match="rho_ddot"):
        gsp_jax.actuator_forces_lagrange(paper, jnp.zeros(6), jnp.zeros(6), jnp.full(6, jnp.nan))


def test_forward_dynamics_is_differentiable_in_the_start_and_the_platform():
    """The end pose's derivative along a direction in the initial pose rates and the
    platform's mass at once (forward mode: its reverse mode compiles for about 11 s), against
    central differences of the integrator itself."""
    platform = random_platform(5)
    rho0 = jnp.array([0.1, 0.2, 2.0, 0.3, 0.6, -0.2])

    def end(rho_dot0, mass):
        moved = platform.replace(mass=mass)
        _, rho, _ = gsp_jax.forward_dynamics(
            moved, rho0, rho_dot0, _constant_push, dt=2e-3, steps=25
        )
        return rho[-1]

    start = (jnp.array([0.05, -0.1, 0.2, 0.8, -0.4, 1.0]), platform.mass)
    direction = (jnp.array([0.3, -0.2, 0.1, 0.5, 0.4, -0.6]), 0.2 * platform.mass)
    _, forward = jax.jvp(end, start, direction)
    h = 1e-5
    plus, minus = ([x + s * h * d for x, d in zip(start, direction, strict=True)] for s in (1, -1))
    central = (end(*plus) - end(*minus)) / (2 * h)
    np.testing.assert_allclose(forward, central, rtol=1e-7, atol=1e-10)
    mass_h = h * direction[1]
    mass_share = (end(start[0], start[1] + mass_h) - end(start[0], start[1] - mass_h)) / (2 * h)
    assert np.max(np.abs(mass_share)) > 1e-4  # the mass's share is not vacuous


def _constant_push(t):
    return jnp.full(6, 50.0, t.dtype)
