"""Logged poses: printed resolution, the derivative noise it implies, zero-phase smoothing."""

import numpy as np
import pytest

from gsp_jax import (
    NOISE_WARNING_FRACTION,
    derivative_noise,
    printed_resolution,
    rates_from_samples,
    smooth_samples,
)

RATE = 500.0
T = np.arange(1000) / RATE  # 2 s at 500 Hz; one shape for every spline fit below
Z, THETA = 2, 4
INTERIOR = (T >= 0.2) & (T <= T[-1] - 0.2)  # filtfilt's and the natural ends' edge effects


def heave_and_roll():
    """Desktop-scale heave (z, 1.5 Hz) and roll (theta, 1 Hz); exact accelerations."""
    w_z, w_theta = 2 * np.pi * 1.5, 2 * np.pi * 1.0
    poses = np.zeros((T.size, 6))
    poses[:, Z] = 0.2 + 0.01 * np.sin(w_z * T)
    poses[:, 3] = 0.1
    poses[:, THETA] = 0.05 * np.sin(w_theta * T)
    poses[:, 5] = -0.1
    acc = np.zeros_like(poses)
    acc[:, Z] = -0.01 * w_z**2 * np.sin(w_z * T)
    acc[:, THETA] = -0.05 * w_theta**2 * np.sin(w_theta * T)
    return poses, acc


def relative_error(rho_ddot, acc, mask=slice(None)):
    """RMS acceleration error over the RMS of the exact acceleration, for z and theta."""
    cols = [Z, THETA]
    err = np.sqrt(np.mean((rho_ddot[mask][:, cols] - acc[mask][:, cols]) ** 2, axis=0))
    return err / np.sqrt(np.mean(acc[mask][:, cols] ** 2, axis=0))


def test_printed_resolution():
    rng = np.random.default_rng(1)
    values = rng.uniform(-2.0, 2.0, (200, 3))
    assert printed_resolution(np.round(values[:, 0], 4)) == pytest.approx(1e-4, rel=1e-12)
    assert printed_resolution(np.round(values[:, 0], 6)) == pytest.approx(1e-6, rel=1e-12)
    assert printed_resolution(values[:, 0]) == 0.0
    # As read back from a CSV printed with %.4f; a NaN is ignored.
    text = [float(f"{v:.4f}") for v in values[:, 1]] + [float("nan")]
    assert printed_resolution(np.array(text)) == pytest.approx(1e-4, rel=1e-12)
    # Small values are no multiple of a coarse step; float32 data keep their printed step.
    assert printed_resolution(np.array([0.0, 1e-4, 0.0, 1e-4])) == pytest.approx(1e-4, rel=1e-12)
    rounded32 = np.round(values[:, 0], 4).astype(np.float32)
    assert printed_resolution(rounded32) == pytest.approx(1e-4, rel=1e-12)
    # Per column: a float64 (d,) array.
    mixed = np.column_stack(
        [np.round(values[:, 0], 2), np.round(values[:, 1], 5), 1e3 * values[:, 2]]
    )
    steps = printed_resolution(mixed)
    assert steps.shape == (3,) and steps.dtype == np.float64
    np.testing.assert_allclose(steps, [1e-2, 1e-5, 0.0], rtol=1e-12)


