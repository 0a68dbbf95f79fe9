"""Pose parametrisations: the orientation part of a pose in the conventions engineers use, and
the map from its rates to the body angular velocity, by autodiff of one rotation function each.

A pose is ``(x, y, z, c...)``: the platform origin P in the world frame (metres) followed by the
orientation's coordinates ``c`` in one of:

==============  =====  ==========================================================================
name            ``c``  ``R_world_platform``
==============  =====  ==========================================================================
``"zxz"``       3      ``Rz(psi) Rx(theta) Rz(phi)``, ``c = (psi, theta, phi)``: the paper's
                       proper Euler angles (the default everywhere). Degenerate at θ = 0.
``"xyz"``       3      ``Rz(yaw) Ry(pitch) Rx(roll)``, ``c = (roll, pitch, yaw)``: roll about the
                       fixed X axis, then pitch about the fixed Y, then yaw about the fixed Z
                       (PI's U-V-W). Degenerate at pitch = ±π/2.
``"zyx"``       3      the same matrix with ``c = (yaw, pitch, roll)``: yaw about Z, pitch about
                       the new y, roll about the newest x (intrinsic Z-Y'-X'', aerospace).
``"quaternion"`` 4     unit quaternion ``c = (qw, qx, qy, qz)``, scalar first; ``c`` is
                       normalised first, so its rates along ``c`` itself turn nothing.
``"rotvec"``    3      rotation vector ``c = angle · axis`` (radians, world = platform frame
                       axis), ``exp(hat(c))``. Regular everywhere but the sphere ``|c| = 2π``.
``"matrix"``    9      ``R`` itself, row by row.
==============  =====  ==========================================================================

Angles in radians. The rate maps come from
[`rotation_from_coordinates`][gsp_jax.rotation_from_coordinates] by ``jax.jvp``: ``hat(omega_body) =
Rᵀ Ṙ``; nothing is derived by hand. Every function acts on one example; batch with `jax.vmap`.
"""

from typing import Literal

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float

from ._motion import RigidMotion, motion_from_euler
from ._rotations import euler_angles, rot_x, rot_z, rotation_matrix, so3_exp, wrap_angle

Parametrisation = Literal["zxz", "xyz", "zyx", "quaternion", "rotvec", "matrix"]

#: Number of orientation coordinates of each parametrisation.
COORDINATE_COUNTS: dict[str, int] = {
    "zxz": 3,
    "xyz": 3,
    "zyx": 3,
    "quaternion": 4,
    "rotvec": 3,
    "matrix": 9,
}

#: The parametrisations, in the order of the table above.
PARAMETRISATIONS: tuple[str, ...] = tuple(COORDINATE_COUNTS)


def check_parametrisation(parametrisation) -> int:
    """The coordinate count, or ``ValueError`` naming the argument for an unknown name."""
    if parametrisation not in COORDINATE_COUNTS:
        raise ValueError(
            f"parametrisation: expected one of {', '.join(PARAMETRISATIONS)}, got "
            f"{parametrisation!r}"
        )
    return COORDINATE_COUNTS[parametrisation]


def pose_size(parametrisation) -> int:
    """Entries of a pose in ``parametrisation``: 3 for the position plus its coordinates."""
    return 3 + check_parametrisation(parametrisation)


def _rot_y(angle: Array) -> Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    one, zero = jnp.ones_like(c), jnp.zeros_like(c)
    return jnp.stack(
        [jnp.stack([c, zero, s]), jnp.stack([zero, one, zero]), jnp.stack([-s, zero, c])]
    )


def _quaternion_matrix(quaternion: Array) -> Array:
    w, x, y, z = quaternion / jnp.sqrt(quaternion @ quaternion)
    return jnp.stack(
        [
            jnp.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)]),
            jnp.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)]),
            jnp.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]),
        ]
    )


def rotation_from_coordinates(
    coordinates: Float[ArrayLike, " n"], parametrisation: Parametrisation = "zxz"
) -> Float[Array, "3 3"]:
    """``R_world_platform`` of orientation coordinates (see the module's table).

    Examples:
        >>> import jax.numpy as jnp
        >>> R = rotation_from_coordinates(jnp.array([0.0, 0.5, 0.0]), "xyz")  # pitch 0.5 rad
        >>> round(float(R[0, 2]), 6)  # sin(0.5)
        0.479426
    """
    n = check_parametrisation(parametrisation)
    c = jnp.asarray(coordinates)
    if c.shape != (n,):
        raise ValueError(
            f"coordinates: expected shape ({n},) for {parametrisation!r}, got {c.shape}"
        )
    if parametrisation == "zxz":
        return rotation_matrix(c)
    if parametrisation == "xyz":
        return rot_z(c[2]) @ _rot_y(c[1]) @ rot_x(c[0])
    if parametrisation == "zyx":
        return rot_z(c[0]) @ _rot_y(c[1]) @ rot_x(c[2])
    if parametrisation == "quaternion":
        return _quaternion_matrix(c)
    if parametrisation == "rotvec":
        return so3_exp(c)
    return c.reshape(3, 3)


