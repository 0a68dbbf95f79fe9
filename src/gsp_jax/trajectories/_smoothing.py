"""Smoothing logged poses before their derivatives are taken: a zero-phase low-pass filter,
and the rates of a pose log from its (smoothed) spline or from logged rate columns.

Everything here is NumPy float64 on logged data, outside ``jit``; the spline runs in float64
whatever JAX's default (``jax.enable_x64`` inside).
[`derivative_noise`][gsp_jax.derivative_noise] says when smoothing is needed.
"""

import math

import jax
import numpy as np

from .._batching._memory import release_freed_memory
from .._checks import check_count
from ..poses._parametrisations import pose_size
from ._splines import fit_spline, sample_spline

COORDINATES = ("x", "y", "z", "psi", "theta", "phi")


ANGLES = slice(3, 6)

#: Butterworth order of one pass of the zero-phase filter (twice that in effect).
SMOOTHING_ORDER = 4


#: Relative spread of the time steps (about their median) still called uniform.
_UNIFORM_SPREAD = 1e-3


#: Padding at each end for the zero-phase filter, in periods of its cutoff.
_PAD_PERIODS = 6


def smooth_samples(
    times, poses, cutoff_hz, *, order: int = SMOOTHING_ORDER, parametrisation: str = "zxz"
) -> np.ndarray:
    """Zero-phase low-pass filter of logged poses at ``cutoff_hz``, before any derivative.

    A Butterworth filter (`scipy.signal.butter`, second-order sections) run forward and
    backward (`scipy.signal.sosfiltfilt`): zero phase, so the smoothed poses, and the
    forces from them, do not lag the log; Butterworth's pass band is maximally flat, so the
    motion below the cutoff keeps its amplitude. Running it twice squares the gain: the
    effective order is ``2 * order`` (8 by default) and the gain at the cutoff is 1/2 (-6 dB).

    The ends are padded by odd reflection (SciPy's default kind) over 6 periods of the cutoff
    (``6 * rate / cutoff_hz`` samples, at least SciPy's default ``3 * (order + 1)`` for even
    orders, at most n - 1), long enough for the filter's start-up transient to die out in the
    padding rather than in the data: SciPy's short default leaves it in the accelerations of
    the first and last ~1/cutoff_hz seconds. The reflection keeps value and slope at the ends,
    not curvature, so accelerations that do not vanish at the ends still blur there.

    The orientation is made continuous first (`continuous_orientation`: Euler-type
    angles unwrapped, because a jump of 2π is not motion; a quaternion's sign flips joined) and
    is returned so. A filtered quaternion is not exactly unit: the library normalises it.

    Args:
        times: ``(n,)`` strictly increasing and uniformly sampled, s (steps within 1e-3 of
            their median, or times that are a uniform grid printed to fewer decimals).
            Non-uniform logs must be resampled onto a uniform grid first.
        poses: ``(n, 6)`` m and rad, or ``(n, m)`` in ``parametrisation``; n must exceed
            SciPy's default padding (15 samples for order 4), which a shorter record cannot
            reflect.
        cutoff_hz: cut-off frequency, Hz, in (0, rate/2).
        order: Butterworth order of one pass (>= 1).

    Returns:
        float64 ``(n, m)``: the smoothed poses, orientation continuous.
    """
    times, poses = check_samples(times, poses, size=pose_size(parametrisation))
    return lowpass(times, continuous_orientation(poses, parametrisation), cutoff_hz, order)


def lowpass(times: np.ndarray, values: np.ndarray, cutoff_hz, order) -> np.ndarray:
    """[`smooth_samples`][gsp_jax.smooth_samples] without the unwrapping, for any number of
    columns."""
    from scipy import signal  # here, not at import: it would be most of `import gsp_jax`

    order = check_count("order", order)
    rate = uniform_rate(times)
    nyquist = rate / 2
    try:
        cutoff = float(cutoff_hz)
    except (TypeError, ValueError):
        raise ValueError(f"cutoff_hz: expected a number of Hz, got {cutoff_hz!r}") from None
    if not (0 < cutoff < nyquist):  # also refuses NaN
        raise ValueError(
            f"cutoff_hz: must lie in (0, {nyquist:.6g}) Hz, below the Nyquist frequency "
            f"{nyquist:.6g} Hz of the {rate:.6g} Hz samples; got {cutoff_hz}"
        )
    sos = signal.butter(order, cutoff, output="sos", fs=rate)
    # SciPy's default padding: 3 * (2 * sections + 1), less the trailing zero coefficients.
    zeros = min(int(np.sum(sos[:, 2] == 0)), int(np.sum(sos[:, 5] == 0)))
    default = 3 * (2 * sos.shape[0] + 1 - zeros)
    n = values.shape[0]
    if n <= default:
        raise ValueError(
            f"poses: need more than {default} samples (the filter's least padding at each end) "
            f"for an order-{order} filter, got {n}"
        )
    padlen = min(n - 1, max(default, math.ceil(_PAD_PERIODS * rate / cutoff)))
    return signal.sosfiltfilt(sos, values, axis=0, padlen=padlen)