@pytest.mark.parametrize("decimals", [4, 6])
def test_rounding_noise_estimate_matches_measured_error(decimals):
    poses, acc = heave_and_roll()
    printed = np.round(poses, decimals)
    _, _, rho_ddot = rates_from_samples(T, printed)
    measured = relative_error(rho_ddot, acc)
    # Measured: 68.6 (z), 30.1 (theta) at 4 decimals; 0.70, 0.38 at 6.
    assert np.all(measured > (10.0 if decimals == 4 else 0.3))

    noise = derivative_noise(T, printed)
    np.testing.assert_allclose(noise.resolution[[Z, THETA]], 10.0**-decimals, rtol=1e-12)
    assert noise.rate == pytest.approx(RATE, rel=1e-12)
    # The signal's RMS acceleration is recovered from under the noise (within 5e-5 measured).
    exact_rms = np.sqrt(np.mean(acc[:, [Z, THETA]] ** 2, axis=0))
    np.testing.assert_allclose(noise.acceleration_rms[[Z, THETA]], exact_rms, rtol=1e-2)
    estimated = noise.fraction[[Z, THETA]]
    assert np.all(estimated > NOISE_WARNING_FRACTION) and noise.noisy
    # Measured ratios estimated/measured: 1.00, 1.02 (4 decimals), 0.98, 0.82 (6 decimals).
    # Factor 1.5: the estimate models the rounding as independent uniform noise, while the
    # rounding of a smooth motion is deterministic and correlated where it moves slowly.
    np.testing.assert_array_less(estimated / measured, 1.5)
    np.testing.assert_array_less(measured / estimated, 1.5)
    # The constant coordinates carry a constant rounding error: no noise.
    np.testing.assert_array_equal(noise.fraction[[0, 1, 3, 5]], 0.0)
    assert f"rounding to 1e-{decimals} at 500 Hz" in noise.message
    assert "in z" in noise.message and "smooth the data" in noise.message


def test_smoothing_removes_the_rounding_noise():
    poses, acc = heave_and_roll()
    printed = np.round(poses, 4)
    rho, rho_dot, rho_ddot = rates_from_samples(T, printed, cutoff_hz=20)
    assert rho.shape == rho_dot.shape == rho_ddot.shape == (T.size, 6)
    assert rho_ddot.dtype == np.float64
    smoothed = relative_error(rho_ddot, acc, INTERIOR)
    # Measured 0.065 (z), 0.028 (theta), against 68.6 and 30.1 unsmoothed. What is left is the
    # rounding noise below 20 Hz (for white noise its acceleration grows as cutoff^2.5):
    # 0.04 m/s^2 against z's 0.63 m/s^2 RMS, so the 5 % asked for is out of reach for z at
    # 20 Hz (10 Hz gives 1.7 %). Tolerances 1.5x the measured, rounded up.
    np.testing.assert_array_less(smoothed, [0.1, 0.05])
    # The smoothed poses follow the motion (no lag, no attenuation at 1.5 Hz): measured
    # 2.8e-5 at most, under the 5e-5 of the rounding itself.
    np.testing.assert_allclose(rho, poses, atol=5e-5)

    # The estimate after smoothing: 0.087 and 0.040, 1.34x and 1.42x the measured: on the safe
    # side. The rounding error of this deterministic motion is not quite the white noise the
    # estimate assumes, which matters more for the little of it left below 20 Hz; factor 2.
    noise = derivative_noise(T, printed, cutoff_hz=20)
    ratio = noise.fraction[[Z, THETA]] / smoothed
    assert np.all((ratio > 1 / 2) & (ratio < 2))
    assert "smoothed at 20 Hz" in noise.message


def test_unrounded_data_have_no_rounding_noise():
    poses, _ = heave_and_roll()
    noise = derivative_noise(T, poses)
    np.testing.assert_array_equal(noise.resolution[[Z, THETA]], 0.0)
    np.testing.assert_array_equal(noise.acceleration_noise, 0.0)
    np.testing.assert_array_equal(noise.fraction, 0.0)
    assert not noise.noisy and "no printed rounding" in noise.message


