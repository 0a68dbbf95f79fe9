"""Joint friction: what the actuators put in beyond the frictionless forces is exactly the power
the joints dissipate, computed here from the motion alone."""

import jax
import jax.numpy as jnp
import numpy as np
from reference import CENTER, random_platform

import gsp_jax

FRICTION = gsp_jax.JointFriction(
    viscous=jnp.array([80.0, 120.0, 60.0, 90.0, 100.0, 70.0]),
    coulomb=25.0,
    smoothing_speed=0.02,
    spherical_viscous=jnp.array([3.0, 1.0, 2.0, 4.0, 0.5, 2.5]),
)


def _trajectory(t):
    amplitude = jnp.array([0.15, 0.1, 0.2, 0.4, 0.5, 0.3])
    freq = jnp.array([1.1, 0.7, 1.3, 0.9, 0.6, 1.7])
    return jnp.asarray(CENTER) + amplitude * jnp.sin(freq * t + jnp.arange(6.0))


def _state(t):
    return (
        _trajectory(t),
        jax.jacfwd(_trajectory)(t),
        jax.jacfwd(jax.jacfwd(_trajectory))(t),
    )


def _dissipated_power(platform, rho, rho_dot):
    """Σ c_v q̇² + F_c q̇ tanh(q̇/v_s) + c_s |ω_rel|², from the motion alone (world frame)."""

    def geometry(r):
        legs = gsp_jax.leg_vectors(platform, r)
        q = jnp.linalg.norm(legs, axis=-1)
        return q, legs / q[:, None], gsp_jax.rotation_matrix(r[3:])

    (q, u, R), (q_dot, u_dot, R_dot) = jax.jvp(geometry, (rho,), (rho_dot,))
    W = R_dot @ R.T
    omega_world = jnp.array([W[2, 1], W[0, 2], W[1, 0]])
    omega_rel = omega_world[None] - jnp.cross(u, u_dot)
    v = q_dot / FRICTION.smoothing_speed
    return (
        jnp.sum(FRICTION.viscous * q_dot**2)
        + jnp.sum(FRICTION.coulomb * q_dot * jnp.tanh(v))
        + jnp.sum(FRICTION.spherical_viscous * jnp.sum(omega_rel**2, axis=-1))
    )


def test_extra_actuator_power_is_the_dissipated_power():
    platform = random_platform(3)

    @jax.jit
    @jax.vmap
    def powers(t):
        rho, rho_dot, rho_ddot = _state(t)
        with_friction = gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot, friction=FRICTION)
        without = gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot)
        q_dot = jax.jvp(lambda r: gsp_jax.leg_lengths(platform, r), (rho,), (rho_dot,))[1]
        return (with_friction - without) @ q_dot, _dissipated_power(platform, rho, rho_dot)

    extra, dissipated = powers(jnp.linspace(0.0, 6.0, 301))
    assert np.min(dissipated) >= 0 and np.max(dissipated) > 10  # not vacuous
    np.testing.assert_allclose(extra, dissipated, rtol=1e-9, atol=1e-9 * np.max(dissipated))


def test_lagrange_with_friction_and_legs_equals_virtual_work():
    platform = random_platform(4)
    legs = gsp_jax.ILLUSTRATIVE_LEGS
    for t in np.linspace(0.3, 5.5, 6):
        state = _state(jnp.asarray(t))
        ours = gsp_jax.actuator_forces(platform, *state, friction=FRICTION, legs=legs)
        lagrange = gsp_jax.actuator_forces_lagrange(platform, *state, friction=FRICTION, legs=legs)
        frictionless = gsp_jax.actuator_forces_lagrange(platform, *state, legs=legs)
        scale = np.max(np.abs(ours))
        np.testing.assert_allclose(lagrange, ours, rtol=0, atol=1e-9 * scale)
        assert np.max(np.abs(frictionless - ours)) > 1e-3 * scale  # friction matters here


def test_forward_dynamics_loses_what_friction_dissipates():
    """Constant holding forces, legs with mass, friction in every joint: over 0.4 s the energy
    changes by the actuators' work Q·Δq minus the dissipated energy (Simpson's rule on the
    simulated motion)."""
    platform = random_platform(6)
    legs = gsp_jax.ILLUSTRATIVE_LEGS
    rho0, rho_dot0, _ = _state(jnp.asarray(0.0))
    hold = gsp_jax.actuator_forces(platform, rho0, jnp.zeros(6), jnp.zeros(6), legs=legs)

    def forces(t):
        return hold

    dt, steps = 1e-3, 400
    t, rho, rho_dot = gsp_jax.forward_dynamics(
        platform, rho0, rho_dot0, forces, dt=dt, steps=steps, legs=legs, friction=FRICTION
    )
    energy = jax.vmap(
        lambda r, rd: (
            gsp_jax.kinetic_energy(platform, r, rd, legs)
            + gsp_jax.potential_energy(platform, r, legs=legs)
        )
    )(rho, rho_dot)
    power = jax.vmap(lambda r, rd: _dissipated_power(platform, r, rd))(rho, rho_dot)
    weights = np.ones(steps + 1)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    dissipated = dt / 3 * float(weights @ np.asarray(power))
    q = jax.vmap(lambda r: gsp_jax.leg_lengths(platform, r))(rho[jnp.array([0, -1])])
    work = float(hold @ (q[1] - q[0]))
    assert dissipated > 1.0  # joules: not vacuous
    np.testing.assert_allclose(
        energy[-1] - energy[0], work - dissipated, rtol=0, atol=1e-6 * dissipated
    )


def test_friction_options_and_batch(paper):
    rho, rho_dot, rho_ddot = (np.asarray(x) for x in _state(jnp.asarray(0.7)))
    rho = np.asarray(gsp_jax.paper_poses()[1])
    plain = gsp_jax.actuator_forces(paper, rho, rho_dot, rho_ddot)
    zero = gsp_jax.actuator_forces(paper, rho, rho_dot, rho_ddot, friction=gsp_jax.JointFriction())
    np.testing.assert_allclose(zero, plain, rtol=1e-14, atol=1e-12)
    states = [np.stack([x, 0.5 * x]) for x in (rho, rho_dot, rho_ddot)]
    states[0] = np.stack([rho, rho])
    analysis = gsp_jax.force_analysis(paper, *states, friction=FRICTION)
    single = gsp_jax.actuator_forces(paper, *(x[1] for x in states), friction=FRICTION)
    np.testing.assert_allclose(analysis.forces[1], single, rtol=1e-12)
    np.testing.assert_allclose(analysis.power, analysis.forces * analysis.leg_velocities)
    batch = gsp_jax.actuator_forces_batch(paper, *states, friction=FRICTION)
    np.testing.assert_allclose(batch, analysis.forces, rtol=1e-12)
    paper_method = gsp_jax.actuator_forces(
        paper, rho, rho_dot, rho_ddot, friction=FRICTION, method="paper"
    )
    np.testing.assert_allclose(paper_method, analysis.forces[0], rtol=1e-9)
    # Smoothed Coulomb: continuous through zero leg speed, and differentiable in its parameters.
    grad = jax.grad(
        lambda c: jnp.sum(
            gsp_jax.actuator_forces(
                paper, rho, rho_dot, rho_ddot, friction=FRICTION._replace(coulomb=c)
            )
        )
    )(25.0)
    assert np.isfinite(grad) and grad != 0
