"""Default bounds of a design search, taken from the starting platform so that the optimiser
moves its anchors without folding them onto the axis or out of their mounting planes. Every
default is a fraction of the start (its anchors' radii and spacing, its stroke, its
characteristic length L), never a length in metres: the same defaults fit a 0.1 m desktop
hexapod and a 2.5 m motion simulator."""

import numpy as np

from ..kinematics._buildability import anchor_turns, limits_given
from ..kinematics._kinematics import characteristic_length
from ..platform._platform import Platform, actuator_limits
from ..platform._plausible import machine_size, reach_beyond
from ._objective import DesignObjective
from ._terms import pair_distances_sq

#: Default radius bounds, as fractions of the starting anchors' least and greatest radius.
RADIUS_SHRINK = 0.5
RADIUS_GROWTH = 1.25
#: Default least anchor spacing: this fraction of the start's least distance between two
#: anchors of one body.
SPACING_FRACTION = 0.5
#: Default stroke margin: this fraction of the least stroke ``leg_max - leg_min``.
STROKE_MARGIN_FRACTION = 0.01
#: Default height tolerance of the anchors' mounting planes: this fraction of L.
HEIGHT_TOLERANCE_FRACTION = 0.05
#: Default margins of the buildability penalties, fractions: the joints are kept within 98 %
#: of their limits and the legs 5 % farther apart than their diameter, so that a design the
#: soft penalties leave just past a bound still passes the exact check.
JOINT_MARGIN = 0.02
CLEARANCE_MARGIN = 0.05


def least_spacing(platform: Platform) -> float:
    """The least distance between two anchors of one body, m."""
    squared = [pair_distances_sq(p) for p in (platform.base_anchors, platform.platform_anchors)]
    return float(np.sqrt(min(float(np.min(d2)) for d2 in squared)))


def turns_one_way(points) -> bool:
    """Whether the polygon through ``points`` (leg order, seen along z) turns the same way
    about the z axis from every anchor to the next: what ``keep_polygons`` keeps."""
    cross = np.asarray(anchor_turns(points))
    return bool(np.all(cross > 0) or np.all(cross < 0))


def _radius_bounds(points, given) -> tuple[float, float]:
    if given is not None:
        return tuple(map(float, given))  # checked by DesignObjective
    r = np.linalg.norm(np.asarray(points)[:, :2], axis=-1)
    return (RADIUS_SHRINK * float(r.min()), RADIUS_GROWTH * float(r.max()))


def _height_bounds(points, tolerance: float) -> tuple[float, float]:
    z = np.asarray(points)[:, 2]
    return (float(z.min()) - tolerance, float(z.max()) + tolerance)


def _check_lengths(
    platform, stroke_margin, min_spacing, height_tolerance, base_radius, platform_radius
) -> None:
    """``ValueError`` naming the argument for a length given that no design within the bounds
    can meet, or that is most likely in mm (see `default_objective`). NumPy only: nothing is
    compiled before the bounds are judged."""
    size = machine_size(platform)
    if height_tolerance is not None and height_tolerance > size:
        raise ValueError(
            f"height_tolerance: {height_tolerance:g} m is more than the machine's size "
            f"({size:.3g} m): was it typed in mm?"
        )
    for name, given in (("base_radius", base_radius), ("platform_radius", platform_radius)):
        beyond = None if given is None else reach_beyond(platform, given)
        if beyond is not None:
            raise ValueError(f"{name}: the bounds {beyond}: are they in mm?")
    low, high = (np.asarray(x, float) for x in actuator_limits(platform))
    stroke = float(np.min(high - low))
    if stroke_margin is not None and np.isfinite(stroke) and stroke_margin >= stroke / 2:
        unit = platform.actuation.coordinate_unit
        raise ValueError(
            f"stroke_margin: {stroke_margin:g} {unit} leaves no reading of the least stroke "
            f"({stroke:.4g} {unit}) within both margins: was it typed in "
            + ("mm?" if unit == "m" else "degrees?")
        )
    if min_spacing is None:
        return
    # No two points of a cylinder are farther apart than its diagonal. The default height
    # tolerance is bounded by its fraction of the farthest platform anchor (the characteristic
    # length is their RMS), so that the bound holds without computing it.
    farthest_anchor = float(np.linalg.norm(np.asarray(platform.platform_anchors, float), -1).max())
    tolerance = (
        HEIGHT_TOLERANCE_FRACTION * farthest_anchor
        if height_tolerance is None
        else height_tolerance
    )
    bodies = (
        ("base", platform.base_anchors, base_radius),
        ("platform", platform.platform_anchors, platform_radius),
    )
    for body, anchors, given in bodies:
        radius = float(np.max(_radius_bounds(anchors, given)))
        z_low, z_high = _height_bounds(anchors, tolerance)
        farthest = float(np.hypot(2 * radius, z_high - z_low))
        if min_spacing > farthest:
            raise ValueError(
                f"min_spacing: {min_spacing:g} m is more than any two {body} anchors can be "
                f"apart within their bounds (radius <= {radius:.4g} m, heights within "
                f"{z_high - z_low:.4g} m: at most {farthest:.4g} m): was it typed in mm?"
            )