def test_angles_are_unwrapped_before_filtering():
    poses = np.zeros((T.size, 6))
    poses[:, 2] = 0.2
    psi = 3.0 + 0.5 * T  # crosses pi at t = 0.28 s
    poses[:, 3] = np.angle(np.exp(1j * psi))  # as logged: wrapped to (-pi, pi]
    assert np.abs(np.diff(poses[:, 3])).max() > 6  # the wrap is in the data
    smoothed = smooth_samples(T, poses, 20.0)
    assert smoothed.shape == (T.size, 6) and smoothed.dtype == np.float64
    # A ramp passes the zero-phase filter unchanged, but for the start-up transient left at
    # the ends after 6 cutoff periods of padding: measured 1.9e-9 rad there, 2e-13 inside.
    np.testing.assert_allclose(smoothed[:, 3], psi, atol=1e-7)
    np.testing.assert_allclose(smoothed[INTERIOR, 3], psi[INTERIOR], atol=1e-11)
    # No spike where the log wraps: an unfiltered 2 pi jump would be ~3000 rad/s in one row.
    # Measured: rate error 1.4e-7 rad/s, acceleration 4.4e-5 rad/s^2 (at the ends) smoothed;
    # 4e-13 and 2e-9 unsmoothed (unwrapped too).
    for cutoff in [20.0, None]:
        _, rho_dot, rho_ddot = rates_from_samples(T, poses, cutoff_hz=cutoff)
        np.testing.assert_allclose(rho_dot[:, 3], 0.5, atol=1e-5)
        np.testing.assert_allclose(rho_ddot[:, 3], 0.0, atol=1e-3)


def test_rounded_timestamps_count_as_uniform():
    times = np.round(np.arange(600) / 300.0, 4)  # steps of 3.3 and 3.4 ms
    poses = np.zeros((600, 6))
    poses[:, 2] = np.sin(2 * np.pi * times)
    smoothed = smooth_samples(times, poses, 10.0)
    np.testing.assert_allclose(smoothed[100:-100, 2], poses[100:-100, 2], atol=1e-3)


def test_bad_inputs_name_the_argument():
    poses = np.zeros((T.size, 6))
    uneven = T.copy()
    uneven[500:] += 0.5 / RATE  # one step 1.5x the others
    with pytest.raises(ValueError, match=r"times: not uniformly sampled.*row 500"):
        smooth_samples(uneven, poses, 20.0)
    for cutoff in [250.0, 300.0, 0.0, -1.0, float("nan")]:
        with pytest.raises(ValueError, match=r"cutoff_hz: .*Nyquist frequency 250 Hz of the 500"):
            smooth_samples(T, poses, cutoff)
    with pytest.raises(ValueError, match="poses: need more than 15 samples"):
        smooth_samples(T[:15], poses[:15], 20.0)
    smooth_samples(T[:16], poses[:16], 20.0)  # the least that works for order 4
    with pytest.raises(ValueError, match="order"):
        smooth_samples(T, poses, 20.0, order=0)
    with pytest.raises(ValueError, match="poses: expected shape"):
        smooth_samples(T, poses[:, :5], 20.0)
    with pytest.raises(ValueError, match="times: must increase strictly"):
        rates_from_samples(T[::-1], poses)
    with pytest.raises(ValueError, match=r"velocities: expected shape \(1000, 6\)"):
        rates_from_samples(T, poses, velocities=np.zeros((T.size, 5)))
    with pytest.raises(ValueError, match=r"accelerations: expected shape \(1000, 6\)"):
        rates_from_samples(T, poses, accelerations=np.zeros((T.size - 1, 6)))
    with pytest.raises(ValueError, match="resolution"):
        derivative_noise(T, poses, resolution=-1e-4)


def test_given_rates_are_returned_as_given():
    poses, _ = heave_and_roll()
    rng = np.random.default_rng(2)
    velocities, accelerations = rng.normal(size=(2, T.size, 6))
    rho, rho_dot, rho_ddot = rates_from_samples(
        T, poses, cutoff_hz=20, velocities=velocities, accelerations=accelerations
    )
    np.testing.assert_array_equal(rho_dot, velocities)
    np.testing.assert_array_equal(rho_ddot, accelerations)
    np.testing.assert_array_equal(rho, smooth_samples(T, poses, 20))
    # Only one given: the other is the spline's.
    _, _, spline_ddot = rates_from_samples(T, poses)
    _, rho_dot, rho_ddot = rates_from_samples(T, poses, velocities=velocities)
    np.testing.assert_array_equal(rho_dot, velocities)
    np.testing.assert_array_equal(rho_ddot, spline_ddot)