def spline_poses(times, poses, cutoff_hz, parametrisation) -> np.ndarray:
    """The poses of a checked log as a spline is fitted to them: orientation continuous
    (`continuous_orientation`), low-passed at ``cutoff_hz`` if given
    ([`smooth_samples`][gsp_jax.smooth_samples])."""
    if cutoff_hz is None:
        return continuous_orientation(poses, parametrisation)
    return smooth_samples(times, poses, cutoff_hz, parametrisation=parametrisation)


def rates_from_samples(
    times, poses, *, cutoff_hz=None, velocities=None, accelerations=None, parametrisation="zxz"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rho, rho_dot, rho_ddot)`` at the rows of a pose log, for the force analysis.

    The poses are smoothed by [`smooth_samples`][gsp_jax.smooth_samples] when ``cutoff_hz`` is given
    (the CLI's ``--smooth HZ``), then the natural C² spline through them
    ([`fit_spline`][gsp_jax.fit_spline]) gives the rates at the rows. The angles are unwrapped in
    either case, since a 2π jump would otherwise be a spike in the rates. Where ``velocities`` or
    ``accelerations`` are given (logged by the controller), they are returned as given instead of
    the spline's: not smoothed (the CSV reader compares logged rates with the poses' own
    derivatives). In another ``parametrisation`` the orientation coordinates are smoothed and
    splined as they are, angles unwrapped where they are angles (``"xyz"``, ``"zyx"``); a
    quaternion log's signs are made continuous (``q`` and ``-q`` are one rotation) before
    (`continuous_orientation`).

    Args:
        times: ``(n,)`` strictly increasing, s (uniformly sampled when smoothing).
        poses: ``(n, 6)`` m and rad (Z-X-Z Euler angles).
        cutoff_hz: low-pass cut-off, Hz, or None for the raw samples.
        velocities: optional ``(n, 6)`` rho_dot, m/s and rad/s (Euler-angle rates).
        accelerations: optional ``(n, 6)`` rho_ddot, m/s² and rad/s².

    Returns:
        rho, rho_dot, rho_ddot: float64 ``(n, 6)`` each.
    """
    times, poses = check_samples(times, poses, size=pose_size(parametrisation))
    n, m = poses.shape
    given = {
        name: _check_rates(name, value, (n, m))
        for name, value in [("velocities", velocities), ("accelerations", accelerations)]
    }
    rho = spline_poses(times, poses, cutoff_hz, parametrisation)
    _, rho_dot, rho_ddot = spline_rates(times, rho)
    if given["velocities"] is not None:
        rho_dot = given["velocities"]
    if given["accelerations"] is not None:
        rho_ddot = given["accelerations"]
    return rho, rho_dot, rho_ddot


def _check_rates(name: str, value, shape: tuple[int, int]):
    if value is None:
        return None
    value = np.array(value, dtype=np.float64)
    if value.shape != shape:
        raise ValueError(f"{name}: expected shape {shape} to match the poses, got {value.shape}")
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{name}: contains NaN or inf")
    return value


def spline_rates(times, values):
    """The natural spline's values, first and second derivatives at its knots, float64 NumPy
    ``(n, d)`` each: fitted and sampled column by column (the columns are independent), so a
    long log's temporaries are one column's, not all of them."""
    values = np.asarray(values)
    out = [np.empty(values.shape, np.float64) for _ in range(3)]
    with jax.enable_x64(True):
        for j in range(values.shape[1]):
            spline = fit_spline(times, values[:, j : j + 1], boundary="natural")
            for whole, part in zip(out, sample_spline(spline, times), strict=True):
                whole[:, j] = np.asarray(part, dtype=np.float64)[:, 0]
            del spline
            release_freed_memory()  # XLA's freed temporaries, else they add up by column
    return tuple(out)


def continuous_orientation(poses: np.ndarray, parametrisation: str) -> np.ndarray:
    """A pose log ``(n, m)`` whose orientation coordinates change only with the motion:
    Euler-type angles unwrapped (a 2π jump is no turn), a quaternion's sign flips joined
    (`continuous_quaternions`); other coordinates as they are."""
    if parametrisation in ("zxz", "xyz", "zyx"):
        return unwrap_angles(poses)
    if parametrisation == "quaternion":
        return continuous_quaternions(poses)
    return poses


def continuous_quaternions(poses: np.ndarray) -> np.ndarray:
    """Poses ``(n, 7)`` with quaternions ``(qw, qx, qy, qz)`` in columns 3:7, each row's sign
    flipped where needed so that consecutive quaternions have a positive dot product."""
    q = poses[:, 3:]
    flips = np.concatenate([[1.0], np.sign(np.sum(q[1:] * q[:-1], axis=1))])
    flips[flips == 0] = 1.0
    out = poses.copy()
    out[:, 3:] = q * np.cumprod(flips)[:, None]
    return out


def unwrap_angles(poses: np.ndarray) -> np.ndarray:
    out = poses.copy()
    out[:, ANGLES] = np.unwrap(poses[:, ANGLES], axis=0)
    return out


def check_samples(times, poses, *, size: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Float64 ``times`` ``(n,)`` and ``poses`` ``(n, size)`` (any width if None), finite,
    the times increasing strictly; ``ValueError`` naming the argument otherwise."""
    times = np.asarray(times, dtype=np.float64)
    poses = np.asarray(poses, dtype=np.float64)
    if times.ndim != 1 or times.shape[0] < 2:
        raise ValueError(f"times: expected shape (n,) with n >= 2, got {times.shape}")
    n = times.shape[0]
    if poses.ndim != 2 or poses.shape[0] != n or (size is not None and poses.shape[1] != size):
        raise ValueError(
            f"poses: expected shape ({n}, {size or 'd'}) to match the times, got {poses.shape}"
        )
    if not np.all(np.isfinite(times)):
        raise ValueError("times: contains NaN or inf")
    if not np.all(np.isfinite(poses)):
        raise ValueError("poses: contains NaN or inf")
    steps = np.diff(times)
    if np.any(steps <= 0):
        r = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ValueError(
            f"times: must increase strictly; row {r} (t = {times[r]}) follows t = {times[r - 1]}"
        )
    return times, poses