def _roll_pitch_yaw(R: Array, reference: Array, principal: bool) -> Array:
    """``(roll, pitch, yaw)`` of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` on the branch nearest
    ``reference`` (``principal``: the one with |pitch| <= π/2); at gimbal lock (pitch = ±π/2)
    roll is the reference's."""
    cos_pitch = jnp.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2)
    pitch = jnp.arctan2(-R[2, 0], cos_pitch)
    locked = cos_pitch < 64 * jnp.finfo(R.dtype).eps
    one = jnp.ones_like(pitch)
    roll = jnp.arctan2(jnp.where(locked, 0 * one, R[2, 1]), jnp.where(locked, one, R[2, 2]))
    roll = jnp.where(locked, reference[0], roll)
    candidates = jnp.stack([jnp.stack([roll, pitch]), jnp.stack([roll + jnp.pi, jnp.pi - pitch])])

    def yaw_of(roll_pitch):
        # Rz(yaw) = R Rx(roll)ᵀ Ry(pitch)ᵀ.
        M = R @ rot_x(roll_pitch[0]).T @ _rot_y(roll_pitch[1]).T
        return jnp.arctan2(M[1, 0], M[0, 0])

    yaws = jax.vmap(yaw_of)(candidates)
    triples = jnp.concatenate([candidates, yaws[:, None]], axis=1)
    triples = reference[None, :] + wrap_angle(triples - reference[None, :])
    distance = jnp.sum((triples - reference[None, :]) ** 2, axis=1)
    if principal:
        return triples[0]
    return triples[jnp.argmin(jnp.where(locked, jnp.array([0.0, 1.0], R.dtype), distance))]


def _quaternion(R: Array, reference: Array) -> Array:
    """The unit quaternion of ``R`` (Shepperd's branch choice: the largest of the four
    diagonal combinations is the divisor), its sign the one nearer ``reference``."""
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    candidates = jnp.stack(
        [
            jnp.stack([1 + trace, R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]),
            jnp.stack(
                [R[2, 1] - R[1, 2], 1 + 2 * R[0, 0] - trace, R[0, 1] + R[1, 0], R[0, 2] + R[2, 0]]
            ),
            jnp.stack(
                [R[0, 2] - R[2, 0], R[0, 1] + R[1, 0], 1 + 2 * R[1, 1] - trace, R[1, 2] + R[2, 1]]
            ),
            jnp.stack(
                [R[1, 0] - R[0, 1], R[0, 2] + R[2, 0], R[1, 2] + R[2, 1], 1 + 2 * R[2, 2] - trace]
            ),
        ]
    )
    # Candidate k is 4 q_k q; its k-th entry 4 q_k² is the largest for the best-conditioned one.
    k = jnp.argmax(jnp.diagonal(candidates))
    best = candidates[k]
    q = best / jnp.sqrt(best @ best)
    return jnp.where(q @ reference < 0, -q, q)


def _rotation_vector(R: Array) -> Array:
    """``angle · axis`` with angle in [0, π]: the principal rotation vector, from the
    quaternion with qw >= 0."""
    w, *v = _quaternion(R, jnp.array([1.0, 0.0, 0.0, 0.0], R.dtype))
    v = jnp.stack(v)
    sin_half_sq = v @ v
    small = sin_half_sq < jnp.finfo(R.dtype).eps
    safe = jnp.sqrt(jnp.where(small, jnp.ones_like(sin_half_sq), sin_half_sq))
    # angle / sin(angle/2), with angle = 2 atan2(|v|, w); its limit 2 / w at v -> 0.
    factor = jnp.where(small, 2.0 / w, 2.0 * jnp.arctan2(safe, w) / safe)
    return factor * v


_DEFAULT_REFERENCE = {
    "zxz": (0.0, 0.0, 0.0),
    "xyz": (0.0, 0.0, 0.0),
    "zyx": (0.0, 0.0, 0.0),
    "quaternion": (1.0, 0.0, 0.0, 0.0),
    "rotvec": (0.0, 0.0, 0.0),
}


