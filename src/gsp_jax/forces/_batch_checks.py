"""The eager checks of a concrete batch of states, as eager
[`actuator_forces`][gsp_jax.actuator_forces] runs them on one: a state outside the stroke limits
raises ``ValueError``, near-singular states warn
[`NearSingularWarning`][gsp_jax.NearSingularWarning]; both name the states (the first few and the
count).

Near-singular means what [`force_analysis`][gsp_jax.force_analysis] flags: the homogenised condition
number of the matrix the method solves with (``_solve.solved_matrix``) above the threshold. Its
singular values keep a program off the entrywise fast path, so every state is first bracketed by the
Frobenius condition number (``cond ≤ cond_F ≤ 6 cond``, one QR, ``_linalg.frobenius_condition``):
only the states with ``cond_F`` above the threshold get the singular values, and the flag is exactly
force_analysis's.
"""

import os
import sys
import warnings
from functools import cache, partial

import jax
import jax.numpy as jnp
import numpy as np

from .._batching._buckets import bucket_size
from .._batching._map import map_states, unbatched
from .._batching._pieces import piece_rows
from .._checks import describe_states
from .._linalg import frobenius_condition
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
    characteristic_length,
    homogenised_condition,
    homogenised_jacobian,
)
from ..platform._platform import within_limits
from ..poses._motion import RigidMotion
from ..poses._parametrisations import motion_from_pose
from ._solve import legs_and_jacobian, reachable, solved_matrix
from ._state_checks import NearSingularWarning, limits_text


def _motion(pose, parametrisation="zxz") -> RigidMotion:
    """A motion at rest at the pose: ``(rho,)`` (in ``parametrisation``) or
    ``(position, rotation)``."""
    if len(pose) == 1:
        zero = jnp.zeros_like(pose[0])
        return motion_from_pose(pose[0], zero, zero, parametrisation)
    position, rotation = pose
    zero = jnp.zeros_like(position)
    return RigidMotion(position, rotation, zero, zero, zero, zero)


def _solved(platform, pose, method, parametrisation):
    """Actuator coordinates q, the matrix that ``method`` solves with and whether every leg
    reaches, at the pose."""
    motion = _motion(pose, parametrisation)
    q, J = legs_and_jacobian(platform, motion)
    rho = pose[0] if len(pose) == 1 else None
    return (
        q,
        solved_matrix(platform, rho, q, J, method, parametrisation),
        reachable(platform, motion),
    )


def screen(platform, q, solved, reach) -> tuple:
    """Per state: ``(within_stroke, cond_F)`` from the actuator coordinates, the matrix solved
    with and the legs' reach, for `check_batch`; part of a force program, it shares their
    computation."""
    within = within_limits(platform, q, jnp.all(reach))
    homogenised = homogenised_jacobian(solved, characteristic_length(platform))
    return within, frobenius_condition(homogenised)


def _screen(platform, pose, *, method, parametrisation):
    return screen(platform, *_solved(platform, pose, method, parametrisation))


def _condition(platform, pose, *, method, parametrisation):
    """The condition number force_analysis judges (the same function computes both)."""
    q, solved, _ = _solved(platform, pose, method, parametrisation)
    length = characteristic_length(platform)
    return homogenised_condition(solved, length)


@cache
def _mapped(kind: str, method: str, parametrisation: str, treedef, flags: tuple[bool, ...]):
    fn = partial(
        _screen if kind == "screen" else _condition,
        method=method,
        parametrisation=parametrisation,
    )

    def run(*leaves):
        args = jax.tree_util.tree_unflatten(treedef, leaves)
        return map_states(fn, jax.tree_util.tree_unflatten(treedef, list(flags)), args)

    return jax.jit(run)


def _map(kind, method, platform, platform_batched, pose, parametrisation="zxz"):
    """``kind``'s per-state program over the poses (flat ``(n, ...)``) and, where
    ``platform_batched`` flags a leaf, over the platforms alongside them."""
    args = (platform, pose)
    in_batched = (platform_batched, tuple(True for _ in pose))
    leaves, treedef = jax.tree_util.tree_flatten(args)
    flags = tuple(jax.tree_util.tree_leaves(in_batched))
    return _mapped(kind, method, parametrisation, treedef, flags)(*leaves)


#: Warnings point past these folders: JAX's and the whole package's (not this subpackage's).
_LIBRARIES = (os.path.dirname(jax.__file__), os.path.dirname(os.path.dirname(__file__)))


def _caller_level() -> int:
    """The ``stacklevel`` that makes a warning issued by the caller of this function point at
    the first frame outside gsp_jax and JAX (through ``jax.vmap``'s rule, the user's code)."""
    frame, level = sys._getframe(1), 1
    while frame.f_back is not None and frame.f_code.co_filename.startswith(_LIBRARIES):
        frame, level = frame.f_back, level + 1
    return level


def _flat(pose: tuple, batch_shape) -> tuple:
    """Each pose array with its batch dimensions flattened: ``(n, ...)``."""
    n = int(np.prod(batch_shape, dtype=int))
    return tuple(jnp.reshape(x, (n, *x.shape[len(batch_shape) :])) for x in pose)