def uniform_rate(times: np.ndarray) -> float:
    """Sampling rate of uniformly sampled times, Hz; ValueError naming the worst step if not.

    Uniform: every step within 1e-3 of the median step, or, for times printed to a step of at
    most a tenth of the sampling step, every time within 3/4 of that printed step (plus 1e-3 of
    a step) of the least-squares uniform grid, so that timestamps rounded when printed (e.g.
    300 Hz to 4 decimals: steps of 3.3 and 3.4 ms) pass. The rate is that of the
    least-squares grid.
    """
    n = times.shape[0]
    index = np.arange(n, dtype=np.float64)
    slope, offset = np.polyfit(index, times, 1)
    steps = np.diff(times)
    median = float(np.median(steps))
    spread = np.abs(steps - median) / median
    if spread.max() > _UNIFORM_SPREAD:
        grid = offset + slope * index
        printed = printed_resolution(times)
        on_grid = np.abs(times - grid) <= 0.75 * printed + _UNIFORM_SPREAD * slope
        if printed > 0.1 * slope or not np.all(on_grid):
            r = int(np.argmax(spread))
            raise ValueError(
                f"times: not uniformly sampled: the step at row {r + 1} (t = {times[r + 1]}) "
                f"is {steps[r]:.6g} s against a median step of {median:.6g} s (relative "
                f"spread {spread[r]:.3g} > {_UNIFORM_SPREAD:g}); resample onto a uniform grid "
                "first (e.g. numpy.interp)"
            )
    return float(1 / slope)


def printed_resolution(values):
    """The quantisation step of printed data, estimated from the float values themselves.

    The largest ``10**-k`` (k = 0..12) of which every finite value is a multiple to within
    1e-6 of the step plus the representation error of the value in its own float type
    (float32 values keep their printed step too). Values read from a CSV written with
    ``%.4f`` give 1e-4. A constant column gives the coarsest step its one value
    fits (1.0 for zeros): it says nothing about the printing, and
    [`derivative_noise`][gsp_jax.derivative_noise] treats constant columns as noise-free. Values
    converted after reading (degrees to radians) no longer show their step: pass the resolution
    explicitly there.

    Args:
        values: ``(n,)`` or ``(n, d)``.

    Returns:
        A float for ``(n,)``, a float64 ``(d,)`` array (one step per column) for ``(n, d)``;
        0.0 where no step fits (data not rounded, or no finite value).
    """
    values = np.asarray(values)
    eps = float(np.finfo(values.dtype if values.dtype == np.float32 else np.float64).eps)
    values = values.astype(np.float64)
    if values.ndim not in (1, 2):
        raise ValueError(f"values: expected shape (n,) or (n, d), got {values.shape}")
    columns = values[:, None] if values.ndim == 1 else values
    steps = np.array([_column_resolution(c[np.isfinite(c)], eps) for c in columns.T])
    return float(steps[0]) if values.ndim == 1 else steps


def _column_resolution(v: np.ndarray, eps: float) -> float:
    if v.size == 0:
        return 0.0
    for k in range(13):
        step = 10.0**-k
        ratio = v / step
        slack = 4 * eps * np.abs(ratio)  # representation error of v, in steps (2x margin)
        # Steps this fine are not resolved at these magnitudes: a random value would pass
        # with probability 2 * slack.
        if slack.max() > 0.1:
            return 0.0
        if np.all(np.abs(ratio - np.rint(ratio)) <= 1e-6 + slack):
            return step
    return 0.0
