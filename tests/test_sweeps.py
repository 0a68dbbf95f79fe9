"""Sweeps over trajectories, platforms and workspace grids; dense checks; sizing report."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import random_platform

import gsp_jax


def test_trajectory_batch_sweep_matches_single_calls(paper):
    track = gsp_jax.paper_track(5.0)
    t = jnp.linspace(0.0, 2.5, 40)
    offsets = jnp.broadcast_to(jnp.linspace(-0.05, 0.05, 3)[:, None, None], (3, 40, 6))
    rho, rho_dot, rho_ddot = (
        jnp.broadcast_to(x[None], (3, 40, 6)) for x in gsp_jax.sample_spline(track, t)
    )
    rho = rho + offsets
    result = gsp_jax.force_analysis(paper, rho, rho_dot, rho_ddot)
    assert result.forces.shape == (3, 40, 6)
    for i in (0, 2):
        for k in (0, 17, 39):
            ref = gsp_jax.actuator_forces(paper, rho[i, k], rho_dot[i, k], rho_ddot[i, k])
            np.testing.assert_allclose(result.forces[i, k], ref, rtol=1e-12)


def test_chunked_sweep_equals_one_call(paper):
    rho = gsp_jax.sample_poses(jax.random.key(1), 1000, jnp.array([0.3, -0.3, 2.5, -0.3, 0.4, 0.3]))
    rho_dot = jax.random.normal(jax.random.key(2), rho.shape)
    rho_ddot = jax.random.normal(jax.random.key(3), rho.shape)
    whole = gsp_jax.force_analysis(paper, rho, rho_dot, rho_ddot)
    chunked = gsp_jax.sweep(paper, rho, rho_dot, rho_ddot, chunk_size=300)
    # Chunks of another size vectorise differently: equal to rounding, not bit for bit.
    for a, b in zip(whole, chunked, strict=True):
        np.testing.assert_allclose(np.asarray(a), b, rtol=1e-12, atol=1e-9)


def test_platform_sweep(paper, monkeypatch):
    """Each platform of a stacked batch gives its own force_analysis; the states are padded
    to their octave bucket only (6 for 5), not to the smallest bucket, which every platform
    would compute."""
    from gsp_jax import internal

    platforms = [paper, random_platform(1), random_platform(2)]
    stacked = gsp_jax.stack_platforms(platforms)
    rho = (
        jnp.tile(jnp.array([0.0, 0.0, 2.2, 0.1, 0.2, 0.3]), (5, 1))
        + 0.01 * jnp.arange(5.0)[:, None]
    )
    zeros = jnp.zeros_like(rho)
    kernel, rows = internal.batching.kernel, []

    def recording(fn, platform, states, *args, **kwargs):
        rows.append(states[0].shape[0])
        return kernel(fn, platform, states, *args, **kwargs)

    monkeypatch.setattr(internal.batching, "kernel", recording)
    result = gsp_jax.platform_sweep(stacked, rho, zeros, zeros)
    monkeypatch.undo()
    assert rows == [6]
    assert result.forces.shape == (3, 5, 6)
    for i, platform in enumerate(platforms):
        ref = gsp_jax.force_analysis(platform, rho, zeros, zeros)
        np.testing.assert_allclose(result.forces[i], ref.forces, rtol=1e-12)
        np.testing.assert_allclose(result.condition_number[i], ref.condition_number, rtol=1e-12)
    with pytest.raises(ValueError, match="leading platform axis"):
        gsp_jax.platform_sweep(paper, rho, zeros, zeros)


def test_dense_check_finds_singularity_between_samples(paper):
    """The paper track crosses near-singular poses between its waypoints, not only at one."""
    check = gsp_jax.check_trajectory(paper, gsp_jax.paper_track(5.0), samples_per_interval=40)
    at_waypoints = gsp_jax.force_analysis(
        paper, gsp_jax.paper_poses(), jnp.zeros((6, 6)), jnp.zeros((6, 6))
    )
    assert not check.ok
    starts = [a for a, _ in check.near_singular_intervals]
    # Waypoint 4 (t = 3 s) and a crossing between waypoints 2 and 3 (t in (1, 2)).
    assert any(a <= 3.0 <= b for a, b in check.near_singular_intervals)
    assert any(1.0 < a < 2.0 for a in starts)
    np.testing.assert_array_equal(
        at_waypoints.near_singular, [False, False, False, True, False, False]
    )


def test_workspace_maps(paper):
    grid = gsp_jax.position_grid(
        [0.0, 0.0, 0.0], jnp.linspace(-1, 1, 5), jnp.linspace(-1, 1, 4), [2.5]
    )
    assert grid.shape == (5, 4, 1, 6)
    wmap = gsp_jax.workspace_map(paper, grid)
    assert wmap.condition_number.shape == (5, 4, 1)
    # The map holds the platform still: max |Q| is that of a static solve at each pose.
    ref = gsp_jax.actuator_forces(paper, grid[2, 1, 0], jnp.zeros(6), jnp.zeros(6))
    np.testing.assert_allclose(
        wmap.max_abs_force[2, 1, 0], np.max(np.abs(np.asarray(ref))), rtol=1e-12
    )
    orientations = gsp_jax.orientation_grid([0.0, 0.0, 2.5], [0.0, 1.0], [0.0, 0.2, 0.4], [0.0])
    assert orientations.shape == (2, 3, 1, 6)
    omap = gsp_jax.workspace_map(paper, orientations)
    assert np.all(np.isfinite(omap.condition_number))


def test_sizing_report(paper):
    track = gsp_jax.paper_track(5.0)
    t = jnp.linspace(0.0, 2.0, 401)
    analysis = gsp_jax.force_analysis(paper, *gsp_jax.sample_spline(track, t))
    report = gsp_jax.sizing_report(paper, t, analysis)
    Q = np.asarray(analysis.forces)
    np.testing.assert_allclose(report.peak_force, np.abs(Q).max(0))
    np.testing.assert_allclose(report.peak_force_time, np.asarray(t)[np.abs(Q).argmax(0)])
    np.testing.assert_allclose(report.rms_force, np.sqrt(np.mean(Q**2, 0)), rtol=1e-2)
    q = np.asarray(analysis.leg_lengths)
    np.testing.assert_allclose(report.stroke_used, (q.max(0) - q.min(0)) / 4.5)
    assert report.within_stroke
    assert "peak |Q| [N]" in str(report)


def test_blocked_kernel_pads_and_cuts_back(paper):
    """More states than one block, not a whole number of blocks: the padded tail is cut off and
    every state equals the user's jit(vmap(actuator_forces))."""
    from gsp_jax.internal import BLOCK

    n = 2 * BLOCK + 37
    rho = gsp_jax.sample_poses(jax.random.key(3), n, jnp.asarray(gsp_jax.paper_poses()[1]))
    rho_dot = jnp.full((n, 6), 0.05) * jnp.cos(jnp.arange(n))[:, None]
    rho_ddot = -rho_dot
    analysis = gsp_jax.force_analysis(paper, rho, rho_dot, rho_ddot)
    user = jax.jit(jax.vmap(gsp_jax.actuator_forces, (None, 0, 0, 0)))(
        paper, rho, rho_dot, rho_ddot
    )
    assert analysis.forces.shape == (n, 6) and analysis.condition_number.shape == (n,)
    # Equal to rounding, amplified at the near-singular states among the samples (cond ~1e4).
    np.testing.assert_allclose(analysis.forces, user, rtol=1e-9, atol=1e-9)
    ref = jax.vmap(lambda r: gsp_jax.singularity_measures(paper, r).condition_number)(rho)
    np.testing.assert_allclose(analysis.condition_number, ref, rtol=1e-10)


