"""What the printed precision of a pose log does to the spline's derivatives.

A pose log printed to a few decimals carries a rounding error of up to half a step in every
row. The interpolating spline through the rows ([`fit_spline`][gsp_jax.fit_spline], natural) passes
through that error exactly, and its second derivative amplifies it by about 1/dt²: at hundreds
of Hz a log printed to 4 decimals gives accelerations, hence inertial forces, that are mostly
noise. [`derivative_noise`][gsp_jax.derivative_noise] measures that effect for given data; the cure
is [`smooth_samples`][gsp_jax.smooth_samples] (``--smooth HZ``).
"""

import math
from dataclasses import dataclass

import numpy as np

from ._smoothing import (
    COORDINATES,
    SMOOTHING_ORDER,
    check_samples,
    lowpass,
    printed_resolution,
    spline_rates,
    unwrap_angles,
)

#: Acceleration noise, as a fraction of the signal's RMS acceleration, above which callers
#: should warn. Inertial forces are linear in the acceleration, so 10 % acceleration noise is
#: ~10 % noise on the dynamic part of the forces: the size of the usual uncertainty of the
#: masses and inertias that go into them, and about where the noise shows in a force plot.
#: Beyond it the printing, not the model, limits the result.
NOISE_WARNING_FRACTION = 0.1


#: A spectral bin counts as signal when its power exceeds the rounding noise's by this factor:
#: noise alone has an exponentially distributed periodogram, exceeding 30 times its mean with
#: probability e^-30, so no bin of noise passes, while the signal lost (bins where it is below
#: 30 times the noise) is signal that the noise would swamp anyway.
_SIGNAL_THRESHOLD = 30.0


#: A coordinate that hardly moves is judged against this share of the largest RMS acceleration
#: of its kind (translations, angles), so its noise fraction stays finite.
_FLOOR_SHARE = 0.01


#: Noise draws for the estimate: about this many noisy samples per coordinate in all.
_NOISE_SAMPLES = 4000


@dataclass(frozen=True, eq=False)
class DerivativeNoise:
    """The spline derivatives' noise implied by the printed precision, per coordinate.

    Attributes:
        resolution: printing step per coordinate ``(d,)``, m or rad (0: not rounded).
        rate: sampling rate, Hz (from the mean step).
        cutoff_hz: the low-pass cut-off the noise was estimated after, Hz, or None.
        velocity_noise: RMS noise of the spline's rho_dot ``(d,)``, m/s or rad/s.
        acceleration_noise: RMS noise of the spline's rho_ddot ``(d,)``, m/s² or rad/s².
        velocity_rms: the signal's own RMS rate ``(d,)``, m/s or rad/s.
        acceleration_rms: the signal's own RMS acceleration ``(d,)``, m/s² or rad/s².
        fraction: ``acceleration_noise / acceleration_rms`` ``(d,)``. The denominator is
            floored at 1 % of the largest ``acceleration_rms`` of the same kind (translations
            0:3, orientation coordinates 3:; all columns when d < 6), so a coordinate that
            hardly moves is judged against the motion that does happen; 0 where there is no
            noise, inf where
            there is noise but nothing of its kind moves.
    """

    resolution: np.ndarray
    rate: float
    cutoff_hz: float | None
    velocity_noise: np.ndarray
    acceleration_noise: np.ndarray
    velocity_rms: np.ndarray
    acceleration_rms: np.ndarray
    fraction: np.ndarray
    columns: tuple[str, ...] | None = None

    @property
    def noisy(self) -> bool:
        """Whether any coordinate's fraction exceeds
        [`NOISE_WARNING_FRACTION`][gsp_jax.NOISE_WARNING_FRACTION]."""
        return bool(np.any(self.fraction > NOISE_WARNING_FRACTION))

    @property
    def message(self) -> str:
        """One line: what the rounding implies for the worst coordinate, and what to do."""
        if not np.any(self.acceleration_noise > 0):
            return (
                "the poses show no printed rounding that varies (no step of 1e-12 or coarser "
                "in a moving coordinate): no rounding noise in the derivatives"
            )
        d = self.fraction.shape[0]
        j = int(np.argmax(np.where(np.isnan(self.fraction), -1.0, self.fraction)))
        names = self.columns or (COORDINATES if d == 6 else None)
        if names is None:
            name, unit = f"column {j}", "units"
        else:  # a quaternion's components have no unit
            name = names[j]
            unit = "m" if j < 3 else ("1" if name.startswith("q") else "rad")
        smoothed = "" if self.cutoff_hz is None else f", smoothed at {self.cutoff_hz:.4g} Hz,"
        head = (
            f"rounding to {_format_step(self.resolution[j])} at {self.rate:.4g} Hz{smoothed} "
            f"implies acceleration noise of {self.acceleration_noise[j]:.3g} {unit}/s^2 RMS "
            f"in {name}"
        )
        advice = (
            f"smooth the data ({_ADVICE})"
            if self.cutoff_hz is None
            else "smooth more (a lower cutoff)"
        )
        fraction = self.fraction[j]
        if not np.isfinite(fraction):
            return f"{head}, where nothing of its kind moves: {advice}"
        share = (
            f"{fraction:.3g} times the signal's RMS acceleration"
            if fraction >= 10
            else f"{100 * fraction:.3g} % of the signal's RMS acceleration"
        )
        if fraction > NOISE_WARNING_FRACTION:
            return f"{head}, {share}: {advice}"
        return f"{head}, {share} (below the {100 * NOISE_WARNING_FRACTION:.3g} % warning level)"


