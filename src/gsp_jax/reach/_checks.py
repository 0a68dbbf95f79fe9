"""Whether a machine reaches a pose: every check by name, with a margin each.

Each check has a dimensionless margin, ≥ 0 where it passes, shrunk by ``margin`` (a fraction
of each limit's range):

- ``stroke``: the readings within the actuators' limits, ``(r - low)/span`` and
  ``(high - r)/span`` (prismatic: ``[leg_min, leg_max]``; cranks: ``crank_limits``);
- ``unreachable``: every leg closes its loop (`Actuation.reach_margin`: for a crank, the room
  before the rod cannot reach, in crank lengths; always 1 for a length);
- ``joint``: every passive joint within its cone, ``(cos α - cos α_max)/(1 - cos α_max)``
  (1 where the platform gives no limit);
- ``clearance``: the legs (rods) at least ``leg_diameter`` apart, ``d²/D² - 1`` (1 where
  D = 0);
- ``singular``: ``log(threshold (1 - margin)) - log κ``, κ the homogenised condition number of
  the twist Jacobian, and, for actuations with serial singularities (cranks),
  ``log(threshold (1 - margin)) + log(authority)``, whichever is less.

Poses are in any parametrisation (`gsp_jax.PARAMETRISATIONS`), m and rad, world frame.
"""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from .._batching._buckets import bucket_size
from .._checks import check_array
from ..kinematics._buildability import pose_buildability
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
    characteristic_length,
    homogenised_condition,
    leg_vectors_pose,
    twist_jacobian_pose,
)
from ..platform._platform import Platform, actuator_limits, leg_readings
from ..poses._parametrisations import Parametrisation, pose_size, rotation_from_coordinates

#: The checks, in the order of `Reachability.margins`' last axis.
CHECKS = ("stroke", "unreachable", "joint", "clearance", "singular")


class Reachability(NamedTuple):
    """Which poses a machine reaches, and why not (arrays over the poses' batch shape).

    Attributes:
        reachable: every check passes, bool ``(...)``.
        margins: each check's least margin, ``(..., 5)`` in the order of `CHECKS`; ≥ 0
            passes (a NaN fails).
    """

    reachable: Array
    margins: Array

    def failing(self, check: str) -> np.ndarray:
        """Where ``check`` (a name of `CHECKS`) fails, bool ``(...)``."""
        return ~(np.asarray(self.margins)[..., CHECKS.index(check)] >= 0)

    @property
    def reasons(self) -> np.ndarray:
        """Per pose, the failing checks' names joined by ``+`` (``""`` where reachable),
        an object array ``(...)``."""
        failing = ~(np.asarray(self.margins) >= 0)
        names = np.array(CHECKS, object)
        flat = failing.reshape(-1, len(CHECKS))
        joined = ["+".join(names[row]) for row in flat]
        return np.array(joined, object).reshape(failing.shape[:-1])


def pose_check_margins(platform: Platform, p_world, R_world_platform, threshold, margin) -> Array:
    """The five margins of one pose ``(p_world, R_world_platform)``, ``(5,)``."""
    items = pose_check_items(platform, p_world, R_world_platform, threshold, margin)
    return jnp.stack([jnp.min(item) for item in items])


def pose_check_items(platform: Platform, p_world, R_world_platform, threshold, margin):
    """Each check's margins item by item (per leg end and per joint; the clearance of the
    closest pair of rods alone; a check's margin is its least), one 1-d array per check in
    the order of `CHECKS`."""
    actuation = platform.actuation
    legs = leg_vectors_pose(platform, p_world, R_world_platform)
    q = actuation.coordinates(platform, legs)
    low, high = actuator_limits(platform)
    readings = leg_readings(platform, q)
    span = high - low
    stroke = jnp.concatenate([(readings - low) / span, (high - readings) / span]) - margin
    reach = actuation.reach_margin(platform, legs)
    reach = jnp.ones((1,), legs.dtype) if reach is None else jnp.ravel(reach) - margin
    angles = pose_buildability(platform, p_world, R_world_platform, q)
    joints = []
    for angle, limit in [
        (angles.base_joint_angles, platform.base_joint_limit),
        (angles.platform_joint_angles, platform.platform_joint_limit),
    ]:
        edge, judged = jnp.cos(limit), limit < jnp.pi
        share = (jnp.cos(angle) - edge) / jnp.where(judged, 1 - edge, 1)
        joints.append(jnp.ravel(jnp.where(judged, share - margin, 1.0)))
    diameter_sq = platform.leg_diameter**2
    judged = diameter_sq > 0
    clear = angles.leg_clearance**2 / jnp.where(judged, diameter_sq, 1) - 1 - margin
    clear = jnp.ravel(jnp.where(judged, clear, 1.0))
    J = twist_jacobian_pose(platform, p_world, R_world_platform, q)
    bound = jnp.log(threshold * (1 - margin))
    singular = bound - jnp.log(homogenised_condition(J, characteristic_length(platform)))
    singular = singular[None]
    if actuation.serial_singularities:
        dpsi_dq = actuation.psi_q_derivative(platform, q, legs)
        authority = jnp.min(actuation.authority(platform, dpsi_dq, J))
        singular = jnp.concatenate([singular, (bound + jnp.log(authority))[None]])
    return stroke, reach, jnp.concatenate(joints), clear, singular


