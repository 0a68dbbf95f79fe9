"""Sample times placed by a trajectory's content: part evenly in time (its duration), part
where its poses bend (its curvature), so that a budget of states spends itself on the motion
rather than on the rows of the log it came from.

The curvature density is the norm of the spline's second derivative with each coordinate in
units of its own RMS over the trajectory: scale-free (metres and radians, a 0.1 m stage and a
2.5 m simulator alike) and zero for a coordinate that does not accelerate (by more than its
values' rounding over the trajectory's duration). The spline is cubic
between knots, so its second derivative is linear there and a few points per interval
integrate the density to within their spacing.
"""

import numpy as np

from .._checks import check_count
from ._splines import Spline, dense_times, sample_spline

#: Points per knot interval at which the density is evaluated.
RESOLUTION = 16


def content_times(spline: Spline, num: int, *, curvature_share: float = 0.5) -> np.ndarray:
    """``num`` increasing times (s) over the spline's span, first and last knot included,
    with the density ``(1 - c) / duration + c · a(t) / ∫a`` (``c = curvature_share``; ``a``
    the normalised norm of the second derivative, see the module); a trajectory that does not
    accelerate is sampled evenly.

    Raises ``ValueError`` unless ``num >= 2`` and ``0 <= curvature_share <= 1``.
    """
    check_count("num", num)
    if num < 2:
        raise ValueError(f"num: at least 2 times (the two ends), got {num}")
    if not 0 <= curvature_share <= 1:
        raise ValueError(f"curvature_share: a fraction in [0, 1], got {curvature_share}")
    fine = np.asarray(dense_times(spline, RESOLUTION))
    values, _, acceleration = sample_spline(spline, fine)
    acceleration = np.asarray(acceleration, dtype=float)
    duration = fine[-1] - fine[0]
    rms = np.sqrt(np.mean(acceleration**2, axis=0))
    # A coordinate bends where its acceleration, over the whole duration, moves it by more
    # than the rounding of its values (a straight float32 spline has accelerations of 1e-7).
    size = np.max(np.abs(np.asarray(values, dtype=float)), axis=0)
    rounding = np.sqrt(np.finfo(np.asarray(values).dtype).eps) * size
    moving = rms * duration**2 > rounding
    a = np.sqrt(np.sum((acceleration[:, moving] / rms[moving]) ** 2, axis=-1))
    step = np.diff(fine)
    area = np.sum(0.5 * (a[1:] + a[:-1]) * step)
    density = np.full_like(fine, 1 / duration)
    if area > 0:
        density = (1 - curvature_share) / duration + curvature_share * a / area
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * step)])
    times = np.interp(np.linspace(0, cumulative[-1], num), cumulative, fine)
    times[0], times[-1] = fine[0], fine[-1]
    return times.astype(np.asarray(spline.knots).dtype)
