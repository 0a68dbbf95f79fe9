"""Position equation Ψ (1), its Jacobians, inverse and forward kinematics, singularity measures.

Frames and units: the pose ``rho = (x, y, z, psi, theta, phi)`` gives the platform origin P in
the world frame (metres) and ``R_world_platform = Rz(psi) Rx(theta) Rz(phi)`` (radians); leg
lengths ``q`` in metres. A *twist* coordinate ``dx = (dp_world, dtheta_body)`` is a small
translation of P in the world frame followed by a small rotation in the platform frame:
``p -> p + dp_world``, ``R -> R @ exp(hat(dtheta_body))``. Every function acts on one example;
batch with `jax.vmap`.
"""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float

from .._checks import check_array, is_concrete
from .._linalg import singular_values, solve
from ..platform._platform import Platform
from ..poses._parametrisations import (
    COORDINATE_COUNTS,
    Parametrisation,
    coordinates_from_rotation,
    pose_size,
    rotation_from_coordinates,
)
from ..poses._rotations import hat, so3_exp

#: Near-singular threshold on the homogenised condition number (see singularity_measures).
NEAR_SINGULAR_CONDITION = 1e3


def leg_vectors_pose(platform: Platform, p_world: Array, R_world_platform: Array) -> Array:
    """l_i = r0 + R01 r_Bi - r_Ai, world frame, shape (6, 3)."""
    return p_world[None, :] + platform.platform_anchors @ R_world_platform.T - platform.base_anchors


def psi_pose(platform: Platform, q: Array, p_world: Array, R_world_platform: Array) -> Array:
    """Ψ(q, ρ) of the paper's eq. (1) at a pose (p, R), by the platform's actuation (prismatic:
    Ψ_i = |r0 + R01 r_Bi - r_Ai|² - q_i²)."""
    legs_world = leg_vectors_pose(platform, p_world, R_world_platform)
    return platform.actuation.psi(platform, q, legs_world)


def actuator_coordinates_pose(platform: Platform, p_world: Array, R_world_platform: Array) -> Array:
    """The actuator coordinates q (``(6,)``) at a pose (p, R), in closed form by the platform's
    actuation (prismatic: the leg lengths, m)."""
    legs_world = leg_vectors_pose(platform, p_world, R_world_platform)
    return platform.actuation.coordinates(platform, legs_world)


def split_pose(rho, parametrisation: Parametrisation = "zxz", name: str = "rho"):
    """``(p_world, R_world_platform)`` of a pose in ``parametrisation``, its shape checked
    (``ValueError`` naming ``name``)."""
    check_array(name, rho, (pose_size(parametrisation),))
    rho = jnp.asarray(rho)
    return rho[:3], rotation_from_coordinates(rho[3:], parametrisation)