def test_eager_batches_of_nearby_sizes_share_one_compiled_program(paper):
    """Batches of 1, 50, 60 and 6 x 10 states run on the program compiled for the smallest
    bucket (padded with copies of their last state, cut back): one compile for the four, and
    every state's forces those of its batch's own traced program (no padding under jit)."""
    from gsp_jax import internal

    sizes = (1, 2, 7, 97, 128, 129, 192, 193, 300, 1000, 65536, 65537)
    assert [internal.bucket_size(n) for n in sizes] == [
        *(128, 128, 128, 128, 128, 192, 192, 256, 384, 1024, 65536, 65537)
    ]
    rho = gsp_jax.sample_poses(jax.random.key(8), 60, jnp.asarray(gsp_jax.paper_poses()[1]))
    rho_dot = 0.05 * jnp.cos(jnp.arange(360.0)).reshape(60, 6)
    rho_ddot = -2 * rho_dot
    before = internal.batching.kernel._cache_size()
    eager = {
        n: gsp_jax.actuator_forces_batch(paper, rho[:n], rho_dot[:n], rho_ddot[:n])
        for n in (1, 50, 60)
    }
    grid = gsp_jax.actuator_forces_batch(
        paper, rho.reshape(6, 10, 6), rho_dot.reshape(6, 10, 6), rho_ddot.reshape(6, 10, 6)
    )
    assert internal.batching.kernel._cache_size() - before == 1
    traced = np.asarray(jax.jit(gsp_jax.actuator_forces_batch)(paper, rho, rho_dot, rho_ddot))
    atol = 1e-12 * np.abs(traced).max()
    np.testing.assert_allclose(eager[60], traced, rtol=1e-12, atol=atol)
    np.testing.assert_allclose(eager[50], traced[:50], rtol=1e-12, atol=atol)
    np.testing.assert_allclose(eager[1], traced[:1], rtol=1e-12, atol=atol)
    np.testing.assert_allclose(grid, traced.reshape(6, 10, 6), rtol=1e-12, atol=atol)