def screen_batch(
    platform,
    pose: tuple,
    *,
    method: str,
    batch_shape,
    platform_batched=None,
    parametrisation: str = "zxz",
):
    """`screen` over a batch of poses (as in `check_batch`), flat ``(n,)`` each."""
    if platform_batched is None:
        platform_batched = unbatched(platform)
    flat = _flat(pose, batch_shape)
    return _map("screen", method, platform, platform_batched, flat, parametrisation)


def check_batch(
    platform,
    pose: tuple,
    screened: tuple,
    *,
    method: str,
    batch_shape: tuple[int, ...],
    platform_batched=None,
    forces=None,
    threshold: float = NEAR_SINGULAR_CONDITION,
    parametrisation: str = "zxz",
) -> None:
    """Raise for states outside the stroke limits and warn for near-singular ones.

    Args:
        platform: the platform, or platforms with a leading batch axis on the leaves flagged
            in ``platform_batched`` (default: none).
        pose: ``(rho,)`` with ``rho`` ``(*batch_shape, m)`` (a pose in ``parametrisation``,
            m and rad), or
            ``(position, rotation)`` ``(*batch_shape, 3)`` and ``(*batch_shape, 3, 3)``.
        screened: ``(within_stroke, cond_F)`` of each state, ``batch_shape`` or flat
            (`screen` in the force program, or `screen_batch`).
        method: the method whose solved matrix is judged (``"twist"`` or ``"paper"``).
        forces: the forces computed, ``(*batch_shape, 6)``, for the message.
    """
    n = int(np.prod(batch_shape, dtype=int))
    if n == 0:
        return
    if platform_batched is None:
        platform_batched = unbatched(platform)
    flat = _flat(pose, batch_shape)
    within, bound = (np.asarray(x).reshape(n) for x in screened)
    outside = ~within.reshape(batch_shape)
    if outside.any():
        first = int(np.argmax(~within))
        one_platform = jax.tree_util.tree_map(
            lambda x, b: x[first] if b else x, platform, platform_batched
        )
        first_pose = tuple(x[first] for x in flat)
        first_motion = _motion(first_pose, parametrisation)
        q, _ = legs_and_jacobian(one_platform, first_motion)
        raise ValueError(
            f"states outside the stroke limits: {describe_states(outside)}; the first "
            f"{limits_text(one_platform, q, reachable(one_platform, first_motion))} "
            "(force_analysis flags each state instead of raising)"
        )
    suspect = np.flatnonzero(~(bound <= threshold))
    if suspect.size == 0:
        return
    # padded to their bucket's size, so that another count of suspects reuses the program
    rows = suspect[piece_rows(suspect.size, 1, bucket_size(suspect.size))]
    pick = jax.tree_util.tree_map(lambda x, b: x[rows] if b else x, platform, platform_batched)
    condition = np.asarray(
        _map(
            "condition",
            method,
            pick,
            platform_batched,
            tuple(x[rows] for x in flat),
            parametrisation,
        )
    )[: suspect.size]
    near = np.zeros(n, bool)
    near[suspect] = ~(condition <= threshold)
    if not near.any():
        return
    worst = np.max(np.where(np.isnan(condition), np.inf, condition))
    amplified = ""
    if forces is not None:
        peak = np.max(np.abs(np.asarray(forces).reshape(n, -1)[near]))
        unit = platform.actuation.force_unit
        amplified = f"; their forces, up to {peak:.3g} {unit}, are amplified by it"
    warnings.warn(
        f"near-singular states ({method} method): {describe_states(near.reshape(batch_shape))}: "
        f"condition numbers up to {worst:.3g} (threshold {threshold:g}){amplified}; "
        "force_analysis gives each state's",
        NearSingularWarning,
        stacklevel=_caller_level(),
    )


def _along(x, batched: bool, axis_size: int):
    return x if batched else jnp.broadcast_to(x, (axis_size, *np.shape(x)))


def check_vmapped(
    axis_size, in_batched, args, forces, *, method: str, parametrisation: str = "zxz"
) -> None:
    """`check_batch` after an eager ``jax.vmap`` of a per-state force function whose
    arguments are ``(platform, rho, ...)`` (Euler poses) or ``(platform, motion, ...)`` (a
    [`RigidMotion`][gsp_jax.RigidMotion])."""
    platform, pose = args[0], args[1]
    platform_batched, pose_batched = in_batched[0], in_batched[1]
    if isinstance(pose, RigidMotion):
        pose = (
            _along(pose.position, pose_batched.position, axis_size),
            _along(pose.rotation, pose_batched.rotation, axis_size),
        )
    else:
        pose = (_along(pose, pose_batched, axis_size),)
    options = dict(
        method=method,
        batch_shape=(axis_size,),
        platform_batched=platform_batched,
        parametrisation=parametrisation,
    )
    screened = screen_batch(platform, pose, **options)
    check_batch(platform, pose, screened, forces=forces, **options)