def default_objective(
    platform: Platform,
    *,
    peak_force_weight: float,
    stroke_margin: float | None = None,
    min_spacing: float | None = None,
    height_tolerance: float | None = None,
    base_radius: tuple[float, float] | None = None,
    platform_radius: tuple[float, float] | None = None,
) -> "DesignObjective":
    """The [`DesignObjective`][gsp_jax.DesignObjective] of ``gsp-jax optimise``, bounded around
    ``platform``, the starting design (lengths in m; None: the default, from the start).

    Radius bounds (each anchor's distance from its body's z axis), unless given as
    ``(low, high)``: from 0.5 times the least to 1.25 times the greatest radius of that
    body's anchors in ``platform``. Height bounds: the z range of that body's anchors in
    ``platform`` (base: world frame; platform: platform frame), widened by
    ``height_tolerance`` on both sides (default `HEIGHT_TOLERANCE_FRACTION` of the
    characteristic length). ``min_spacing`` defaults to `SPACING_FRACTION` of the
    start's least anchor spacing, ``stroke_margin`` to `STROKE_MARGIN_FRACTION` of its
    least stroke. The joint limits and the leg diameter are the platform's own, kept with
    the margins `JOINT_MARGIN` and `CLEARANCE_MARGIN`; the anchor polygons are
    kept turning one way (``keep_polygons``) where they do so in ``platform``. The other
    fields keep the objective's defaults.

    Raises ``ValueError`` for bounds the objective rejects (e.g. ``low >= high``), and for
    lengths that no design within the bounds can meet or that are most likely in mm: a stroke
    margin of half the least stroke or more, a spacing beyond any two anchors' distance within
    the bounds, a height tolerance beyond the machine's size, radius bounds beyond a hundred
    times it.
    """
    _check_lengths(
        platform, stroke_margin, min_spacing, height_tolerance, base_radius, platform_radius
    )
    if height_tolerance is None:
        height_tolerance = HEIGHT_TOLERANCE_FRACTION * float(characteristic_length(platform))
    if min_spacing is None:
        min_spacing = SPACING_FRACTION * least_spacing(platform)
    if stroke_margin is None:
        low, high = (np.asarray(x, float) for x in actuator_limits(platform))
        stroke_margin = STROKE_MARGIN_FRACTION * float(np.min(high - low))
    radii = {
        "base": _radius_bounds(platform.base_anchors, base_radius),
        "platform": _radius_bounds(platform.platform_anchors, platform_radius),
    }
    heights = {
        "base": _height_bounds(platform.base_anchors, height_tolerance),
        "platform": _height_bounds(platform.platform_anchors, height_tolerance),
    }
    return DesignObjective(
        peak_force_weight=peak_force_weight,
        joint_margin=JOINT_MARGIN,
        clearance_margin=CLEARANCE_MARGIN,
        keep_polygons=turns_one_way(platform.base_anchors)
        and turns_one_way(platform.platform_anchors),
        stroke_margin=float(stroke_margin),
        min_spacing=float(min_spacing),
        base_radius=radii["base"],
        platform_radius=radii["platform"],
        base_height=heights["base"],
        platform_height=heights["platform"],
    )


def describe_bounds(objective: "DesignObjective") -> str:
    """The bounds and margins of ``objective``, one line each, for the command line."""
    lines = [
        f"  least anchor spacing {objective.min_spacing:.4g} m, "
        f"stroke margin {objective.stroke_margin:.4g} m"
    ]
    for name in ("base", "platform"):
        r = getattr(objective, f"{name}_radius")
        z = getattr(objective, f"{name}_height")
        lines.append(
            f"  {name} anchors: radius {r[0]:.4g} to {r[1]:.4g} m, z {z[0]:.4g} to {z[1]:.4g} m"
        )
    return "\n".join(lines)


def describe_build_limits(platform: Platform, objective: "DesignObjective") -> str:
    """The buildability constraints the objective keeps, from the platform's file, one line
    each, for the command line (the ones the file does not set named as not checked)."""
    lines = []
    given = limits_given(platform)
    for name in ("base", "platform"):
        limit = np.rad2deg(np.asarray(getattr(platform, f"{name}_joint_limit")))
        if not given[f"{name}_joint_limit"]:
            lines.append(f"  {name} joints: no limit given ({name}_joint_limit), not checked")
        else:
            lines.append(
                f"  {name} joints: within {limit.min():.4g} to {limit.max():.4g} deg of their "
                f"axes, kept {objective.joint_margin:.0%} inside"
            )
    diameter = float(np.asarray(platform.leg_diameter))
    if given["leg_diameter"]:
        lines.append(
            f"  legs: axes at least {diameter:.4g} m apart (leg_diameter), kept "
            f"{objective.clearance_margin:.0%} farther"
        )
    else:
        lines.append("  legs: no leg_diameter given, clearance not checked")
    lines.append(
        "  anchor polygons: kept turning one way (not crossing)"
        if objective.keep_polygons
        else "  anchor polygons: the start's do not turn one way in leg order; not kept"
    )
    return "\n".join(lines)
