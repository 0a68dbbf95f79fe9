"""Cartesian stiffness and compliance of the platform from the stiffness of its legs.

Frames and reference point: a small displacement ``δx = (δp_world, δθ)`` of the platform (P
moved by ``δp_world``, then rotated by ``δθ``) changes the leg lengths by ``δq = J_u δx``, with
``J_u = diag(1/(2q)) @ twist_jacobian`` (rows ``(u_i, b_i × Rᵀu_i)`` for ``δθ`` in the platform
frame). Legs as springs of stiffness ``k_i`` (N/m, along the leg) then resist with the wrench
``-K δx``, ``K = J_uᵀ diag(k) J_u``: force in the world frame, moment about P. Only the legs'
elastic stiffness is included; the geometric stiffness of legs under preload (``Q_i`` times the
rate of change of ``u_i``) is not.
"""

from functools import partial
from typing import Literal

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float

from .._checks import check_array
from .._linalg import solve_columns
from ..kinematics._kinematics import leg_vectors_pose, split_pose, twist_jacobian_pose
from ..platform._platform import Platform
from ..poses._parametrisations import Parametrisation

Frame = Literal["body", "world"]


def cartesian_stiffness(
    platform: Platform,
    rho: Float[ArrayLike, " m"],
    leg_stiffness: Float[ArrayLike, "*legs"],
    *,
    frame: Frame = "body",
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6 6"]:
    """The platform's 6x6 stiffness matrix ``K = J_uᵀ diag(k) J_u`` at a pose.

    Args:
        platform: the manipulator.
        rho: pose ``(x, y, z, psi, theta, phi)``, m and rad, shape ``(6,)``; or in another
            ``parametrisation`` ([`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]). K does not depend
            on it: ``δx`` is a twist-like displacement, not a change of the pose coordinates.
        leg_stiffness: ``k_i`` along each leg, N/m: a scalar or shape ``(6,)``, all > 0.
        frame: frame of the rotational part. ``"body"``: ``δθ`` and the moment about P in the
            platform frame; ``"world"``: both in the world frame.

    Returns:
        K, shape ``(6, 6)``, symmetric positive semi-definite (singular where the mechanism
        is): blocks N/m, N/rad and N m/rad; the wrench ``(f_world, m)`` resisting ``δx``
        is ``-K @ δx``.
    """
    p_world, R_world_platform = split_pose(rho, parametrisation)
    if jnp.shape(leg_stiffness) not in ((), (6,)):
        raise ValueError(
            f"leg_stiffness: expected a scalar or shape (6,), got {jnp.shape(leg_stiffness)}"
        )
    check_array("leg_stiffness", leg_stiffness, jnp.shape(leg_stiffness), positive=True)
    if frame not in ("body", "world"):
        raise ValueError(f"frame: expected 'body' or 'world', got {frame!r}")
    k = jnp.broadcast_to(jnp.asarray(leg_stiffness, p_world.dtype), (6,))
    return _stiffness(platform, p_world, R_world_platform, k, frame)


@partial(jax.jit, static_argnames=("frame",))
def _stiffness(platform, p, R, k, frame):
    q = jnp.linalg.norm(leg_vectors_pose(platform, p, R), axis=-1)
    J_u = twist_jacobian_pose(platform, p, R) / (2 * q)[:, None]
    if frame == "world":  # δθ_body = Rᵀ δθ_world
        J_u = jnp.concatenate([J_u[:, :3], J_u[:, 3:] @ R.T], axis=1)
    return J_u.T @ (k[:, None] * J_u)


def cartesian_compliance(
    platform: Platform,
    rho: Float[ArrayLike, " m"],
    leg_stiffness: Float[ArrayLike, "*legs"],
    *,
    frame: Frame = "body",
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6 6"]:
    """``K⁻¹``: the displacement ``δx`` under a small wrench ``w`` is ``C @ w`` (same frames
    and units as [`cartesian_stiffness`][gsp_jax.cartesian_stiffness], inverted). Grows without
    bound towards a singularity; check [`singularity_measures`][gsp_jax.singularity_measures] there.
    """
    K = cartesian_stiffness(
        platform, rho, leg_stiffness, frame=frame, parametrisation=parametrisation
    )
    return solve_columns(K, jnp.eye(6, dtype=K.dtype))
