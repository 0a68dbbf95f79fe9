"""Plausibility of scale: whether a length given beside a platform (a log's positions, a
measurement's readings, a tolerance, a margin) fits the machine's size, or was most likely
typed in another unit (mm or µm for m, degrees for rad).

One judgement for the library and the command line; each entry point says it in its own words,
naming the argument, or the file and the option."""

import numpy as np

from ._platform import Platform, actuator_limits

#: Positions or lengths beyond this many times a platform's size (`machine_size`) are judged
#: to be in another unit: mm beside a platform in metres puts them 1000 times too far.
PLAUSIBLE_REACH_RATIO = 100.0

#: Largest tolerance, noise or margin taken as a fraction of the machine's size (lengths), of
#: the stroke (prismatic readings) or in radians (angles): beyond them a first-order error model
#: means nothing, and the value was most likely typed in another unit.
PLAUSIBLE_TOLERANCE = {"m": 0.05, "rad": 0.1}


def machine_size(platform: Platform) -> float:
    """How far the machine reaches from the base's origin, m: its farthest base anchor plus
    its longest stroke limit (prismatic legs), or plus the platform's farthest anchor (cranks,
    or legs without a stroke limit). The yardstick of the unit checks on logs and
    measurements (`PLAUSIBLE_REACH_RATIO`)."""
    base = float(np.linalg.norm(np.asarray(platform.base_anchors, float), axis=-1).max())
    longest = float(np.max(np.asarray(platform.leg_max, float)))  # NumPy: nothing compiled
    if platform.actuation.coordinate_unit == "m" and longest < 1e3:
        return base + longest
    return base + float(np.linalg.norm(np.asarray(platform.platform_anchors, float), -1).max())


def reach_beyond(platform: Platform, lengths) -> str | None:
    """None where the largest of ``lengths`` (m: positions' distances from the base's origin,
    or readings) lies within `PLAUSIBLE_REACH_RATIO` times `machine_size`; else what it is,
    ``"reach 2300 m, 925 times the platform's size (2.49 m)"``, for a message that goes on to
    ask whether they are in mm. NaN is not judged here (the checks of finite values are)."""
    values = np.abs(np.asarray(lengths, float))
    peak = float(np.max(values, where=np.isfinite(values), initial=0.0))
    size = machine_size(platform)
    if peak <= PLAUSIBLE_REACH_RATIO * size:
        return None
    return f"reach {peak:.4g} m, {peak / size:.0f} times the platform's size ({size:.3g} m)"


def tolerance_beyond(platform: Platform, value, kind: str) -> str | None:
    """None where ``value`` (a tolerance, noise level or margin; its largest entry) is within
    `PLAUSIBLE_TOLERANCE`; else why not, ending in the likely mistake. ``kind``: ``"length"``
    (m, against the machine's size), ``"angle"`` (rad), ``"reading"`` (the actuation's unit:
    m against the stroke's span, rad for cranks)."""
    size = machine_size(platform)
    if kind == "length":
        unit, scale, of = "m", size, f"the machine's size ({size:.3g} m)"
    elif kind == "angle" or platform.actuation.coordinate_unit == "rad":
        unit, scale, of = "rad", 1.0, "a radian"
    else:
        low, high = (np.asarray(x, float) for x in actuator_limits(platform))
        stroke = float(np.mean(high - low)) if np.all(high < 1e3) else size
        unit, scale, of = "m", stroke, f"the stroke ({stroke:.3g} m)"
    fraction = PLAUSIBLE_TOLERANCE[unit]
    largest = float(np.max(np.asarray(value, float)))
    if not largest > fraction * scale:
        return None
    return (
        f"{largest:g} {unit} is more than {fraction:g} of {of}, beyond what a first-order error "
        f"model describes: it is in {unit} (was it typed in "
        f"{'µm or mm' if unit == 'm' else 'degrees'}?)"
    )
