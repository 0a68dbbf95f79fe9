"""Sample times by a trajectory's content: their density against one integrated independently
(second differences of the spline's values, not its second derivative), and the states they
give the design objective against every row of a long log."""

import numpy as np
import pytest

import gsp_jax

#: A 20 s log at 500 Hz of a desktop stage that hovers, then heaves and rolls for about a
#: second around t = 10 s.
RATE, DURATION = 500, 20.0


def _burst_log():
    t = np.arange(int(DURATION * RATE) + 1) / RATE
    burst = np.exp(-(((t - 10) / 0.15) ** 2))
    poses = np.zeros((len(t), 6))
    poses[:, 2] = 0.19 + 0.01 * burst * np.sin(2 * np.pi * 4 * (t - 10))
    poses[:, 3] = np.deg2rad(8) * burst * np.sin(2 * np.pi * 3 * (t - 10))
    return t, poses


@pytest.fixture(scope="module")
def burst():
    t, poses = _burst_log()
    return t, poses, gsp_jax.fit_spline(t, poses, boundary="natural")


def test_content_times_follow_the_motion(burst):
    t, poses, spline = burst
    times = gsp_jax.content_times(spline, 400)
    assert times.shape == (400,) and times[0] == t[0] and times[-1] == t[-1]
    assert np.all(np.diff(times) > 0)
    # The expected share of the samples in 9.5-10.5 s: half by duration (1/20), half by the
    # normalised acceleration, here from second differences of the spline's values.
    fine = np.linspace(0, DURATION, 200_001)
    values, _, _ = gsp_jax.sample_spline(spline, fine)
    h = fine[1] - fine[0]
    second = np.diff(np.asarray(values), 2, axis=0) / h**2
    scale = np.sqrt(np.mean(second**2, axis=0))
    moving = scale > 0
    a = np.linalg.norm(second[:, moving] / scale[moving], axis=-1)
    inside = (fine[1:-1] > 9.5) & (fine[1:-1] < 10.5)
    expected = 0.5 * (1.0 / DURATION) + 0.5 * a[inside].sum() / a.sum()
    share = np.mean((times > 9.5) & (times < 10.5))
    assert expected > 0.4  # the burst takes most of the curvature half
    assert share == pytest.approx(expected, abs=2 / 400)


def test_content_times_of_a_steady_motion_are_even():
    t = np.linspace(0, 2, 9)
    poses = np.zeros((9, 6))
    poses[:, 0] = 0.05 * t  # constant velocity: a natural spline does not accelerate
    spline = gsp_jax.fit_spline(t, poses, boundary="natural")
    np.testing.assert_allclose(gsp_jax.content_times(spline, 5), [0, 0.5, 1, 1.5, 2], atol=1e-12)
    with pytest.raises(ValueError, match="num: at least 2"):
        gsp_jax.content_times(spline, 1)
    with pytest.raises(ValueError, match="curvature_share"):
        gsp_jax.content_times(spline, 5, curvature_share=1.5)


def test_content_states_find_the_peak_force_that_every_row_gives(burst):
    """300 states by content find the peak |Q| of all 10,001 rows to 0.1 %; 1,001 states, one
    per ten rows, miss it by more (they step over the burst's peaks)."""
    t, poses, spline = burst
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.2, 0.8).replace(
        mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25
    )

    every_row = gsp_jax.design_problem(platform, spline, samples_per_interval=1)
    content = gsp_jax.design_problem(platform, spline, states=300)
    assert len(every_row.rho) == len(t) and len(content.rho) == 300
    # One sweep of both state sets (one compilation), split after.
    states = [np.concatenate([getattr(p, k) for p in (every_row, content)]) for k in RATES]
    forces = np.max(np.abs(gsp_jax.sweep(platform, *states).forces), axis=-1)
    rows, placed = forces[: len(t)], forces[len(t) :]
    reference = rows.max()
    assert placed.max() == pytest.approx(reference, rel=1e-3)
    assert rows[::10].max() < (1 - 5e-3) * reference


RATES = ("rho", "rho_dot", "rho_ddot")