def psi(
    platform: Platform,
    q: Float[ArrayLike, "6"],
    rho: Float[ArrayLike, " m"],
    *,
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6"]:
    """The position equation Ψ(q, ρ) of the paper's eq. (1); zero where q and ρ agree.

    Args:
        platform: the manipulator.
        q: actuator coordinates, shape ``(6,)``, in the actuation's unit (prismatic legs:
            leg lengths, metres).
        rho: pose ``(x, y, z, psi, theta, phi)``, metres and radians, shape ``(6,)``; or
            ``(x, y, z, c...)`` in another ``parametrisation`` (see
            [`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]: ``"xyz"`` roll-pitch-yaw,
            ``"quaternion"``, ...).

    Returns:
        ``Ψ_i = |r0 + R01 r_Bi - r_Ai|² - q_i²`` in m², shape ``(6,)``.
    """
    check_array("q", q, (6,))
    p_world, R_world_platform = split_pose(rho, parametrisation)
    return psi_pose(platform, jnp.asarray(q), p_world, R_world_platform)


def jacobians(
    platform: Platform,
    q: Float[ArrayLike, "6"],
    rho: Float[ArrayLike, " m"],
    *,
    parametrisation: Parametrisation = "zxz",
) -> tuple[Float[Array, "6 6"], Float[Array, "6 m"]]:
    """``(dpsi_dq, dpsi_drho)`` of Ψ, both by `jax.jacfwd`.

    For prismatic legs ``dpsi_dq = diag(-2 q)``: Ψ holds ``-q_i²`` (the paper prints
    ``diag(2 q_i)``, dropping the sign; its eq. (15) is right with the true derivative).
    ``dpsi_drho`` (one column per pose
    coordinate of ``parametrisation``) is singular where the parametrisation is (Z-X-Z:
    ``theta = 0``) and at true singularities of the mechanism.
    """
    return jax.jacfwd(partial(psi, parametrisation=parametrisation), argnums=(1, 2))(
        platform, jnp.asarray(q), jnp.asarray(rho)
    )


def leg_vectors(
    platform: Platform, rho: Float[ArrayLike, " m"], *, parametrisation: Parametrisation = "zxz"
) -> Float[Array, "6 3"]:
    """Inverse kinematics: the leg vectors ``l_i = B_i - A_i`` in the world frame, metres
    (``rho`` as in [`psi`][gsp_jax.psi])."""
    return leg_vectors_pose(platform, *split_pose(rho, parametrisation))


def leg_lengths(
    platform: Platform, rho: Float[ArrayLike, " m"], *, parametrisation: Parametrisation = "zxz"
) -> Float[Array, "6"]:
    """Inverse kinematics: the leg lengths ``q_i = |l_i|``, metres, shape ``(6,)`` (``rho``
    as in [`psi`][gsp_jax.psi])."""
    return jnp.linalg.norm(leg_vectors(platform, rho, parametrisation=parametrisation), axis=-1)


def actuator_coordinates(
    platform: Platform, rho: Float[ArrayLike, " m"], *, parametrisation: Parametrisation = "zxz"
) -> Float[Array, "6"]:
    """Inverse kinematics through the platform's actuation: the actuator coordinates q,
    ``(6,)``, in its unit (prismatic legs: the leg lengths, m, as
    [`leg_lengths`][gsp_jax.leg_lengths]; ``rho`` as in [`psi`][gsp_jax.psi])."""
    return actuator_coordinates_pose(platform, *split_pose(rho, parametrisation))


def twist_jacobian_pose(
    platform: Platform, p_world: Array, R_world_platform: Array, q: Array | None = None
) -> Array:
    """∂Ψ/∂(dp_world, dtheta_body) at the actuator coordinates ``q`` and the pose (p, R),
    ``(6, 6)``; ``q`` defaults to the pose's own (Ψ = 0). Forward kinematics passes the
    coordinates it solves for: where Ψ's gradient in the pose depends on q (a crank), the
    Newton step needs it there."""
    if q is None:
        q = actuator_coordinates_pose(platform, p_world, R_world_platform)

    def perturbed(dx):
        return psi_pose(platform, q, p_world + dx[:3], R_world_platform @ so3_exp(dx[3:]))

    return jax.jacfwd(perturbed)(jnp.zeros(6, p_world.dtype))


def twist_jacobian(
    platform: Platform, rho: Float[ArrayLike, " m"], *, parametrisation: Parametrisation = "zxz"
) -> Float[Array, "6 6"]:
    """∂Ψ/∂(dp_world, dtheta_body) at the pose: Ψ's Jacobian in twist coordinates (jacfwd at 0).

    Row i is ``2 (l_i, r_Bi × R^T l_i)``. Regular at ``theta = 0``; singular only where the
    mechanism is. ``dpsi_drho = twist_jacobian @ blockdiag(I3, Γ1)`` (Γ1 of eq. (10)). Other
    conventions (ω in the world frame, unit rows, ...):
    [`reference_jacobian`][gsp_jax.reference_jacobian].

    Returns:
        shape ``(6, 6)``: rows m², translational columns per metre, rotational per radian.
    """
    return twist_jacobian_pose(platform, *split_pose(rho, parametrisation))


def analytic_jacobian(
    platform: Platform, rho: Float[ArrayLike, " m"], *, parametrisation: Parametrisation = "zxz"
) -> Float[Array, "6 6"]:
    """The classic hand-derived Jacobian, kept only to cross-check autodiff.

    ``q_dot = J @ (v_world, omega_world)``: row i is ``(u_i, (R b_i) × u_i)`` with ``u_i`` the
    unit leg vector. Relation: ``twist_jacobian = diag(2q) @ J @ blockdiag(I3, R)``; it is
    [`reference_jacobian`][gsp_jax.reference_jacobian]'s ``"world"`` convention, there by autodiff.
    """
    p_world, R = split_pose(rho, parametrisation)
    legs_world = leg_vectors_pose(platform, p_world, R)
    u_world = legs_world / jnp.linalg.norm(legs_world, axis=-1, keepdims=True)
    arms_world = platform.platform_anchors @ R.T
    return jnp.concatenate([u_world, jnp.cross(arms_world, u_world)], axis=-1)


def characteristic_length(platform: Platform) -> Array:
    """RMS distance of the platform anchors from the plate centre, metres."""
    return jnp.sqrt(jnp.mean(jnp.sum(platform.platform_anchors**2, axis=-1)))


class SingularityMeasures(NamedTuple):
    """Distance to singularity of one pose.

    ``condition_number`` (recommended) and ``min_singular_value`` are of the homogenised
    Jacobian ``diag(1/(2q)) @ twist_jacobian @ blockdiag(I3, I3/L)``: rows are unit leg
    directions and moment arms divided by L, all dimensionless, so the number does not change
    with the choice of units or with the leg lengths. ``raw_*`` are of ``twist_jacobian`` as
    it is, whose entries mix m and m² and whose scale grows with the legs.
    ``near_singular`` is ``condition_number > threshold`` or a non-finite value.
    """

    condition_number: Array
    min_singular_value: Array
    raw_condition_number: Array
    raw_min_singular_value: Array
    near_singular: Array


def homogenised_jacobian(J: Array, length) -> Array:
    """``diag(1/|J_i,xyz|) @ J @ blockdiag(I3, I3/L)``: the rows of the twist Jacobian scaled
    to unit translational parts, dimensionless. Whatever the actuation, row i's translational
    part is Ψ_i's gradient in the platform's position; for prismatic legs it is ``2 l_i``, so
    the scale is ``1/(2q)`` exactly and the rows are the unit leg directions and their moment
    arms over L."""
    scale = jnp.concatenate([jnp.ones(3, J.dtype), jnp.full(3, 1 / length, J.dtype)])
    return J / jnp.linalg.norm(J[:, :3], axis=-1)[:, None] * scale[None, :]


def _condition_and_smallest(A):
    s = singular_values(A)
    return s[0] / s[-1], s[-1]


@jax.jit
def homogenised_condition(J, length) -> Array:
    """``condition_number`` of [`SingularityMeasures`][gsp_jax.SingularityMeasures] alone (one SVD
    rather than two): what force analyses flag by."""
    return _condition_and_smallest(homogenised_jacobian(J, length))[0]


@jax.jit
def measures_from_twist_jacobian(J, length, threshold) -> SingularityMeasures:
    # Both matrices' singular values by one vmapped call: the program then holds the Jacobi
    # sweeps once, not twice (XLA compiles each copy).
    both = jnp.stack([homogenised_jacobian(J, length), J])
    (cond, raw_cond), (smin, raw_smin) = jax.vmap(_condition_and_smallest)(both)
    near = ~(cond <= threshold)
    return SingularityMeasures(cond, smin, raw_cond, raw_smin, near)


def singularity_measures(
    platform: Platform,
    rho: Float[ArrayLike, " m"],
    *,
    length_scale: float | None = None,
    threshold: float = NEAR_SINGULAR_CONDITION,
    parametrisation: Parametrisation = "zxz",
) -> SingularityMeasures:
    """Condition numbers and smallest singular values of the twist Jacobian at a pose.

    Args:
        platform: the manipulator.
        rho: pose, metres and radians, shape ``(6,)`` (or as in [`psi`][gsp_jax.psi] for another
            ``parametrisation``; the measures are of the mechanism, whatever it is).
        length_scale: L in metres for the homogenised measures (default: RMS radius
            of the platform anchors, [`characteristic_length`][gsp_jax.characteristic_length]).
        threshold: homogenised condition number above which the pose is flagged near-singular
            (default ``NEAR_SINGULAR_CONDITION = 1e3``: leg forces then amplify the load on the
            platform a thousandfold).
    """
    args = (platform, rho, length_scale, threshold)
    if is_concrete(*args):  # eager: one compiled program, not one per operation
        args = (platform, jnp.asarray(rho), length_scale, threshold)
        return _measures_program(*args, parametrisation=parametrisation)
    return _measures(*args, parametrisation=parametrisation)


def _measures(platform, rho, length_scale, threshold, *, parametrisation):
    p_world, R_world_platform = split_pose(rho, parametrisation)
    length = characteristic_length(platform) if length_scale is None else length_scale
    J = twist_jacobian_pose(platform, p_world, R_world_platform)
    return measures_from_twist_jacobian(J, length, threshold)


_measures_program = jax.jit(_measures, static_argnames="parametrisation")


class ForwardKinematicsResult(NamedTuple):
    """Result of [`forward_kinematics`][gsp_jax.forward_kinematics].

    Attributes:
        rho: pose ``(x, y, z, psi, theta, phi)``, metres and radians; its Euler angles are on
            the branch nearest ``rho0`` (see [`euler_angles`][gsp_jax.euler_angles]).
        position: platform origin in the world frame, metres, shape ``(3,)``.
        rotation: ``R_world_platform``, shape ``(3, 3)`` (regular where ``rho`` is not: θ = 0).
        converged: whether ``max |leg_lengths - q| <= tol`` was reached.
        residual: ``max |leg_lengths - q|`` at the returned pose, metres.
        iterations: Newton steps taken.
    """

    rho: Array
    position: Array
    rotation: Array
    converged: Array
    residual: Array
    iterations: Array


@partial(jax.custom_jvp, nondiff_argnums=(0,))
def _newton(max_iter, tol, platform, q, p0, R0):
    def residual(p, R):
        return jnp.max(jnp.abs(actuator_coordinates_pose(platform, p, R) - q))

    def cond(state):
        p, R, it, res = state
        return (it < max_iter) & (res > tol)

    def body(state):
        p, R, it, _ = state
        J = twist_jacobian_pose(platform, p, R, q)
        dx = -solve(J, psi_pose(platform, q, p, R))
        p, R = p + dx[:3], R @ so3_exp(dx[3:])
        return p, R, it + 1, residual(p, R)

    p, R, it, _ = jax.lax.while_loop(cond, body, (p0, R0, jnp.int32(0), residual(p0, R0)))
    return p, R, it


@_newton.defjvp
def _newton_jvp(max_iter, primals, tangents):
    # Implicit function theorem at Ψ(q, p, R) = 0: J_twist dx = -(∂Ψ/∂platform dP + ∂Ψ/∂q dq).
    tol, platform, q, p0, R0 = primals
    _, d_platform, d_q, _, _ = tangents
    p, R, it = _newton(max_iter, tol, platform, q, p0, R0)
    _, d_psi = jax.jvp(lambda pl, qq: psi_pose(pl, qq, p, R), (platform, q), (d_platform, d_q))
    dx = -solve(twist_jacobian_pose(platform, p, R, q), d_psi)
    d_it = jnp.zeros((), dtype=jax.dtypes.float0)
    return (p, R, it), (dx[:3], R @ hat(dx[3:]), d_it)


def forward_kinematics(
    platform: Platform,
    q: Float[ArrayLike, "6"],
    rho0: Float[ArrayLike, " m"],
    *,
    tol: float | None = None,
    max_iter: int = 50,
    parametrisation: Parametrisation = "zxz",
) -> ForwardKinematicsResult:
    """The pose whose leg lengths are ``q``, by Newton–Raphson on Ψ from the guess ``rho0``.

    Steps are taken in twist coordinates ([`twist_jacobian`][gsp_jax.twist_jacobian]), so θ = 0 is a
    regular point. Differentiable in ``q`` and ``platform`` by implicit differentiation (the loop is
    not unrolled); the derivatives of ``position`` and ``rotation`` exist wherever the mechanism is
    regular, those of ``rho``'s Euler angles only away from θ = 0.

    Args:
        platform: the manipulator.
        q: actuator coordinates, shape ``(6,)`` (prismatic legs: leg lengths, metres, all
            > 0).
        rho0: initial guess, metres and radians, shape ``(6,)``. FK has several solutions
            (assembly modes) and Newton finds the one whose basin holds ``rho0``; near a
            singularity two modes lie close together, and a guess a few centimetres off may
            converge to the neighbouring one (a valid solution, flagged converged).
        tol: convergence tolerance on ``max |coordinates - q|``, in q's unit (default
            ``1e3 · eps`` of the dtype times the coordinates' scale: ``max(q)`` for lengths,
            ~2e-13 m per metre of leg in float64; π for crank angles).
        max_iter: Newton step limit.
        parametrisation: how ``rho0`` and the returned ``rho`` write the orientation (see
            [`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]); the solve itself never uses it.

    Returns:
        a [`ForwardKinematicsResult`][gsp_jax.ForwardKinematicsResult]; an unreachable leg set gives
        ``converged = False``.
    """
    check_array("q", q, (6,), positive=platform.actuation.positive_coordinates)
    check_array("rho0", rho0, (pose_size(parametrisation),))
    q = jnp.asarray(q)
    rho0 = jnp.asarray(rho0, dtype=q.dtype)
    if tol is None:
        tol = 1e3 * jnp.finfo(q.dtype).eps * platform.actuation.coordinate_scale(q)
    return _forward_kinematics(
        platform, q, rho0, jnp.asarray(tol, q.dtype), max_iter, parametrisation
    )


@partial(jax.jit, static_argnums=(4, 5))
def _forward_kinematics(
    platform, q, rho0, tol, max_iter, parametrisation
) -> ForwardKinematicsResult:
    R0 = rotation_from_coordinates(rho0[3:], parametrisation)
    p, R, it = _newton(max_iter, tol, platform, q, rho0[:3], R0)
    residual = jnp.max(jnp.abs(actuator_coordinates_pose(platform, p, R) - q))
    converged = residual <= tol
    rho = jnp.concatenate([p, coordinates_from_rotation(R, parametrisation, rho0[3:])])
    return ForwardKinematicsResult(rho, p, R, converged, residual, it)


def sample_poses(
    key: Array,
    num: int,
    center: Float[ArrayLike, " m"],
    *,
    translation: float = 0.2,
    rotation: float = 0.3,
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "num m"]:
    """Poses drawn uniformly in a box around ``center``.

    Args:
        key: a ``jax.random`` key.
        num: how many poses.
        center: pose ``(x, y, z, psi, theta, phi)``, metres and radians; or in another
            ``parametrisation``.
        translation: half-width of the box in x, y, z, metres. The default, 0.2 m, suits a
            machine the size of the paper's; give a fraction of a smaller machine's stroke.
        rotation: half-width of the box in each orientation coordinate, radians, for the
            three-angle parametrisations and the rotation vector; for a quaternion or a
            matrix, in each component of a rotation vector ``δ`` (platform frame) turning
            the centre's orientation: ``R = R_center · exp(δ)``.

    Returns:
        shape ``(num, m)``, dtype of ``center``. Not checked against stroke limits: see
        [`leg_lengths`][gsp_jax.leg_lengths].
    """
    check_array("center", center, (pose_size(parametrisation),))
    center = jnp.asarray(center)
    half = jnp.asarray([translation] * 3 + [rotation] * 3, center.dtype)
    box = half[None, :] * jax.random.uniform(key, (num, 6), center.dtype, -1, 1)
    if COORDINATE_COUNTS[parametrisation] == 3:
        return center[None, :] + box
    R_center = rotation_from_coordinates(center[3:], parametrisation)

    def turned(delta):
        R = R_center @ so3_exp(delta)
        return coordinates_from_rotation(R, parametrisation, reference=center[3:])

    coordinates = jax.vmap(turned)(box[:, 3:])
    return jnp.concatenate([center[None, :3] + box[:, :3], coordinates], axis=1)


def leg_accelerations(
    platform: Platform,
    rho: Float[ArrayLike, " m"],
    rho_dot: Float[ArrayLike, " m"],
    rho_ddot: Float[ArrayLike, " m"],
    *,
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6"]:
    """q̈ = (∂q/∂ρ) ρ̈ + ρ̇ᵀ (∂²q/∂ρ²) ρ̇ of the actuator coordinates (prismatic legs: the leg
    lengths, m/s²), by nested jvp (one state; batch with vmap; ``rho`` as in
    [`psi`][gsp_jax.psi])."""
    rho, rho_dot, rho_ddot = (jnp.asarray(x) for x in (rho, rho_dot, rho_ddot))

    def q(r):
        return actuator_coordinates(platform, r, parametrisation=parametrisation)

    def q_dot(r):
        return jax.jvp(q, (r,), (rho_dot,))[1]

    return jax.jvp(q_dot, (rho,), (rho_dot,))[1] + jax.jvp(q, (rho,), (rho_ddot,))[1]
