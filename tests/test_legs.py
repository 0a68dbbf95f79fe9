"""Legs with mass: virtual work (accelerations of each cylinder and piston) against Lagrange
(the legs' energies, autodiff), the power balance with the legs' energy, and how much the
transverse terms matter."""

import jax
import jax.numpy as jnp
import numpy as np
from reference import random_platform, random_poses

import gsp_jax

LEGS = gsp_jax.ILLUSTRATIVE_LEGS  # 8 kg cylinder, 4 kg piston


def _per_leg_legs(seed):
    rng = np.random.default_rng(seed)
    return gsp_jax.Legs(*(jnp.asarray(rng.uniform(0.2, 3.0, 6)) for _ in range(8)))


def test_massless_legs_change_nothing(paper):
    rho = gsp_jax.paper_poses()[2]
    rd, rdd = jnp.full(6, 0.1), jnp.full(6, -0.2)
    np.testing.assert_array_equal(
        gsp_jax.actuator_forces(paper, rho, rd, rdd, legs=gsp_jax.Legs()),
        gsp_jax.actuator_forces(paper, rho, rd, rdd),
    )


def test_virtual_work_equals_lagrange_with_legs():
    """Two formulations written independently: the legs' inertia forces from their
    accelerations (virtual work), and their energies differentiated (Lagrange)."""
    for seed in (0, 1):
        platform = random_platform(seed)
        legs = _per_leg_legs(seed)
        rho = random_poses(seed, 40)
        rho = rho[np.abs(np.asarray(rho[:, 4])) > 0.05]
        k1, k2 = jax.random.split(jax.random.key(seed))
        rd, rdd = jax.random.normal(k1, rho.shape), jax.random.normal(k2, rho.shape)
        ours = gsp_jax.force_analysis(platform, rho, rd, rdd, legs=legs)
        lagrange = jax.vmap(
            lambda r, a, b, legs=legs, platform=platform: gsp_jax.actuator_forces_lagrange(
                platform, r, a, b, legs=legs
            )
        )(rho, rd, rdd)
        ok = np.asarray(ours.condition_number) < 1e4
        scale = np.max(np.abs(np.asarray(ours.forces)), axis=1, keepdims=True)
        assert ok.sum() > 20
        np.testing.assert_array_less(
            np.abs(np.asarray(lagrange - ours.forces))[ok] / scale[ok], 1e-9
        )


def test_power_balance_with_leg_energy(paper):
    """Σ Q_i q̇_i = d/dt(platform + legs energy) along the paper track (no working wrench)."""
    track = gsp_jax.paper_track()

    @jax.jit
    @jax.vmap
    def balance(t):
        rho, rho_dot, rho_ddot = gsp_jax.evaluate_spline(track, t)
        Q = gsp_jax.actuator_forces(paper, rho, rho_dot, rho_ddot, legs=LEGS)

        def energy(s):
            r, rd, _ = gsp_jax.evaluate_spline(track, s)
            return gsp_jax.kinetic_energy(paper, r, rd, LEGS) + gsp_jax.potential_energy(
                paper, r, legs=LEGS
            )

        _, e_dot = jax.jvp(energy, (t,), (jnp.ones_like(t),))
        _, q_dot = jax.jvp(
            lambda s: gsp_jax.leg_lengths(paper, gsp_jax.evaluate_spline(track, s)[0]),
            (t,),
            (jnp.ones_like(t),),
        )
        return Q @ q_dot, e_dot, jnp.abs(Q) @ jnp.abs(q_dot)

    power, e_dot, scale = balance(jnp.linspace(0.1, 4.9, 97))
    assert np.max(np.abs(power)) > 100
    np.testing.assert_array_less(np.abs(power - e_dot), 1e-9 * np.max(scale))


