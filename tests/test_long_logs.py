"""Long logs in bounded memory: the dense check chunked and summarised, the CSV read block by
block, chunk results written in place, long curves decimated for drawing. Each chunked or
summarised path is checked against the whole one; the memory itself is measured in
benchmarks/forces_memory.py (never a timed or sized test)."""

import numpy as np
import pytest

import gsp_jax
from gsp_jax import internal, plotting
from gsp_jax.internal import map_chunks


@pytest.fixture(scope="module")
def track_checks(paper):
    """The paper track (near-singular between and at waypoints) checked whole, with its
    analysis, and in chunks of 7 states, flags only."""
    track = gsp_jax.paper_track(5.0)
    whole = gsp_jax.check_trajectory(paper, track, samples_per_interval=40)
    chunked = gsp_jax.check_trajectory(
        paper, track, samples_per_interval=40, keep_analysis=False, chunk_size=7
    )
    return whole, chunked


def test_chunked_summary_equals_the_whole_check(track_checks):
    whole, chunked = track_checks
    assert chunked.analysis is None and not chunked.ok
    # The dense times are computed from the knots when asked, never held: the same numbers as
    # dense_times' whole array, and the stretches begin and end on them.
    times = np.asarray(gsp_jax.dense_times(gsp_jax.paper_track(5.0), 40))
    np.testing.assert_array_equal(chunked.times, times)
    ends = {t for span in chunked.near_singular_intervals for t in span}
    assert ends <= set(times.tolist()) and len(ends) >= 4
    np.testing.assert_array_equal(chunked.times_at([0, -1, 41]), times[[0, -1, 41]])
    with pytest.raises(IndexError, match=f"the check has {len(times)} dense states"):
        chunked.times_at([len(times)])
    # Other chunk sizes, other rounding: a singular value's relative error is about cond · eps.
    cond = whole.condition_number
    assert np.all(np.abs(chunked.condition_number - cond) <= 1e-14 * cond * np.maximum(cond, 1))
    np.testing.assert_allclose(whole.condition_number, whole.analysis.condition_number, rtol=0)
    assert chunked.near_singular_intervals == whole.near_singular_intervals
    assert chunked.out_of_stroke_intervals == whole.out_of_stroke_intervals
    assert len(whole.near_singular_intervals) >= 2


def test_map_chunks_writes_every_state_once():
    """Chunks of 4 over 10 states (the last shifted back over the one before): every state's
    result from one call, in place, whatever the pytree."""
    x = np.arange(10.0)[:, None]
    calls = []

    def call(chunk):
        calls.append(chunk[:, 0].tolist())
        return {"double": 2 * chunk, "flag": chunk[:, 0] > 4}

    out = map_chunks(call, [x], chunk_size=4)
    np.testing.assert_array_equal(out["double"], 2 * x)
    np.testing.assert_array_equal(out["flag"], x[:, 0] > 4)
    assert calls == [[0, 1, 2, 3], [4, 5, 6, 7], [6, 7, 8, 9]]


def test_csv_is_read_block_by_block(tmp_path, monkeypatch):
    """Blocks of 4 rows give the same table as one block, and a bad cell after a block
    boundary is named by its line in the file."""
    t = np.arange(11) * 0.002
    rows = "\n".join(f"{a:.3f},0.01,0,2.3,0.1,0.2,{0.001 * i:.3f}" for i, a in enumerate(t))
    path = tmp_path / "log.csv"
    path.write_text("t,x,y,z,psi,theta,phi\n" + rows + "\n")
    times, poses = gsp_jax.read_trajectory_csv(path)
    monkeypatch.setattr(internal.trajectory_reading, "READ_BLOCK", 4)
    blocked_times, blocked_poses = gsp_jax.read_trajectory_csv(path)
    np.testing.assert_array_equal(blocked_times, times)
    np.testing.assert_array_equal(blocked_poses, poses)
    assert poses.shape == (11, 6) and poses[10, 5] == pytest.approx(0.01)
    lines = path.read_text().splitlines()
    lines[9] = lines[9].replace("2.3", "2.x")  # line 10 of the file, in the third block
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="row 10, column z: not a number: '2.x'"):
        gsp_jax.read_trajectory_csv(path)


def test_warnings_name_five_stretches_and_count_the_rest():
    check = gsp_jax.TrajectoryCheck(
        knots=np.linspace(0, 1, 5),
        samples_per_interval=1,
        condition_number=np.ones(5),
        analysis=None,
        near_singular_intervals=[[0.1 * i, 0.1 * i + 0.05] for i in range(8)],
        out_of_stroke_intervals=[],
    )
    (line,) = gsp_jax.TrajectoryForces(np.zeros(2), None, None, check, 20).warnings
    assert "0.4-0.45 s and 3 more stretches (checked 20 samples" in line
    assert "0.5-0.55" not in line


def test_long_curves_are_drawn_by_their_extremes():
    """A million samples are drawn as at most DRAWN_POINTS, keeping a one-sample spike, the
    ends and the extremes of each bucket; NaN is ignored, not drawn as a bucket's extreme."""
    n = 1_000_000
    x = np.linspace(0, 10, n)
    y = np.sin(x)
    y[123_457] = 50.0
    y[:2_000] = np.nan
    xs, ys = internal.envelope(x, y)
    assert len(xs) <= plotting.DRAWN_POINTS
    assert np.all(np.diff(xs) > 0) and xs[0] == x[0] and xs[-1] == x[-1]
    assert np.nanmax(ys) == 50.0 and np.nanmin(ys) == pytest.approx(-1.0, abs=1e-6)
    short = np.arange(10.0)
    assert internal.envelope(short, short)[0] is short
    # A shaded stretch inside one bucket keeps its ends, hence its width, among the drawn rows.
    from gsp_jax.plotting._style import envelope_rows

    marked = np.zeros(n, bool)
    marked[500_100:500_140] = True
    rows = envelope_rows(y, marked=marked)
    assert {500_100, 500_139} <= set(rows.tolist()) and len(rows) <= plotting.DRAWN_POINTS + 2
