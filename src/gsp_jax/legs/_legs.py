"""Legs with mass: each leg a cylinder and a piston, their gravity and inertia mapped to the
platform's twist coordinates by virtual work (Tsai, J. Mech. Des. 2000).

Leg i runs from A_i (universal joint, base) to B_i (spherical joint, platform) along the unit
vector ``u_i``. The cylinder's centre of mass is at ``A_i + e1 u_i``, the piston's at
``B_i - e2 u_i``; both turn with the leg's angular velocity ``ω_i = u_i × u̇_i`` and no spin about
the leg axis (Tsai's simplification, exact when the axial inertias are zero), so their angular
acceleration is ``u_i × ü_i``. About its centre of mass each body has the inertia
``I_perp (1 - u uᵀ) + I_axial u uᵀ`` in the world frame.

With legs, Q_i is the force in the prismatic joint (its power is ``Q_i q̇_i``), no longer the
whole force the leg puts on the platform: the legs' weight and inertia also load the joints
across the leg axis, and the virtual-work sum keeps those transverse terms.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike

from ..kinematics._kinematics import leg_vectors_pose
from ..poses._motion import pose_at
from ..poses._rotations import so3_exp


class Legs(NamedTuple):
    """Mass properties of the six legs; each field a scalar or one value per leg ``(6,)``.

    Attributes:
        m1: cylinder mass, kg. e1: distance of its centre of mass from A_i along the leg, m.
        i1_perp, i1_axial: cylinder inertia about its centre of mass across and along the
            leg, kg m².
        m2: piston mass, kg. e2: distance of its centre of mass from B_i back along the leg, m.
        i2_perp, i2_axial: piston inertia about its centre of mass, kg m².
    """

    m1: ArrayLike = 0.0
    e1: ArrayLike = 0.0
    i1_perp: ArrayLike = 0.0
    i1_axial: ArrayLike = 0.0
    m2: ArrayLike = 0.0
    e2: ArrayLike = 0.0
    i2_perp: ArrayLike = 0.0
    i2_axial: ArrayLike = 0.0


def per_leg(params, dtype):
    """A NamedTuple of scalars or ``(6,)`` values with every field broadcast to ``(6,)``."""
    return type(params)(*(jnp.broadcast_to(jnp.asarray(x, dtype), (6,)) for x in params))


def leg_geometry(platform, p_world, R_world_platform):
    """Unit leg vectors u_i and the platform anchors B_i, both world frame, ``(6, 3)``."""
    legs_world = leg_vectors_pose(platform, p_world, R_world_platform)
    B_world = legs_world + platform.base_anchors
    return legs_world / jnp.linalg.norm(legs_world, axis=-1, keepdims=True), B_world


def centres_of_mass(platform, legs, u_world, B_world):
    """The cylinders' and pistons' centres of mass, ``A_i + e1 u_i`` and ``B_i - e2 u_i``,
    world frame, ``(6, 3)`` each (``legs`` broadcast per leg); ``ValueError`` for an actuation
    whose legs are not cylinder and piston (`Actuation.leg_bodies`)."""
    _check_bodies(platform)
    c1 = platform.base_anchors + legs.e1[:, None] * u_world
    return c1, B_world - legs.e2[:, None] * u_world


def legs_wrench(platform, motion, legs: Legs, gravity) -> Array:
    """The legs' gravity and inertia as a wrench in the platform's twist coordinates.

    Dual to ``δx = (δp_world, δθ_body)`` like F1 of (12): its virtual work is that of the
    legs' gravity and inertia forces under the leg motion that ``δx`` induces.
    """
    _check_bodies(platform)
    R, dtype = motion.rotation, motion.rotation.dtype
    legs = per_leg(legs, dtype)

    def geometry_at(t):  # second-order motion of the platform about this instant
        return leg_geometry(platform, *pose_at(motion, t))

    def rates(t):
        return jax.jvp(geometry_at, (t,), (jnp.ones_like(t),))

    zero = jnp.zeros((), dtype)
    ((u, B), (u_dot, B_dot)), (_, (u_ddot, B_ddot)) = jax.jvp(
        rates, (zero,), (jnp.ones_like(zero),)
    )
    del B, B_dot
    omega = jnp.cross(u, u_dot)
    alpha = jnp.cross(u, u_ddot)
    g_world = jnp.stack([zero, zero, -jnp.asarray(gravity, dtype)])
    f1 = legs.m1[:, None] * (g_world[None] - legs.e1[:, None] * u_ddot)
    f2 = legs.m2[:, None] * (g_world[None] - (B_ddot - legs.e2[:, None] * u_ddot))

    def inertia_moment(i_perp, i_axial):
        def apply(w):  # I w with I = I_perp (1 - u uᵀ) + I_axial u uᵀ
            along = jnp.sum(u * w, axis=-1, keepdims=True) * u
            return i_perp[:, None] * (w - along) + i_axial[:, None] * along

        return -apply(alpha) - jnp.cross(omega, apply(omega))

    moments = inertia_moment(legs.i1_perp, legs.i1_axial) + inertia_moment(
        legs.i2_perp, legs.i2_axial
    )

    def bodies(dx):  # centres of mass and leg directions after a small platform twist dx
        u_dx, B_dx = leg_geometry(platform, motion.position + dx[:3], R @ so3_exp(dx[3:]))
        return *centres_of_mass(platform, legs, u_dx, B_dx), u_dx

    _, pullback = jax.vjp(bodies, jnp.zeros(6, dtype))
    # Virtual work of a moment M on the leg rotation δθ = u × δu is δu · (M × u).
    (wrench,) = pullback((f1, f2, jnp.cross(moments, u)))
    return wrench


def _check_bodies(platform) -> None:
    """``ValueError`` naming ``legs`` for an actuation whose legs are not a cylinder and a
    piston (`Actuation.leg_bodies`); checked while tracing (the actuation's kind is static)."""
    if not platform.actuation.leg_bodies:
        raise ValueError(
            f"legs: cylinder-and-piston legs, which a {platform.actuation.name!r} actuation "
            "does not have; give legs=None"
        )