def test_legs_matter_and_transverse_terms_matter(paper):
    """With 12 kg legs on a 15 kg plate the forces change by more than the legless forces
    themselves; the common shortcut that keeps only the piston's weight and axial inertia in
    the prismatic joint (Q ≈ Q_legless - m2 g·u + m2 q̈) recovers almost none of that change:
    the legs' weight and inertia load the joints mostly across the leg axis."""
    track = gsp_jax.paper_track()
    t = jnp.linspace(0.2, 4.8, 24)
    rho, rd, rdd = gsp_jax.sample_spline(track, t)
    without = gsp_jax.force_analysis(paper, rho, rd, rdd).forces
    full = gsp_jax.force_analysis(paper, rho, rd, rdd, legs=LEGS).forces
    change = np.max(np.abs(full - without)) / np.max(np.abs(without))
    assert change > 1.0

    @jax.vmap
    def axial_only(r, a, b):
        g = jnp.array([0.0, 0.0, -gsp_jax.STANDARD_GRAVITY])
        u = gsp_jax.leg_vectors(paper, r)
        u = u / jnp.linalg.norm(u, axis=-1, keepdims=True)
        return -LEGS.m2 * (u @ g) + LEGS.m2 * gsp_jax.leg_accelerations(paper, r, a, b)

    shortcut = without + axial_only(rho, rd, rdd)
    missed = np.max(np.abs(shortcut - full)) / np.max(np.abs(full - without))
    assert missed > 0.9


def test_twist_entry_point_with_legs_and_friction(paper):
    """actuator_forces_twist (P's velocity given) equals the Euler-rate entry point."""
    rho, rd, rdd = (
        x[1] for x in gsp_jax.sample_spline(gsp_jax.paper_track(), jnp.linspace(0.3, 4.7, 12))
    )
    motion = gsp_jax.motion_from_euler(rho, rd, rdd)
    friction = gsp_jax.JointFriction(viscous=50.0, coulomb=10.0, spherical_viscous=2.0)
    ref = gsp_jax.actuator_forces(paper, rho, rd, rdd, legs=LEGS, friction=friction)
    ours = gsp_jax.actuator_forces_twist(
        paper,
        motion.position,
        motion.rotation,
        motion.acceleration,
        motion.omega_body,
        motion.epsilon_body,
        velocity=motion.velocity,
        legs=LEGS,
        friction=friction,
    )
    np.testing.assert_allclose(ours, ref, rtol=1e-12)


def test_paper_table3_with_legs_by_lagrange(paper):
    """`gsp-jax paper`'s Table 3 with legs (virtual work, twist inputs) against Lagrange's
    equations in Euler coordinates, the §7f motion converted to pose rates."""
    from gsp_jax import PAPER_EXTERNAL_WRENCH
    from gsp_jax.internal import ACCELERATION_WORLD, EPSILON_BODY, OMEGA_BODY

    example = gsp_jax.paper_example(samples_per_segment=1)
    for point, rho in enumerate(gsp_jax.paper_poses()):
        if point == 3:  # the singular point: forces set by the condition number
            continue

        def body_rates(rate, accel, rho=rho):
            m = gsp_jax.motion_from_euler(rho, rate, accel)
            return jnp.concatenate([m.velocity, m.omega_body]), m.epsilon_body

        # ω_body is linear in the Euler rates, ε_body affine in the Euler accelerations.
        E = jax.jacfwd(lambda r: body_rates(r, jnp.zeros(6))[0])(jnp.zeros(6))
        rho_dot = jnp.linalg.solve(E, jnp.concatenate([jnp.zeros(3), OMEGA_BODY]))
        eps0 = body_rates(rho_dot, jnp.zeros(6))[1]
        rho_ddot = jnp.concatenate(
            [ACCELERATION_WORLD, jnp.linalg.solve(E[3:, 3:], EPSILON_BODY - eps0)]
        )
        Q = gsp_jax.actuator_forces_lagrange(
            paper, rho, rho_dot, rho_ddot, external_wrench=PAPER_EXTERNAL_WRENCH, legs=LEGS
        )
        scale = np.abs(example.forces_with_legs[point]).max()
        np.testing.assert_allclose(Q, example.forces_with_legs[point], rtol=0, atol=1e-9 * scale)
    # The legs change the forces by 1.5-2.1 times the largest legless force (measured).
    regular = np.arange(6) != 3
    assert np.all((example.legs_change[regular] > 1.2) & (example.legs_change[regular] < 2.5))
