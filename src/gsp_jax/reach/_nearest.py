"""The nearest reachable pose: a commanded pose the machine cannot reach, clamped back towards
its home pose.

The way back is the straight path from home to the commanded pose, ``p(t) = p_h + t (p - p_h)``
and ``R(t) = R_h exp(t w)`` with ``w`` the rotation vector of ``R_hᵀ R`` (world frame, the
platform frame's turn): the geodesic of the metric ``|Δp|² + ℓ² |Δφ|²``. A scan of the path
finds the first sample beyond reach; bisection between it and the last reachable one then
finds the edge to 2⁻³² of the sample step, every margin at least √eps (of the dtype) inside
it. The result is the pose of the reachable stretch
from home nearest the command along that path: no farther than any reachable point of the
path (a pose off the path may be nearer still). Fixed iteration counts: jit-able and
batched.
"""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from .._checks import check_array
from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION
from ..platform._platform import Platform
from ..poses._parametrisations import (
    Parametrisation,
    coordinates_from_rotation,
    pose_size,
    rotation_from_coordinates,
)
from ..poses._rotations import so3_exp
from ._checks import CHECKS, check_margin, padded, pose_check_margins, reachable_stretch
from ._home import home_pose

#: Status codes of `NearestPoses.status`.
STATUSES = ("ok", "clamped", "failed")
#: Samples of the path's scan and bisection steps after it.
SCAN_SAMPLES, BISECTIONS = 33, 32


class NearestPoses(NamedTuple):
    """Result of [`nearest_reachable`][gsp_jax.nearest_reachable] (over the poses' batch shape).

    Attributes:
        poses: the nearest reachable poses, ``(..., m)`` in the input's parametrisation; a
            reachable pose comes back unchanged.
        status: 0 ``ok`` (reachable as commanded), 1 ``clamped``, 2 ``failed`` (home itself
            fails the checks: the pose comes back unchanged), ``(...)``.
        fraction: how far along the way from home the result lies, 1 for ``ok``, ``(...)``.
        limited_by: the index in `CHECKS` of the check that binds just beyond the result, -1
            for ``ok``, ``(...)``.
    """

    poses: Array
    status: Array
    fraction: Array
    limited_by: Array

    @property
    def status_names(self) -> np.ndarray:
        return np.array(STATUSES, object)[np.asarray(self.status)]

    @property
    def limited_by_names(self) -> np.ndarray:
        names = np.array(("", *CHECKS), object)
        return names[np.asarray(self.limited_by) + 1]


def _nearest_one(platform, target, home, threshold, margin, parametrisation):
    p_h, R_h = home[:3], rotation_from_coordinates(home[3:], parametrisation)
    p_t, R_t = target[:3], rotation_from_coordinates(target[3:], parametrisation)
    turn = coordinates_from_rotation(R_h.T @ R_t, "rotvec")

    def margins_at(t):
        return pose_check_margins(
            platform, p_h + t * (p_t - p_h), R_h @ so3_exp(t * turn), threshold, margin
        )

    # Inside by √eps, not on the edge: the result is written back in ``parametrisation`` and
    # checked again from there, and that round trip moves an edge pose by rounding.
    inside = jnp.sqrt(jnp.finfo(target.dtype).eps)

    def ok(t, floor=inside):
        return jnp.all(margins_at(t) >= floor)

    one = jnp.ones((), target.dtype)
    low, high, oks = reachable_stretch(ok, one, SCAN_SAMPLES, BISECTIONS)
    target_ok, home_ok = ok(one, 0.0), oks[0]
    status = jnp.where(target_ok, 0, jnp.where(home_ok, 1, 2))
    fraction = jnp.where(target_ok, 1.0, jnp.where(home_ok, low, 0.0))
    R = R_h @ so3_exp(fraction * turn)
    clamped = jnp.concatenate(
        [p_h + fraction * (p_t - p_h), coordinates_from_rotation(R, parametrisation, target[3:])]
    )
    pose = jnp.where(status == 1, clamped, target)
    binding = jnp.argmin(margins_at(high))
    return pose, status, fraction, jnp.where(status == 0, -1, binding)


@partial(jax.jit, static_argnames="parametrisation")
def _nearest(platform, poses, home, threshold, margin, parametrisation):
    one = partial(_nearest_one, parametrisation=parametrisation)
    return jax.vmap(one, (None, 0, None, None, None))(platform, poses, home, threshold, margin)


def nearest_reachable(
    platform: Platform,
    poses,
    margin: float = 0.0,
    *,
    home=None,
    threshold: float = NEAR_SINGULAR_CONDITION,
    parametrisation: Parametrisation = "zxz",
) -> NearestPoses:
    """The reachable pose nearest each of ``poses`` (``(..., m)`` in ``parametrisation``, m and
    rad) along the way from ``home`` (default [`home_pose`][gsp_jax.home_pose]), every check
    of [`reachable`][gsp_jax.reachable] passing with ``margin`` (a fraction of each limit's
    range); see the module. A reachable pose comes back unchanged; the status says which
    were clamped. Batched and jit-able (the checks run ``33 + 32`` times per pose)."""
    size = pose_size(parametrisation)
    check_array("poses", poses, (-1,) * (np.ndim(poses) - 1) + (size,))
    margin = check_margin(margin)
    poses = jnp.asarray(poses)
    dtype = poses.dtype if jnp.issubdtype(poses.dtype, jnp.floating) else jnp.result_type(float)
    home = home_pose(platform, parametrisation) if home is None else home
    check_array("home", home, (size,))
    flat, n = padded(poses.reshape(-1, size).astype(dtype))
    pose, status, fraction, binding = (
        x[:n]
        for x in _nearest(
            platform,
            flat,
            jnp.asarray(home, dtype),
            jnp.asarray(threshold, dtype),
            jnp.asarray(margin, dtype),
            parametrisation,
        )
    )
    batch = poses.shape[:-1]
    return NearestPoses(
        pose.reshape(*batch, size),
        status.reshape(batch),
        fraction.reshape(batch),
        binding.reshape(batch),
    )
