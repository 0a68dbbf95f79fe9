"""Default bounds of a design search, taken from the starting platform so that the optimiser
moves its anchors without folding them onto the axis or out of their mounting planes."""

from typing import TYPE_CHECKING

import numpy as np

from ._platform import Platform

if TYPE_CHECKING:
    from . import DesignObjective

#: Default radius bounds, as fractions of the starting anchors' least and greatest radius.
RADIUS_SHRINK = 0.5
RADIUS_GROWTH = 1.25


def _radius_bounds(points, given) -> tuple[float, float]:
    if given is not None:
        return tuple(map(float, given))  # checked by DesignObjective
    r = np.linalg.norm(np.asarray(points)[:, :2], axis=-1)
    return (RADIUS_SHRINK * float(r.min()), RADIUS_GROWTH * float(r.max()))


def _height_bounds(points, tolerance: float) -> tuple[float, float]:
    z = np.asarray(points)[:, 2]
    return (float(z.min()) - tolerance, float(z.max()) + tolerance)


def default_objective(
    platform: Platform,
    *,
    peak_force_weight: float,
    stroke_margin: float,
    min_spacing: float,
    height_tolerance: float,
    base_radius: tuple[float, float] | None = None,
    platform_radius: tuple[float, float] | None = None,
) -> "DesignObjective":
    """The :class:`gsp_jax.DesignObjective` of ``gsp-jax optimise``, bounded around
    ``platform``, the starting design (lengths in m).

    Radius bounds (each anchor's distance from its body's z axis), unless given as
    ``(low, high)``: from 0.5 times the least to 1.25 times the greatest radius of that
    body's anchors in ``platform``. Height bounds: the z range of that body's anchors in
    ``platform`` (base: world frame; platform: platform frame), widened by
    ``height_tolerance`` on both sides. The other fields keep the objective's defaults.

    Raises ``ValueError`` for bounds the objective rejects (e.g. ``low >= high``).
    """
    from . import DesignObjective  # at call time: its defining module may move

    return DesignObjective(
        peak_force_weight=peak_force_weight,
        stroke_margin=stroke_margin,
        min_spacing=min_spacing,
        base_radius=_radius_bounds(platform.base_anchors, base_radius),
        platform_radius=_radius_bounds(platform.platform_anchors, platform_radius),
        base_height=_height_bounds(platform.base_anchors, height_tolerance),
        platform_height=_height_bounds(platform.platform_anchors, height_tolerance),
    )
