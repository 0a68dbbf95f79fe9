"""Joint friction: what the actuators put in beyond the frictionless forces is exactly the power
the joints dissipate, computed here from the motion alone."""

import jax
import jax.numpy as jnp
import numpy as np
from _reference import CENTER, random_platform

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


def test_extra_actuator_power_is_the_dissipated_power():
    platform = random_platform(3)

    @jax.jit
    @jax.vmap
    def powers(t):
        rho, rho_dot, rho_ddot = _state(t)
        with_friction = gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot, friction=FRICTION)
        without = gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot)

        def geometry(s):
            r = _trajectory(s)
            legs = gsp_jax.leg_vectors(platform, r)
            q = jnp.linalg.norm(legs, axis=-1)
            return q, legs / q[:, None], gsp_jax.rotation_matrix(r[3:])

        (q, u, R), (q_dot, u_dot, R_dot) = jax.jvp(geometry, (t,), (1.0,))
        W = R_dot @ R.T
        omega_world = jnp.array([W[2, 1], W[0, 2], W[1, 0]])
        omega_rel = omega_world[None] - jnp.cross(u, u_dot)
        v = q_dot / FRICTION.smoothing_speed
        dissipated = (
            jnp.sum(FRICTION.viscous * q_dot**2)
            + jnp.sum(FRICTION.coulomb * q_dot * jnp.tanh(v))
            + jnp.sum(FRICTION.spherical_viscous * jnp.sum(omega_rel**2, axis=-1))
        )
        return (with_friction - without) @ q_dot, dissipated

    extra, dissipated = powers(jnp.linspace(0.0, 6.0, 301))
    assert np.min(dissipated) >= 0 and np.max(dissipated) > 10  # not vacuous
    np.testing.assert_allclose(extra, dissipated, rtol=1e-9, atol=1e-9 * np.max(dissipated))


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
