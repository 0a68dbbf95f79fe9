"""What a machine can do, from its geometry: its travel along and about each axis from home,
the largest tilt in every direction, and the volume of its translational workspace.

Travel: from the home pose, along x, y, z (m, world frame) and about the world X, Y and Z axes
through the pivot (rad; roll, pitch, yaw, the pivot given in the platform frame, default its
origin), each alone with the others held: a scan of 257 samples out to a search bound (four
characteristic lengths, or π) and 40 bisection steps, the range found to 2⁻⁴⁸ of the bound,
each end with the check that binds it (`CHECKS`, or ``"bound"`` where none did within the
search bound). The first failing sample ends the travel (the reachable stretch from home).
Tilt: the same about horizontal axes through the pivot in 72 directions. Volume: the
reachable share of a 21³ grid of positions at home orientation, over the single-axis travel
box grown by half each way, times its volume. With the actuators' ratings
(`gsp_jax.ActuatorRatings`), also the load capacity, stiffness, resolution and speed per axis
(their formulas: [`LoadCapacity`][gsp_jax.LoadCapacity] and the datasheet page); without, none
of them: no figure is made up.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_array
from ..actuation._ratings import ActuatorRatings
from ..forces._loads import STANDARD_GRAVITY
from ..kinematics._buildability import limits_given
from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION, characteristic_length
from ..platform._platform import Platform
from ..poses._parametrisations import rotation_from_coordinates
from ..poses._rotations import so3_exp
from ._capability import LoadCapacity, axis_jacobian, per_axis, pose_load, travel_offsets
from ._checks import CHECKS, check_margin, pose_check_margins, reachable, reachable_stretch
from ._home import home_pose

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
SCAN, BISECT, TILT_DIRECTIONS, GRID = 257, 40, 72, 21


class Datasheet(NamedTuple):
    """A machine's datasheet from its geometry (see the module).

    Attributes:
        home: the home pose ``(6,)``, Z-X-Z, m and rad.
        pivot: the rotations' centre, platform frame, m ``(3,)``.
        travel: per axis of `AXES`, ``(lo, hi)`` relative to home (m or rad), ``(6, 2)``.
        limited_by: the check binding each end, names, ``(6, 2)``.
        tilt_directions: the tilt axes' azimuths, rad ``(72,)`` (the axis ``(cos, sin, 0)``).
        max_tilt: the largest tilt about each, rad ``(72,)``; ``tilt_limited_by`` its check.
        volume: of the translational workspace at home orientation, m³.
        extent: its reachable positions' ``(min, max)`` per axis relative to home, m ``(3, 2)``.
        unjudged: the checks the platform gives no limits for (``joint``, ``clearance``):
            they pass everywhere, so the travel says nothing about them.
        ratings: the actuators' [`ActuatorRatings`][gsp_jax.ActuatorRatings] used, or None.
        load: [`LoadCapacity`][gsp_jax.LoadCapacity] where a force (torque) limit is
            rated, else None.
        stiffness: per axis ``(6,)``, N/m and N m/rad, where the actuators' stiffness is rated.
        resolution: per axis ``(6,)``, the smallest step an encoder sees, m and rad, and
            ``uncertainty`` the pose's worst error with every reading within half a step,
            where the encoder step is rated.
        speed: per axis ``(6,)``, m/s and rad/s, where a speed limit is rated.
    """

    home: np.ndarray
    pivot: np.ndarray
    travel: np.ndarray
    limited_by: np.ndarray
    tilt_directions: np.ndarray
    max_tilt: np.ndarray
    tilt_limited_by: np.ndarray
    volume: float
    extent: np.ndarray
    unjudged: tuple = ()
    ratings: ActuatorRatings | None = None
    load: LoadCapacity | None = None
    stiffness: np.ndarray | None = None
    resolution: np.ndarray | None = None
    uncertainty: np.ndarray | None = None
    speed: np.ndarray | None = None

    def to_dict(self) -> dict:
        """The JSON form: ``home``, ``pivot``, ``travel`` (per axis ``range`` and
        ``limited_by``), ``tilt``, ``workspace``, ``unjudged``, and ``load``, ``stiffness``,
        ``resolution``, ``speed`` where rated (no key where not: never a made-up number).
        Per-axis figures are objects keyed by `AXES` with their ``units``."""
        data = {
            "home": self.home.tolist(),
            "pivot": self.pivot.tolist(),
            "travel": {
                axis: {"range": self.travel[k].tolist(), "limited_by": list(self.limited_by[k])}
                for k, axis in enumerate(AXES)
            },
            "tilt": {
                "directions": self.tilt_directions.tolist(),
                "max_tilt": self.max_tilt.tolist(),
                "limited_by": list(self.tilt_limited_by),
            },
            "workspace": {"volume": self.volume, "extent": self.extent.tolist()},
            "unjudged": list(self.unjudged),
        }
        for key, values, units in [
            ("stiffness", self.stiffness, ("N/m", "N m/rad")),
            ("speed", self.speed, ("m/s", "rad/s")),
        ]:
            if values is not None:
                data[key] = _per_axis(values, units)
        if self.resolution is not None:
            data["resolution"] = {
                "step": _per_axis(self.resolution, ("m", "rad")),
                "uncertainty": _per_axis(self.uncertainty, ("m", "rad")),
            }
        if self.load is not None:
            load = self.load
            data["load"] = {
                "unit": "N",
                "point": "pivot",
                "home": {
                    "worst": load.worst,
                    "direction": load.worst_direction.tolist(),
                    "vertical": load.vertical,
                    "vertical_payload_kg": load.payload_kg,
                },
                "travel_worst": {
                    "force": load.travel_worst,
                    "direction": load.travel_direction.tolist(),
                    "axis": load.travel_axis,
                    "offset": load.travel_offset,
                },
                "own_weight_limited": load.own_weight_limited,
            }
        return data

    def summary(self) -> str:
        """A few lines for a person: travel in mm and degrees, the least tilt, the volume."""
        lines = ["Datasheet (travel from home, each axis alone; the check binding each end)"]
        for k, axis in enumerate(AXES):
            scale, unit = (1e3, "mm") if k < 3 else (180 / np.pi, "deg")
            lo, hi = self.travel[k] * scale
            lines.append(
                f"  {axis:<6} {lo:+10.3f} .. {hi:+10.3f} {unit:<4}"
                f"  ({self.limited_by[k][0]} / {self.limited_by[k][1]})"
            )
        worst = int(np.argmin(self.max_tilt))
        lines.append(
            f"  tilt in every direction >= {np.rad2deg(self.max_tilt[worst]):.3f} deg (least "
            f"about azimuth {np.rad2deg(self.tilt_directions[worst]):.0f} deg, "
            f"{self.tilt_limited_by[worst]})"
        )
        lines.append(f"  translational workspace at home orientation: {self.volume * 1e6:.4g} cm^3")
        if self.unjudged:
            lines.append(f"  not judged (the platform gives no limits): {', '.join(self.unjudged)}")
        lines += self._rated_lines()
        return "\n".join(lines)

    def _rated_lines(self) -> list[str]:
        lines = []
        for label, values, units in [
            ("stiffness", self.stiffness, ("N/um", "N m/mrad", 1e-6, 1e-3)),
            ("resolution", self.resolution, ("um", "urad", 1e6, 1e6)),
            ("uncertainty", self.uncertainty, ("um", "urad", 1e6, 1e6)),
            ("speed", self.speed, ("mm/s", "deg/s", 1e3, 180 / np.pi)),
        ]:
            if values is None:
                lines.append(f"  {label}: not rated in the platform file")
                continue
            text = ", ".join(
                f"{axis} {v * units[2 + (k >= 3)]:.4g}"
                for k, (axis, v) in enumerate(zip(AXES, values, strict=True))
            )
            lines.append(f"  {label} ({units[0]}; {units[1]}): {text}")
        if self.load is None:
            lines.append("  load: no force or torque limit in the platform file")
        else:
            load = self.load
            lines.append(
                f"  load at the pivot: {load.vertical:.4g} N straight down "
                f"({load.payload_kg or 0:.4g} kg); {load.worst:.4g} N in the worst "
                f"direction {np.round(load.worst_direction, 3).tolist()}; over the travel "
                f"{load.travel_worst:.4g} N (at {load.travel_axis} {load.travel_offset:+.4g})"
            )
            if load.own_weight_limited:
                lines.append("  the machine's own weight takes an actuator past its rating")
        return lines


def _per_axis(values, units) -> dict:
    data = {axis: float(v) for axis, v in zip(AXES, values, strict=True)}
    return data | {"units": {axis: units[k >= 3] for k, axis in enumerate(AXES)}}


def axis_paths(home, pivot_world):
    """``path(direction, t)``: the pose ``(p, R)`` t along ``direction`` (a 6-vector: the
    translation, then the rotation vector about the pivot, world frame) from home."""
    p_h = home[:3]
    R_h = rotation_from_coordinates(home[3:], "zxz")
    eye = jnp.eye(3, dtype=home.dtype)

    def path(direction, t):  # direction: 6-vector, translation part or rotation axis
        turn = so3_exp(t * direction[3:])
        p = p_h + t * direction[:3] + (turn - eye) @ (p_h - pivot_world)
        return p, turn @ R_h

    return path


def _search(platform, path, directions, bound, threshold, margin):
    """Per direction ``(n, 6)``: the farthest t in [0, bound] of the reachable stretch from
    home, and the index of the check binding beyond it (-1: the bound)."""

    def ok_and_worst(direction, t):
        m = pose_check_margins(platform, *path(direction, t), threshold, margin)
        return jnp.all(m >= 0), jnp.argmin(m)

    def one(direction, limit):
        def ok(t):
            return ok_and_worst(direction, t)[0]

        lo, hi, oks = reachable_stretch(ok, limit, SCAN, BISECT)
        all_ok = jnp.all(oks)
        binding = ok_and_worst(direction, hi)[1]
        return jnp.where(all_ok, limit, lo), jnp.where(all_ok, -1, binding)

    return jax.vmap(one)(directions, bound)


@jax.jit
def _travel_and_tilt(platform, home, pivot, threshold, margin):
    R_h = rotation_from_coordinates(home[3:], "zxz")
    pivot_world = home[:3] + R_h @ pivot
    path = axis_paths(home, pivot_world)
    eye = jnp.eye(6, dtype=home.dtype)
    directions = jnp.concatenate([eye, -eye])  # +x .. +yaw, then -x .. -yaw
    length = 4 * characteristic_length(platform)
    bound = jnp.concatenate([jnp.full(3, length), jnp.full(3, jnp.pi)])
    bound = jnp.concatenate([bound, bound]).astype(home.dtype)
    azimuth = jnp.linspace(0.0, 2 * jnp.pi, TILT_DIRECTIONS, endpoint=False, dtype=home.dtype)
    axes = jnp.stack([jnp.cos(azimuth), jnp.sin(azimuth), jnp.zeros_like(azimuth)], -1)
    tilt_dirs = jnp.concatenate([jnp.zeros_like(axes), axes], -1)
    tilt_bound = jnp.full(TILT_DIRECTIONS, jnp.pi / 2, home.dtype)
    # one search over the axes and the tilt directions together: one program, compiled once
    found, binds = _search(
        platform,
        path,
        jnp.concatenate([directions, tilt_dirs]),
        jnp.concatenate([bound, tilt_bound]),
        threshold,
        margin,
    )
    travel, binding, tilt, tilt_binding = found[:12], binds[:12], found[12:], binds[12:]
    return travel, binding, azimuth, tilt, tilt_binding


def _names(indices) -> np.ndarray:
    names = np.array(("bound", *CHECKS), object)
    return names[np.asarray(indices) + 1]


def datasheet(
    platform: Platform,
    *,
    home=None,
    pivot=None,
    margin: float = 0.0,
    threshold: float = NEAR_SINGULAR_CONDITION,
    ratings: ActuatorRatings | None = None,
    legs=None,
    gravity: float = STANDARD_GRAVITY,
) -> Datasheet:
    """The machine's [`Datasheet`][gsp_jax.Datasheet] (see the module): travel per axis from
    ``home`` (default [`home_pose`][gsp_jax.home_pose]; Z-X-Z, m and rad), rotations about
    ``pivot`` (platform frame, m; default the platform frame's origin), every check of
    [`reachable`][gsp_jax.reachable] passing with ``margin``. With ``ratings`` (a platform
    file's `Machine.ratings`), the load, stiffness, resolution and speed it rates; the load on
    top of the platform's weight (``gravity``, m/s²) and, with ``legs``
    ([`Legs`][gsp_jax.Legs], prismatic), the legs'."""
    margin = check_margin(margin)
    kind = platform.actuation.name
    if ratings is not None and ratings.kind not in (None, kind):
        raise ValueError(f"ratings: a {ratings.kind} leg's ratings (units) for {kind} legs")
    home = home_pose(platform) if home is None else np.asarray(home, float)
    check_array("home", home, (6,))
    pivot = np.zeros(3) if pivot is None else np.asarray(pivot, float)
    check_array("pivot", pivot, (3,))
    dtype = jnp.asarray(platform.base_anchors).dtype
    args = (jnp.asarray(home, dtype), jnp.asarray(pivot, dtype))
    if not bool(np.asarray(reachable(platform, home[None], margin=margin).reachable)[0]):
        raise ValueError(f"home: {np.round(home, 6).tolist()} fails the checks itself")
    travel, binding, azimuth, tilt, tilt_binding = (
        np.asarray(x)
        for x in _travel_and_tilt(
            platform, *args, jnp.asarray(threshold, dtype), jnp.asarray(margin, dtype)
        )
    )
    ranges = np.stack([-travel[6:], travel[:6]], -1)
    names = _names(binding)
    limited = np.stack([names[6:], names[:6]], -1)
    volume, extent = _volume(platform, home, ranges[:3], threshold, margin)
    sheet = Datasheet(
        home,
        pivot,
        ranges,
        limited,
        azimuth,
        tilt,
        _names(tilt_binding),
        volume,
        extent,
        _unjudged(platform),
    )
    if ratings is None or not ratings.given:
        return sheet
    return _rated(sheet, platform, ratings, legs, gravity, dtype)


def _unjudged(platform) -> tuple:
    given = limits_given(platform)
    joint = given["base_joint_limit"] or given["platform_joint_limit"]
    return tuple(
        name
        for name, judged in (("joint", joint), ("clearance", given["leg_diameter"]))
        if not judged
    )


@jax.jit
def _rated_figures(platform, home, pivot, offsets, ratings, legs, gravity):
    R_h = rotation_from_coordinates(home[3:], "zxz")
    pivot_world = home[:3] + R_h @ pivot
    path = axis_paths(home, pivot_world)
    J = axis_jacobian(platform, path, home.dtype)
    figures = per_axis(J, ratings.speed_limit, ratings.stiffness, ratings.resolution)
    if ratings.force_limit is not None:
        eye = jnp.eye(6, dtype=home.dtype)

        def load_at(k, t):
            p, R = path(eye[k], t)
            return pose_load(platform, p, R, p + R @ pivot, ratings.force_limit, legs, gravity)

        figures["home_load"] = load_at(0, jnp.zeros((), home.dtype))
        axes = jnp.repeat(jnp.arange(6), offsets.shape[1])
        figures["travel_load"] = jax.vmap(load_at)(axes, offsets.reshape(-1))
    return figures


def _rated(sheet, platform, ratings, legs, gravity, dtype) -> Datasheet:
    arrays = {
        k: None if v is None else jnp.asarray(v, dtype)
        for k, v in zip(ratings._fields[:4], ratings[:4], strict=True)
    }
    given = ratings._replace(**arrays, sources=None, kind=None)
    offsets = travel_offsets(sheet.travel)
    figures = _rated_figures(
        platform,
        jnp.asarray(sheet.home, dtype),
        jnp.asarray(sheet.pivot, dtype),
        jnp.asarray(offsets, dtype),
        given,
        legs,
        jnp.asarray(gravity, dtype),
    )
    figures = jax.tree.map(np.asarray, figures)
    load = None
    if "home_load" in figures:
        worst, direction, vertical = figures["home_load"]
        along, directions, _ = figures["travel_load"]
        k = int(np.argmin(along))
        at_home = float(worst) <= float(along[k])  # home is on every axis's travel
        travel = (
            (float(worst), direction, AXES[0], 0.0)
            if at_home
            else (
                float(along[k]),
                directions[k],
                AXES[k // offsets.shape[1]],
                float(offsets.reshape(-1)[k]),
            )
        )
        load = LoadCapacity(
            max(float(worst), 0.0),
            direction,
            max(float(vertical), 0.0),
            max(travel[0], 0.0),
            travel[1],
            travel[2],
            travel[3],
            bool(travel[0] < 0),
            float(gravity),
        )
    return sheet._replace(
        ratings=ratings,
        load=load,
        stiffness=figures.get("stiffness"),
        resolution=figures.get("step"),
        uncertainty=figures.get("uncertainty"),
        speed=figures.get("speed"),
    )


def _volume(platform, home, box, threshold, margin):
    """The reachable share of a `GRID`³ grid over ``box`` grown by half each way (at home
    orientation), times its volume, and the reachable points' extent relative to home."""
    span = box[:, 1] - box[:, 0]
    lows, highs = box[:, 0] - span / 2, box[:, 1] + span / 2
    axes = [np.linspace(lo, hi, GRID) for lo, hi in zip(lows, highs, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    poses = np.concatenate([home[None, :3] + grid, np.tile(home[3:], (len(grid), 1))], -1)
    good = np.asarray(
        reachable(platform, poses, margin=margin, threshold=threshold).reachable, bool
    )
    cell = np.prod((highs - lows) / (GRID - 1))
    extent = (
        np.stack([grid[good].min(0), grid[good].max(0)], -1) if good.any() else np.zeros((3, 2))
    )
    return float(good.sum() * cell), extent
