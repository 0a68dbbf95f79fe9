"""Can the machine be built and reach the pose: passive-joint angles, leg clearance, and a sane
anchor layout.

A pose can be within stroke and far from singular and still be out of reach of the hardware:
the universal joint at A_i and the spherical joint at B_i turn through a cone of limited
half-angle about their mounting axes, and two legs may not pass through each other. These
are judged from the geometry of the pose alone:

* the **base joint angle** at A_i is the angle between u_i (the unit leg vector from A_i to
  B_i, world frame) and the joint's mounting axis ``Platform.base_joint_axes[i]`` (world
  frame); the **platform joint angle** at B_i is the angle between -u_i and
  ``R_world_platform @ Platform.platform_joint_axes[i]``. Each is within its limit
  (``Platform.base_joint_limit``, ``Platform.platform_joint_limit``; π: no limit) or not;
* the **leg clearance** is the least distance between two legs' axes, the segments A_iB_i and
  A_jB_j, over the 15 pairs; legs are clear where it is at least ``Platform.leg_diameter``
  (0: not checked, always clear). Legs sharing an anchor touch there: their clearance is 0;
* the **layout** (one per design, not per pose): each body's anchor polygon, in leg order and
  seen along its z axis, does not cross itself, and at the home pose every base anchor is
  below every platform anchor.

Angles in radians, lengths in metres. The per-pose measures are written in the entrywise
subset (`gsp_jax._batching._entrywise`): they run inside every force analysis.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from ..platform._platform import Platform
from ._kinematics import leg_vectors_pose

#: The 15 pairs of legs ``(i, j)``, ``i < j``.
LEG_PAIRS = np.triu_indices(6, 1)
#: One-hot rows picking the first and the second leg of each pair, ``(15, 6)`` each: a
#: product with a constant, not a gather, so the entrywise evaluator takes it.
_FIRST, _SECOND = (np.eye(6)[k] for k in LEG_PAIRS)


class PoseBuildability(NamedTuple):
    """Joint angles and leg clearance at one pose (see the module docstring).

    Attributes:
        base_joint_angles: angle at each base joint, rad, ``(6,)``.
        platform_joint_angles: angle at each platform joint, rad, ``(6,)``.
        leg_clearance: least distance between two leg axes, m, ``()``.
        joints_ok: every joint within its limit, ``()``.
        legs_clear: ``leg_clearance >= leg_diameter``, ``()``.
    """

    base_joint_angles: Array
    platform_joint_angles: Array
    leg_clearance: Array
    joints_ok: Array
    legs_clear: Array


def joint_cosines(
    platform: Platform, legs_world: Array, R_world_platform: Array, base_axes: Array | None = None
):
    """Cosines of the base and platform joint angles, ``(6,)`` each, from the leg vectors
    ``legs_world`` (lower joint to B_i, world frame, ``(6, 3)``) and the base joints' axes
    (default ``platform.base_joint_axes``; a crank's turn with it): smooth in the pose and
    the layout, as the design objective's penalties need."""
    base_axes = platform.base_joint_axes if base_axes is None else base_axes
    length = jnp.sqrt(jnp.sum(legs_world**2, axis=-1))
    cos_base = jnp.sum(legs_world * base_axes, axis=-1) / length
    axes_world = platform.platform_joint_axes @ R_world_platform.T
    cos_platform = -jnp.sum(legs_world * axes_world, axis=-1) / length
    return cos_base, cos_platform


def _angle_between(u: Array, a: Array) -> Array:
    """Angle between the rows of u and a, rad, ``atan2(|u × a|, u · a)``: accurate near 0 and
    π, where ``arccos`` of the dot product loses half the digits."""
    cross = jnp.cross(u, a)
    return jnp.arctan2(jnp.sqrt(jnp.sum(cross**2, axis=-1)), jnp.sum(u * a, axis=-1))


@jax.custom_jvp
def segment_distances_sq(starts: Array, ends: Array) -> Array:
    """Squared least distance between segments ``starts[i] ends[i]`` and ``starts[j] ends[j]``
    for each pair of `LEG_PAIRS`, ``(15,)``, segments of nonzero length.

    The closest points of the two lines, clamped into the segments one parameter after the
    other (Ericson, *Real-Time Collision Detection*, §5.1.9): exact for segments in any
    position; parallel ones take the first segment's start.

    The first derivative is taken at the closest points held fixed: the distance is the
    minimum over the segments' parameters, so where that minimum is unique its derivative is
    the partial one there (the envelope theorem: an interior parameter has zero partial, a
    clamped one stays clamped), and the clamping's branches need no derivative. Higher
    derivatives differentiate that rule, the parameters included."""
    r, d1, d2, s, t = _closest_points(starts, ends)
    return jnp.sum((r + s[:, None] * d1 - t[:, None] * d2) ** 2, axis=-1)


@segment_distances_sq.defjvp
def _segment_distances_sq_jvp(primals, tangents):
    (starts, ends), (d_starts, d_ends) = primals, tangents
    r, d1, d2, s, t = _closest_points(starts, ends)
    gap = r + s[:, None] * d1 - t[:, None] * d2
    dr, dd1, dd2 = _pair_vectors(d_starts, d_ends)  # linear in the tangents
    d_gap = dr + s[:, None] * dd1 - t[:, None] * dd2
    return jnp.sum(gap**2, axis=-1), 2 * jnp.sum(gap * d_gap, axis=-1)


def _pair_vectors(starts: Array, ends: Array) -> tuple[Array, Array, Array]:
    """For each pair: ``r = p1 - p2`` between the segments' starts, and their directions
    ``d1``, ``d2`` (``(15, 3)`` each)."""
    first, second = (jnp.asarray(m, starts.dtype) for m in (_FIRST, _SECOND))
    p1, p2 = first @ starts, second @ starts
    return p1 - p2, first @ ends - p1, second @ ends - p2


def _closest_points(starts: Array, ends: Array):
    """``r, d1, d2`` of `_pair_vectors` and the closest points' parameters ``s, t`` in
    ``[0, 1]`` along each pair's first and second segment."""
    r, d1, d2 = _pair_vectors(starts, ends)
    a, e, b = jnp.sum(d1 * d1, -1), jnp.sum(d2 * d2, -1), jnp.sum(d1 * d2, -1)
    c, f = jnp.sum(d1 * r, -1), jnp.sum(d2 * r, -1)
    denominator = a * e - b * b
    # Not parallel to the dtype's precision; else any s serves, and s = 0 is taken.
    skew = denominator > 64 * jnp.finfo(starts.dtype).eps * a * e
    s = jnp.where(skew, jnp.clip((b * f - c * e) / jnp.where(skew, denominator, 1), 0, 1), 0)
    t = (b * s + f) / e
    s = jnp.where(t < 0, jnp.clip(-c / a, 0, 1), jnp.where(t > 1, jnp.clip((b - c) / a, 0, 1), s))
    return r, d1, d2, s, jnp.clip(t, 0, 1)


def leg_segments(platform: Platform, legs_world: Array, q: Array | None = None):
    """``(starts, ends, vectors, base_axes)`` of the legs as the joints and the clearance see
    them, world frame, ``(6, 3)`` each: from each leg's lower joint (`Actuation.lower_joints`
    at ``q``: a crank's tip; the base anchor where ``q`` is None or the joint does not move)
    to B_i, with the lower joints' mounting axes. For a fixed lower joint ``vectors`` is
    ``legs_world`` itself (not ``ends - starts``, which rounds)."""
    ends = platform.base_anchors + legs_world
    starts, base_axes = platform.base_anchors, platform.base_joint_axes
    if q is not None:
        starts, base_axes = platform.actuation.lower_joints(platform, q)
    vectors = legs_world if starts is platform.base_anchors else ends - starts
    return starts, ends, vectors, base_axes


def pose_buildability(
    platform: Platform, p_world: Array, R_world_platform: Array, q: Array | None = None
) -> PoseBuildability:
    """`PoseBuildability` of one pose ``(p_world, R_world_platform)``, its actuator
    coordinates ``q`` given where the leg's lower joint moves with them (a crank's tip,
    `Actuation.lower_joints`); prismatic legs need none."""
    legs_world = leg_vectors_pose(platform, p_world, R_world_platform)
    starts, ends, legs_world, base_axes = leg_segments(platform, legs_world, q)
    u = legs_world / jnp.sqrt(jnp.sum(legs_world**2, axis=-1, keepdims=True))
    base = _angle_between(u, base_axes)
    top = _angle_between(-u, platform.platform_joint_axes @ R_world_platform.T)
    clearance = jnp.sqrt(jnp.min(segment_distances_sq(starts, ends)))
    joints_ok = jnp.all(base <= platform.base_joint_limit) & jnp.all(
        top <= platform.platform_joint_limit
    )
    return PoseBuildability(base, top, clearance, joints_ok, clearance >= platform.leg_diameter)


def anchor_turns(points) -> Array:
    """The turn from each anchor to the next (leg order, closing back to the first) about its
    body's z axis, as the z component of ``p_i × p_{i+1}`` in the xy plane, ``(6,)``, m²: its
    sign is the sense of the turn."""
    xy = jnp.asarray(points)[:, :2]
    following = jnp.roll(xy, -1, axis=0)
    return xy[:, 0] * following[:, 1] - xy[:, 1] * following[:, 0]


def limits_given(platform: Platform) -> dict[str, bool]:
    """Which buildability checks the platform asks for (concrete platforms only): a joint
    limit below π, a leg diameter above 0."""
    return {
        "base_joint_limit": bool(np.any(np.asarray(platform.base_joint_limit) < np.pi)),
        "platform_joint_limit": bool(np.any(np.asarray(platform.platform_joint_limit) < np.pi)),
        "leg_diameter": bool(np.asarray(platform.leg_diameter) > 0),
    }


def _cross_2d(o, a, b) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _segments_meet(p, q, r, s) -> bool:
    """Whether the closed 2-D segments pq and rs share a point."""
    d1, d2 = _cross_2d(r, s, p), _cross_2d(r, s, q)
    d3, d4 = _cross_2d(p, q, r), _cross_2d(p, q, s)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and 0 not in (d1, d2, d3, d4):
        return True

    def on(a, b, x, d):  # x collinear with ab and within its box
        return (
            d == 0
            and min(a[0], b[0]) <= x[0] <= max(a[0], b[0])
            and (min(a[1], b[1]) <= x[1] <= max(a[1], b[1]))
        )

    return on(r, s, p, d1) or on(r, s, q, d2) or on(p, q, r, d3) or on(p, q, s, d4)


def polygon_crossings(points) -> list[tuple[int, int]]:
    """The pairs of edges (by their first vertex, 0-based) of the closed polygon through
    ``points`` in order, ``(n, 2)`` or ``(n, 3)`` (z ignored), that meet although they are not
    neighbours: empty for a simple polygon. Plain NumPy, independent of the objective."""
    xy = np.asarray(points, dtype=float)[:, :2]
    n = len(xy)
    out = []
    for k in range(n):
        for m in range(k + 2, n):
            if k == 0 and m == n - 1:
                continue  # neighbours through the closing edge
            if _segments_meet(xy[k], xy[(k + 1) % n], xy[m], xy[(m + 1) % n]):
                out.append((k, m))
    return out


class LayoutCheck(NamedTuple):
    """The layout's sanity, one per design (see the module docstring).

    Attributes:
        base_crossings, platform_crossings: pairs of edges of that body's anchor polygon (leg
            order, seen along its z axis) that cross: empty where the polygon is simple.
        base_below_platform: at the home pose (platform frame translated to ``home_z``, not
            rotated) the highest base anchor is below the lowest platform anchor.
        vertical_gap: lowest platform anchor less highest base anchor at the home pose, m.
    """

    base_crossings: list
    platform_crossings: list
    base_below_platform: bool
    vertical_gap: float

    @property
    def ok(self) -> bool:
        return not self.base_crossings and not self.platform_crossings and self.base_below_platform


def layout_check(platform: Platform, home_z: float) -> LayoutCheck:
    """[`LayoutCheck`][gsp_jax.LayoutCheck] of a concrete platform whose home pose puts P at height
    ``home_z`` (m, world frame) with the platform level."""
    base = np.asarray(platform.base_anchors, dtype=float)
    top = np.asarray(platform.platform_anchors, dtype=float)
    gap = float(np.min(top[:, 2]) + home_z - np.max(base[:, 2]))
    return LayoutCheck(polygon_crossings(base), polygon_crossings(top), gap > 0, gap)