@partial(jax.jit, static_argnames="parametrisation")
def _margins(platform, poses, threshold, margin, parametrisation):
    def one(rho):
        R = rotation_from_coordinates(rho[3:], parametrisation)
        return pose_check_margins(platform, rho[:3], R, threshold, margin)

    return jax.vmap(one)(poses)


def padded(flat: Array) -> tuple[Array, int]:
    """``flat`` ``(n, m)`` padded with copies of its first row to its bucket's size (a few
    program sizes serve every batch: one compilation per bucket, not per count), and ``n``."""
    n = flat.shape[0]
    size = bucket_size(n, smallest=1)
    return jnp.concatenate([flat, jnp.broadcast_to(flat[:1], (size - n, flat.shape[1]))]), n


def reachable_stretch(ok, limit: Array, samples: int, steps: int):
    """The edge of the reachable stretch from ``t = 0`` along a path: ``ok(t)`` (bool) scanned
    at ``samples`` points of ``[0, limit]``, then ``steps`` bisections between the last
    reachable sample before the first failing one and that one. Returns ``(lo, hi, oks)``:
    ``lo`` reachable, ``hi`` not (both ``limit``'s sample where every sample passes), and the
    scan's verdicts ``(samples,)``."""
    ts = jnp.linspace(0.0, 1.0, samples, dtype=limit.dtype) * limit
    oks = jax.vmap(ok)(ts)
    first_bad = jnp.argmin(oks)  # 0 where t = 0 fails; the first sample where all pass
    lo, hi = ts[jnp.maximum(first_bad - 1, 0)], ts[first_bad]

    def bisect(_, bounds):
        a, b = bounds
        mid = 0.5 * (a + b)
        good = ok(mid)
        return jnp.where(good, mid, a), jnp.where(good, b, mid)

    lo, hi = jax.lax.fori_loop(0, steps, bisect, (lo, hi))
    return lo, hi, oks


def check_margin(margin) -> float:
    """``margin`` as a float in ``[0, 1)``; ``ValueError`` naming it otherwise."""
    value = float(margin)
    if not 0 <= value < 1:
        raise ValueError(f"margin: a fraction of each limit's range in [0, 1), got {margin!r}")
    return value


def reachable(
    platform: Platform,
    poses,
    *,
    margin: float = 0.0,
    threshold: float = NEAR_SINGULAR_CONDITION,
    parametrisation: Parametrisation = "zxz",
) -> Reachability:
    """Which of ``poses`` (``(..., m)`` in ``parametrisation``, m and rad) the machine reaches
    with every check passing, and each check's margin (see the module). Never raises on an
    unreachable pose and never returns NaN as a verdict (a NaN margin fails)."""
    check_array("poses", poses, (-1,) * (np.ndim(poses) - 1) + (pose_size(parametrisation),))
    margin = check_margin(margin)
    poses = jnp.asarray(poses)
    flat = poses.reshape(-1, poses.shape[-1])
    dtype = flat.dtype
    flat, n = padded(flat)
    margins = _margins(
        platform, flat, jnp.asarray(threshold, dtype), jnp.asarray(margin, dtype), parametrisation
    )[:n]
    margins = margins.reshape(*poses.shape[:-1], len(CHECKS))
    return Reachability(jnp.all(margins >= 0, axis=-1), margins)