def test_sizing_report_by_blocks_equals_the_whole_arrays(paper, monkeypatch):
    """The sizing's reductions run block by block (memory); over several blocks, one of them
    short, the peaks, their times, the RMS (trapezoidal) and the drive's and a servo's figures
    equal the same formulas on the whole arrays."""
    from gsp_jax.sweeps import _sizing

    monkeypatch.setattr(_sizing, "BLOCK_ROWS", 64)
    track = gsp_jax.paper_track(5.0)
    t = np.linspace(0.0, 5.0, 301)  # 5 blocks of 64 rows sharing their ends, the last short
    analysis = gsp_jax.force_analysis(paper, *gsp_jax.sample_spline(track, jnp.asarray(t)))
    drive = gsp_jax.BallScrewDrive(0.01, 0.9, 1e-4, 5e-5, 0.5, 1.2)
    servo = gsp_jax.Servo(stall_torque=900.0, no_load_speed=10.0, gear_ratio=2.0, efficiency=0.8)
    report = gsp_jax.sizing_report(paper, t, analysis, drive=drive, servo=servo)

    def rms(x):
        return np.sqrt(np.trapezoid(x**2, t, axis=0) / (t[-1] - t[0]))

    Q, P = np.asarray(analysis.forces), np.asarray(analysis.power)
    np.testing.assert_array_equal(report.peak_force, np.abs(Q).max(0))
    np.testing.assert_array_equal(report.peak_force_time, t[np.abs(Q).argmax(0)])
    np.testing.assert_allclose(report.rms_force, rms(Q), rtol=1e-13)
    np.testing.assert_array_equal(report.peak_power_time, t[np.abs(P).argmax(0)])
    q = np.asarray(analysis.leg_lengths)
    np.testing.assert_array_equal([report.stroke_min, report.stroke_max], [q.min(0), q.max(0)])
    rates = analysis.forces, analysis.leg_velocities, analysis.leg_accelerations
    req = jax.tree_util.tree_map(np.asarray, gsp_jax.drive_requirements(drive, *rates))
    np.testing.assert_allclose(report.drive.rms_current, rms(req.current), rtol=1e-13)
    np.testing.assert_array_equal(report.drive.peak_voltage, np.abs(req.voltage).max(0))
    np.testing.assert_array_equal(report.drive.peak_electrical_power, req.electrical_power.max(0))
    use = np.asarray(gsp_jax.servo_requirements(servo, *rates).line_use)
    np.testing.assert_array_equal(report.servo.peak_line_use_time, t[use.argmax(0)])
    one = gsp_jax.sizing_report(paper, t[:1], jax.tree_util.tree_map(lambda x: x[:1], analysis))
    np.testing.assert_array_equal(one.rms_force, np.abs(Q[0]))  # a single sample: |Q| there
    # A tie of the two ends (-2 before +2, in another block): the earlier row, as np.argmax.
    x = np.zeros((300, 6))
    x[70], x[200] = -2.0, 2.0
    stats = _sizing._column_stats(t[:300], lambda rows: {"x": x[rows]})["x"]
    np.testing.assert_array_equal(stats.peak_at, np.argmax(np.abs(x), 0))