_ADVICE = "--smooth HZ / smooth_samples"


def _format_step(step: float) -> str:
    k = -math.log10(step) if step > 0 else math.nan
    if not (math.isfinite(k) and abs(k - round(k)) < 1e-9):
        return f"{step:.3g}"
    return "1" if round(k) == 0 else f"1e-{round(k)}"


def derivative_noise(
    times, poses, resolution=None, *, cutoff_hz=None, order: int = SMOOTHING_ORDER, columns=None
) -> DerivativeNoise:
    """What the printed precision of logged poses implies for the natural spline's derivatives.

    Measured, not modelled by a formula: rounding to a step q leaves an error that is uniform
    on ±q/2 and independent from row to row (when the motion spans many steps), and the spline
    is linear in its data, so its derivatives' error is the spline fitted to such an error. A
    few seeded draws of it (NumPy ``default_rng(0)``) through the same natural spline
    ([`fit_spline`][gsp_jax.fit_spline], [`sample_spline`][gsp_jax.sample_spline]) give the RMS
    noise of rho_dot and rho_ddot. A constant coordinate carries a constant error, which has no
    derivative: its noise is 0. Only the rounding is modelled; sensor noise counts as signal here.
    Where the motion moves less than about a step per row, the error is a staircase rather than
    independent noise, and the estimate is a guide to its size only.

    With ``cutoff_hz``, the noise is that left after [`smooth_samples`][gsp_jax.smooth_samples] at
    that cutoff (the filter is linear too, so the draws go through it): how far ``--smooth HZ``
    helps. That is the noise only; the filter's effect on the motion itself (attenuation near the
    cutoff, blur at the ends) is not included.

    The signal's own RMS rate and acceleration come from the spectrum of the data's first and
    second differences (Hann window), summed over the bins whose power exceeds the rounding
    noise's (known: white noise of variance q²/12 through the difference) 30-fold, minus that
    noise: the spline's own derivatives would be mostly noise where it matters. This assumes
    near-uniform sampling, and weights the middle of the record more than its ends.

    Args:
        times: ``(n,)`` strictly increasing, s.
        poses: ``(n, d)`` (``(n, 6)``: m and rad; the angles 3:6 are unwrapped first).
        resolution: printing step, scalar or ``(d,)``; default
            [`printed_resolution`][gsp_jax.printed_resolution] of each column of ``poses`` (pass it
            when the values were converted after reading).
        cutoff_hz: optional low-pass cut-off, Hz, as for [`smooth_samples`][gsp_jax.smooth_samples].
        order: its Butterworth order.
        columns: the columns' names for the message (default ``x .. phi`` for six columns).

    Returns:
        A [`DerivativeNoise`][gsp_jax.DerivativeNoise]; its ``message`` says the result in one line.
    """
    times, poses = check_samples(times, poses, size=None)
    n, d = poses.shape
    if resolution is None:
        resolution = printed_resolution(poses)
    resolution = np.broadcast_to(np.asarray(resolution, dtype=np.float64), (d,)).copy()
    if not np.all(np.isfinite(resolution) & (resolution >= 0)):
        raise ValueError(f"resolution: expected finite steps >= 0, got {resolution}")
    if d == 6:
        poses = unwrap_angles(poses)
    moving = np.ptp(poses, axis=0) > 0
    sigma = np.where(moving, resolution, 0.0) / math.sqrt(12)  # std of uniform ±q/2

    draws = max(1, -(-_NOISE_SAMPLES // n))
    rng = np.random.default_rng(0)
    noise = rng.uniform(-0.5, 0.5, (n, draws, d)) * np.where(moving, resolution, 0.0)
    noise = noise.reshape(n, draws * d)
    if cutoff_hz is not None:
        noise = lowpass(times, noise, cutoff_hz, order)
    _, noise_dot, noise_ddot = spline_rates(times, noise)
    velocity_noise = _rms(noise_dot.reshape(n * draws, d))
    acceleration_noise = _rms(noise_ddot.reshape(n * draws, d))

    dt = (times[-1] - times[0]) / (n - 1)
    velocity_rms = _signal_rms(times, poses, sigma, dt, order=1)
    acceleration_rms = _signal_rms(times, poses, sigma, dt, order=2)
    # Positions and orientation coordinates apart (a pose of any parametrisation, d >= 6).
    groups = [slice(0, 3), slice(3, d)] if d >= 6 else [slice(0, d)]
    floor = np.zeros(d)
    for group in groups:
        floor[group] = _FLOOR_SHARE * acceleration_rms[group].max()
    scale = np.maximum(acceleration_rms, floor)
    with np.errstate(divide="ignore", invalid="ignore"):
        fraction = np.where(acceleration_noise > 0, acceleration_noise / scale, 0.0)
    return DerivativeNoise(
        resolution=resolution,
        rate=float(1 / dt),
        cutoff_hz=None if cutoff_hz is None else float(cutoff_hz),
        velocity_noise=velocity_noise,
        acceleration_noise=acceleration_noise,
        velocity_rms=velocity_rms,
        acceleration_rms=acceleration_rms,
        fraction=fraction,
        columns=None if columns is None else tuple(columns),
    )


def _rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=0))


