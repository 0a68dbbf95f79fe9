"""Friction in the legs' joints: viscous and smoothed Coulomb friction in the prismatic joints,
viscous friction in the spherical joints at B_i (Tsai's no-spin leg model, as in
[`Legs`][gsp_jax.Legs])."""

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike

from ..kinematics._kinematics import leg_vectors_pose
from ._legs import per_leg


class JointFriction(NamedTuple):
    """Friction in the legs' joints; each field a scalar or one value per leg ``(6,)``.

    Attributes:
        viscous: prismatic joints, N s/m: ``c_v q̇_i``.
        coulomb: prismatic joints, N: ``F_c tanh(q̇_i / smoothing_speed)`` (smoothed sign, so
            that forces and their gradients stay continuous through zero speed).
        smoothing_speed: m/s, the width of that smoothing.
        spherical_viscous: spherical joints at B_i, N m s/rad: a torque ``-c_s ω_rel`` on the
            platform, ``ω_rel`` the platform's angular velocity relative to leg i, whose own
            angular velocity is ``u_i × u̇_i`` (Tsai's simplification: no spin about the leg
            axis; exact for legs whose axial inertia and spin friction are zero).

    With friction, Q_i is the force the actuator exerts in its prismatic joint: what the
    platform needs plus what the prismatic friction takes; the spherical friction enters the
    platform's wrench by virtual work.
    """

    viscous: ArrayLike = 0.0
    coulomb: ArrayLike = 0.0
    smoothing_speed: ArrayLike = 1e-3
    spherical_viscous: ArrayLike = 0.0


def friction_terms(platform, motion, q, J, friction: JointFriction) -> tuple[Array, Array]:
    """The spherical joints' friction wrench (twist coordinates, like F1 of (12)) and the
    prismatic joints' friction forces along the legs, N, ``(6,)``, at one state.

    ``q``: leg lengths, m; ``J``: the twist Jacobian of Ψ at the motion's pose. ``ValueError``
    for an actuation without a prismatic joint in each leg (`Actuation.leg_bodies`).
    """
    if not platform.actuation.leg_bodies:
        raise ValueError(
            f"friction: prismatic joints' friction, which a {platform.actuation.name!r} "
            "actuation's legs do not have; give friction=None"
        )
    c_v, f_c, v_s, c_s = per_leg(friction, q.dtype)
    R, arms_body = motion.rotation, platform.platform_anchors
    legs_world = leg_vectors_pose(platform, motion.position, R)
    twist = jnp.concatenate([motion.velocity, motion.omega_body])
    q_dot = J @ twist / (2 * q)

    def omega_relative_body(tw):
        leg_rates_world = tw[None, :3] + jnp.cross(tw[None, 3:], arms_body) @ R.T
        omega_legs_world = jnp.cross(legs_world, leg_rates_world) / (q**2)[:, None]
        return tw[None, 3:] - omega_legs_world @ R

    omega_rel, pullback = jax.vjp(omega_relative_body, twist)
    (spherical_wrench,) = pullback(-c_s[:, None] * omega_rel)
    return spherical_wrench, c_v * q_dot + f_c * jnp.tanh(q_dot / v_s)
