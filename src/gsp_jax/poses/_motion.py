"""Rigid-body motion of the platform: the twist form of a motion given by pose rates, Γ1 (10)
and K1 (12).

Body (platform-frame) angular velocity and acceleration unless a name says ``_world``; pose
rates ``rho_dot``, ``rho_ddot`` are time derivatives of ``(x, y, z, psi, theta, phi)``.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float

from ._rotations import euler_rate_matrix, rotation_matrix, so3_exp


class RigidMotion(NamedTuple):
    """The platform's motion at one instant, in twist form.

    Attributes:
        position: platform origin P in the world frame, m, ``(3,)``.
        rotation: ``R_world_platform``, ``(3, 3)``.
        velocity: velocity of P in the world frame, m/s, ``(3,)``.
        acceleration: acceleration of P in the world frame, m/s², ``(3,)``.
        omega_body: angular velocity in the platform frame, rad/s, ``(3,)``.
        epsilon_body: angular acceleration in the platform frame, rad/s², ``(3,)``.
    """

    position: Array
    rotation: Array
    velocity: Array
    acceleration: Array
    omega_body: Array
    epsilon_body: Array


def pose_at(motion: RigidMotion, t) -> tuple[Array, Array]:
    """``(p, R)`` of the motion's second-order expansion about this instant, at time ``t``:
    ``p + v t + a t²/2`` and ``R exp(ω t + ε t²/2)`` (body frame), exact in its first and
    second derivatives at ``t = 0``: what nested jvp of a pose-dependent quantity needs."""
    p = motion.position + motion.velocity * t + 0.5 * motion.acceleration * t**2
    R = motion.rotation @ so3_exp(motion.omega_body * t + 0.5 * motion.epsilon_body * t**2)
    return p, R


def motion_from_euler(rho, rho_dot, rho_ddot) -> RigidMotion:
    """Twist form of a motion given by pose rates.

    ``omega = Γ1 Δ̇`` and ``epsilon = Γ1 Δ̈ + Γ̇1 Δ̇`` (Δ = Euler angles), Γ̇1 by ``jax.jvp``.
    """
    rho, rho_dot, rho_ddot = (jnp.asarray(x) for x in (rho, rho_dot, rho_ddot))
    angles, rates, accels = rho[3:], rho_dot[3:], rho_ddot[3:]
    Gamma1, Gamma1_dot = jax.jvp(euler_rate_matrix, (angles,), (rates,))
    return RigidMotion(
        position=rho[:3],
        rotation=rotation_matrix(angles),
        velocity=rho_dot[:3],
        acceleration=rho_ddot[:3],
        omega_body=Gamma1 @ rates,
        epsilon_body=Gamma1 @ accels + Gamma1_dot @ rates,
    )


def k1_matrix(angles: Float[ArrayLike, "3"]) -> Float[Array, "6 6"]:
    """K1 of eq. (12): ``blockdiag(I3, Γ1)``, the map from pose rates to the twist."""
    Gamma1 = euler_rate_matrix(angles)
    zero = jnp.zeros_like(Gamma1)
    return jnp.block([[jnp.eye(3, dtype=Gamma1.dtype), zero], [zero, Gamma1]])
