"""Reference Jacobians in the conventions engineers derive by hand, every one by ``jax.jacfwd``
of the leg-vector function (or of Ψ), none written out: what a hand Jacobian is checked
against ([`check_jacobian`][gsp_jax.check_jacobian]).

==================  ===========================================  =================================
convention          maps                                         row i
==================  ===========================================  =================================
``"world"``         ``(v, ω_world) -> q̇``                        ``(u_i, (R b_i) × u_i)``: the
                                                                 classic inverse Jacobian
``"body"``          ``(v, ω_body) -> q̇``                         ``(u_i, b_i × Rᵀ u_i)``
``"world-psi"``     ``(v, ω_world) -> Ψ̇``                        ``2 q_i`` times ``"world"``'s
``"body-psi"``      ``(v, ω_body) -> Ψ̇``                         ``2 q_i`` times ``"body"``'s:
                                                                 [`twist_jacobian`][gsp_jax.twist_jacobian]
``"pose"``          ``ρ̇ -> q̇``                                   ``∂q_i/∂ρ`` in the pose's
                                                                 parametrisation, ``(6, m)``
``"pose-psi"``      ``ρ̇ -> Ψ̇`` at fixed q                        ``∂Ψ_i/∂ρ``: eq. (1)'s ∂Ψ/∂ρ
``"forward-world"`` ``q̇ -> (v, ω_world)``                        the inverse of ``"world"``
``"forward-body"``  ``q̇ -> (v, ω_body)``                         the inverse of ``"body"``
==================  ===========================================  =================================

``v`` is the world-frame velocity of the platform point ``point`` (platform frame, metres;
default its origin P), ``u_i`` the unit vector from A_i to B_i, ``b_i`` the platform anchor in
the platform frame, ``R = R_world_platform``. Columns: m/s and rad/s; rows m/s (``"psi"``:
m²/s). Every function acts on one pose; batch with `jax.vmap`.
"""

from typing import Literal, get_args

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float

from .._linalg import solve_columns
from ..kinematics._kinematics import leg_vectors_pose, split_pose
from ..platform._platform import Platform
from ..poses._parametrisations import Parametrisation, rotation_from_coordinates
from ..poses._rotations import so3_exp

Convention = Literal[
    "world",
    "body",
    "world-psi",
    "body-psi",
    "pose",
    "pose-psi",
    "forward-world",
    "forward-body",
]

#: The conventions of [`reference_jacobian`][gsp_jax.reference_jacobian], in the order of the
#: module's table.
JACOBIAN_CONVENTIONS: tuple[str, ...] = get_args(Convention)


def check_convention(convention) -> None:
    if convention not in JACOBIAN_CONVENTIONS:
        raise ValueError(
            f"convention: expected one of {', '.join(JACOBIAN_CONVENTIONS)}, got {convention!r}"
        )


def _lengths(platform, p_world, R_world_platform, squared: bool) -> Array:
    legs_world = leg_vectors_pose(platform, p_world, R_world_platform)
    squares = jnp.sum(legs_world**2, axis=-1)
    return squares if squared else jnp.sqrt(squares)


def _twist_jacobian(platform, p_world, R, point, frame: str, squared: bool) -> Array:
    """jacfwd at 0 of the leg lengths (or their squares) as the platform point ``point``
    moves by ``dx[:3]`` (world frame) and the platform turns by ``dx[3:]`` about that point
    (world- or platform-frame axis)."""
    point_world = p_world + R @ point

    def perturbed(dx):
        turn = so3_exp(dx[3:])
        R_new = turn @ R if frame == "world" else R @ turn
        return _lengths(platform, point_world + dx[:3] - R_new @ point, R_new, squared)

    return jax.jacfwd(perturbed)(jnp.zeros(6, p_world.dtype))


def reference_jacobian(
    platform: Platform,
    rho: Float[ArrayLike, " m"],
    convention: Convention = "world",
    *,
    parametrisation: Parametrisation = "zxz",
    point: Float[ArrayLike, "3"] | None = None,
) -> Float[Array, "6 k"]:
    """The Jacobian of the mechanism at a pose in ``convention`` (the module's table), by
    autodiff.

    Args:
        platform: the manipulator.
        rho: pose ``(x, y, z, c...)`` in ``parametrisation`` (default Z-X-Z, shape ``(6,)``).
        convention: what the matrix maps; the names say the frame of ω.
        parametrisation: how ``rho`` writes the orientation; ``"pose"`` and ``"pose-psi"``
            differentiate in its coordinates.
        point: for the twist conventions, the platform-frame point (m) whose velocity ``v``
            is (default the origin P).

    Returns:
        ``(6, 6)``, or ``(6, m)`` for ``"pose"`` and ``"pose-psi"``.

    Examples:
        >>> import gsp_jax
        >>> platform = gsp_jax.paper_platform()
        >>> rho = gsp_jax.paper_poses()[0]
        >>> J = reference_jacobian(platform, rho, "world")
        >>> bool(abs(J - gsp_jax.analytic_jacobian(platform, rho)).max() < 1e-6)
        True
    """
    check_convention(convention)
    p_world, R = split_pose(rho, parametrisation)
    point = jnp.zeros(3, p_world.dtype) if point is None else jnp.asarray(point, p_world.dtype)
    if point.shape != (3,):
        raise ValueError(f"point: expected shape (3,), got {point.shape}")
    if convention in ("pose", "pose-psi"):
        squared = convention == "pose-psi"

        def of_pose(pose):
            R_new = rotation_from_coordinates(pose[3:], parametrisation)
            return _lengths(platform, pose[:3], R_new, squared)

        return jax.jacfwd(of_pose)(jnp.asarray(rho, p_world.dtype))
    frame = "body" if "body" in convention else "world"
    J = _twist_jacobian(platform, p_world, R, point, frame, convention.endswith("-psi"))
    if convention.startswith("forward"):
        return solve_columns(J, jnp.eye(6, dtype=J.dtype))
    return J


def jacobian_rate(
    platform: Platform,
    rho: Float[ArrayLike, " m"],
    rho_dot: Float[ArrayLike, " m"],
    convention: Convention = "world",
    *,
    parametrisation: Parametrisation = "zxz",
    point: Float[ArrayLike, "3"] | None = None,
) -> Float[Array, "6 k"]:
    """J̇, the time derivative of [`reference_jacobian`][gsp_jax.reference_jacobian] along a motion
    through ``rho`` with pose rates ``rho_dot`` (in ``parametrisation``), by ``jax.jvp``; it enters
    ``q̈ = J ẋ' + J̇ x'`` for a twist ``x'``. Units: the Jacobian's per second."""
    rho, rho_dot = jnp.asarray(rho), jnp.asarray(rho_dot)
    if rho_dot.shape != rho.shape:
        raise ValueError(f"rho_dot: expected shape {rho.shape}, got {rho_dot.shape}")

    def at(pose):
        return reference_jacobian(
            platform, pose, convention, parametrisation=parametrisation, point=point
        )

    return jax.jvp(at, (rho,), (rho_dot.astype(rho.dtype),))[1]