def _signal_rms(times, poses, sigma, dt, *, order: int) -> np.ndarray:
    """RMS of the signal's ``order``-th derivative (1 or 2) per column, rounding noise removed:
    Hann-windowed periodogram of the divided differences, over the bins clearly above the
    noise's expected periodogram. Column by column: a long log's transforms are its largest
    temporaries."""
    if poses.shape[0] < order + 2:
        return np.zeros(poses.shape[1])
    return np.concatenate(
        [
            _column_signal_rms(times, poses[:, j : j + 1], sigma[j : j + 1], dt, order)
            for j in range(poses.shape[1])
        ]
    )


def _column_signal_rms(times, poses, sigma, dt, order: int) -> np.ndarray:
    h = np.diff(times)[:, None]
    diff = np.diff(poses, axis=0) / h
    if order == 2:
        diff = 2 * np.diff(diff, axis=0) / (h[1:] + h[:-1])
    m = diff.shape[0]
    window = np.hanning(m + 2)[1:-1]  # no zero weights at the ends
    power = np.abs(np.fft.rfft(window[:, None] * diff, axis=0)) ** 2
    freq = np.fft.rfftfreq(m, d=dt)[:, None]
    gain = (2 * np.sin(np.pi * freq * dt) / dt) ** order  # |transfer| of the difference
    weight2 = np.sum(window**2)
    expected = weight2 * (sigma[None, :] * gain) ** 2
    keep = power > _SIGNAL_THRESHOLD * expected
    both_sides = np.full((power.shape[0], 1), 2.0)  # rfft: bins k and -k
    both_sides[0] = 1.0
    if m % 2 == 0:
        both_sides[-1] = 1.0  # Nyquist
    mean_square = np.sum(both_sides * np.where(keep, power - expected, 0.0), axis=0)
    return np.sqrt(np.maximum(mean_square / (m * weight2), 0.0))