def coordinates_from_rotation(
    R_world_platform: Float[ArrayLike, "3 3"],
    parametrisation: Parametrisation = "zxz",
    reference: Float[ArrayLike, " n"] | None = None,
) -> Float[Array, " n"]:
    """Orientation coordinates of a rotation matrix, inverse of
    [`rotation_from_coordinates`][gsp_jax.rotation_from_coordinates].

    Euler-type angles and quaternions have two branches: the one nearest ``reference`` (the
    coordinates of a nearby orientation, e.g. the previous sample) is returned, angles shifted
    by whole turns to lie nearest it; without a reference, the principal one (Z-X-Z with
    θ ≥ 0, roll-pitch-yaw with |pitch| ≤ π/2, a quaternion with qw ≥ 0). The rotation vector
    is always the principal one (angle in [0, π]). Where a parametrisation degenerates (θ = 0,
    pitch = ±π/2), the angle it cannot tell apart is taken from ``reference``.
    """
    n = check_parametrisation(parametrisation)
    R = jnp.asarray(R_world_platform)
    if R.shape != (3, 3):
        raise ValueError(f"R_world_platform: expected shape (3, 3), got {R.shape}")
    if parametrisation == "matrix":
        return R.reshape(9)
    if reference is None:
        ref = jnp.asarray(_DEFAULT_REFERENCE[parametrisation], R.dtype)
    else:
        ref = jnp.asarray(reference, R.dtype)
        if ref.shape != (n,):
            raise ValueError(f"reference: expected shape ({n},), got {ref.shape}")
    principal = reference is None
    if parametrisation == "zxz":
        angles = euler_angles(R, ref)
        if not principal:
            return angles
        flipped = wrap_angle(jnp.stack([angles[0] + jnp.pi, -angles[1], angles[2] + jnp.pi]))
        return jnp.where(angles[1] < 0, flipped, angles)
    if parametrisation == "xyz":
        return _roll_pitch_yaw(R, ref, principal)
    if parametrisation == "zyx":
        return _roll_pitch_yaw(R, ref[::-1], principal)[::-1]
    if parametrisation == "quaternion":
        return _quaternion(R, ref)
    return _rotation_vector(R)


def convert_pose(
    pose: Float[ArrayLike, " m"],
    source: Parametrisation,
    target: Parametrisation,
    *,
    reference: Float[ArrayLike, " k"] | None = None,
) -> Float[Array, " k"]:
    """A pose ``(x, y, z, c...)`` written in ``source`` rewritten in ``target`` (the position
    unchanged; ``reference``: a nearby pose in ``target``, choosing the branch, see
    [`coordinates_from_rotation`][gsp_jax.coordinates_from_rotation]).

    Examples:
        >>> import jax.numpy as jnp
        >>> pitch = jnp.array([0.0, 0.0, 1.0, 0.0, 0.2, 0.0])         # roll, pitch, yaw
        >>> [round(float(x), 6) for x in convert_pose(pitch, "xyz", "zyx")]
        [0.0, 0.0, 1.0, 0.0, 0.2, 0.0]
    """
    pose = jnp.asarray(pose)
    size = pose_size(source)
    if pose.shape != (size,):
        raise ValueError(f"pose: expected shape ({size},) for {source!r}, got {pose.shape}")
    R = rotation_from_coordinates(pose[3:], source)
    ref = None if reference is None else jnp.asarray(reference, pose.dtype)[3:]
    return jnp.concatenate([pose[:3], coordinates_from_rotation(R, target, ref)])


def _vee(M: Array) -> Array:
    """The vector of the skew part of ``M``."""
    return 0.5 * jnp.stack([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])


def body_rate_matrix(
    coordinates: Float[ArrayLike, " n"], parametrisation: Parametrisation = "zxz"
) -> Float[Array, "3 n"]:
    """Γ with ``omega_body = Γ @ c_dot``: the map from coordinate rates to the platform-frame
    angular velocity (for ``"zxz"`` the paper's Γ1 of eq. (10)), from ``hat(ω) = Rᵀ Ṙ`` by
    ``jax.jvp`` of [`rotation_from_coordinates`][gsp_jax.rotation_from_coordinates]."""
    c = jnp.asarray(coordinates)

    def omega(c_dot):
        R, R_dot = jax.jvp(lambda x: rotation_from_coordinates(x, parametrisation), (c,), (c_dot,))
        return _vee(R.T @ R_dot)

    return jax.jacfwd(omega)(jnp.zeros_like(c))


def motion_from_pose(
    pose: Float[ArrayLike, " m"],
    pose_dot: Float[ArrayLike, " m"],
    pose_ddot: Float[ArrayLike, " m"],
    parametrisation: Parametrisation = "zxz",
) -> RigidMotion:
    """The twist form of a motion given by a pose and its two time derivatives in
    ``parametrisation``: ``omega = Γ ċ`` and ``epsilon = Γ c̈ + Γ̇ ċ`` (Γ of
    [`body_rate_matrix`][gsp_jax.body_rate_matrix], Γ̇ by ``jax.jvp``). Z-X-Z keeps the paper's Γ1
    of eq. (10), [`motion_from_euler`][gsp_jax.motion_from_euler] (the same map: the tests compare
    them)."""
    if parametrisation == "zxz":
        return motion_from_euler(pose, pose_dot, pose_ddot)
    pose, pose_dot, pose_ddot = (jnp.asarray(x) for x in (pose, pose_dot, pose_ddot))
    c, c_dot, c_ddot = pose[3:], pose_dot[3:], pose_ddot[3:]
    Gamma, Gamma_dot = jax.jvp(lambda x: body_rate_matrix(x, parametrisation), (c,), (c_dot,))
    return RigidMotion(
        position=pose[:3],
        rotation=rotation_from_coordinates(c, parametrisation),
        velocity=pose_dot[:3],
        acceleration=pose_ddot[:3],
        omega_body=Gamma @ c_dot,
        epsilon_body=Gamma @ c_ddot + Gamma_dot @ c_dot,
    )
