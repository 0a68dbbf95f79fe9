"""The command line's persistent compilation cache: where it goes, how it is turned off, and
that a second run reads what the first wrote and prints the same."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import gsp_jax
from gsp_jax.internal import CACHE_ENV, cache_dir, default_cache_dir


@pytest.mark.skipif(sys.platform in ("win32", "darwin"), reason="the POSIX default")
def test_where_the_cache_goes(tmp_path):
    home = {"XDG_CACHE_HOME": str(tmp_path)}
    assert default_cache_dir(home) == tmp_path / "gsp_jax"
    assert default_cache_dir({}) == Path.home() / ".cache" / "gsp_jax"
    assert cache_dir(None, False, home) == tmp_path / "gsp_jax"
    assert cache_dir(None, False, {**home, CACHE_ENV: "/x/y"}) == Path("/x/y")
    assert cache_dir("/a/b", False, {**home, CACHE_ENV: "/x/y"}) == Path("/a/b")  # flag first
    assert cache_dir(None, False, {CACHE_ENV: ""}) is None  # empty: off
    assert cache_dir("/a/b", True, home) is None  # --no-cache wins


def _workspace(tmp_path, *options, env=None):
    platform = tmp_path / "paper.json"
    if not platform.exists():
        gsp_jax.write_platform_json(platform, gsp_jax.paper_platform())
    out = tmp_path / f"map{len(list(tmp_path.glob('map*')))}.csv"
    grid = ["--x", "-0.1", "0.1", "--y", "-0.1", "0.1", "--z", "2.3", "--n", "3"]
    command = [sys.executable, "-m", "gsp_jax.cli", *options, "workspace"]
    command += ["--platform", str(platform), *grid, "-o", str(out)]
    environ = {**os.environ, **(env or {})}
    subprocess.run(command, check=True, capture_output=True, env=environ)
    return out.read_bytes()


def test_a_second_run_reads_the_cache_and_prints_the_same(tmp_path):
    folder = tmp_path / "cache"
    first = _workspace(tmp_path, "--cache-dir", str(folder))
    written = sorted(p.name for p in folder.iterdir())
    assert len(written) >= 5  # every program, however quick to compile
    assert _workspace(tmp_path, "--cache-dir", str(folder)) == first
    assert sorted(p.name for p in folder.iterdir()) == written  # all read back, none new
    # the environment variable names the folder too; --no-cache overrides it
    other = tmp_path / "env-cache"
    assert _workspace(tmp_path, "--no-cache", env={CACHE_ENV: str(other)}) == first
    assert not other.exists()


def test_a_traced_program_is_kept_and_called_without_tracing(tmp_path, monkeypatch):
    import jax.numpy as jnp
    import numpy as np

    from gsp_jax import internal

    traces = []

    def fn(tree, scale):
        traces.append(1)  # runs only while tracing
        return {"sum": tree["a"] * scale + tree["b"], "pair": (tree["a"], jnp.sin(tree["b"]))}

    args = ({"a": np.arange(3.0), "b": np.ones(3)}, 2.0)
    expected = fn(*args)
    traces.clear()
    monkeypatch.setattr(internal.compile_cache, "programs_folder", tmp_path)
    monkeypatch.setattr(internal.compile_cache, "loaded", {})  # what this process has read
    first = internal.compile_cache.cached_call("probe", fn, *args, static="v1")
    assert traces == [1] and len(list(tmp_path.glob("probe-*.bin"))) == 1
    internal.compile_cache.loaded.clear()  # as in the next run
    again = internal.compile_cache.cached_call("probe", fn, *args, static="v1")
    assert traces == [1]  # read back, not traced
    (tmp_path / "unreadable").mkdir()
    for path in tmp_path.glob("probe-*.bin"):  # in one run the program is read once
        path.rename(tmp_path / "unreadable" / path.name)
    repeated = internal.compile_cache.cached_call("probe", fn, *args, static="v1")
    assert traces == [1]
    for path in (tmp_path / "unreadable").iterdir():
        path.rename(tmp_path / path.name)
    for result in (first, again, repeated):
        np.testing.assert_array_equal(result["sum"], expected["sum"])
        np.testing.assert_array_equal(result["pair"][1], expected["pair"][1])
    # another static option, shape or dtype is another program
    internal.compile_cache.cached_call("probe", fn, *args, static="v2")
    internal.compile_cache.cached_call("probe", fn, {"a": np.arange(4.0), "b": np.ones(4)}, 2.0)
    internal.compile_cache.cached_call(
        "probe", fn, {"a": np.arange(3, dtype="f4"), "b": np.ones(3, "f4")}, 2.0
    )
    assert len(traces) == 4 and len(list(tmp_path.glob("probe-*.bin"))) == 4
    # a damaged file is traced anew and rewritten, with the same answer
    for path in tmp_path.glob("probe-*.bin"):
        path.write_bytes(b"not a program")
    internal.compile_cache.loaded.clear()
    traces.clear()
    result = internal.compile_cache.cached_call("probe", fn, *args, static="v1")
    assert traces == [1]
    np.testing.assert_array_equal(result["sum"], expected["sum"])
    internal.compile_cache.loaded.clear()
    assert internal.compile_cache.cached_call("probe", fn, *args, static="v1") and traces == [1]
    assert not list(tmp_path.glob("*.tmp"))  # written atomically, nothing left behind


def test_a_kept_kernel_serves_batches_of_nearby_sizes(tmp_path, monkeypatch):
    """The command line keeps one batch program per bucket of sizes (`bucket_size`): a log of
    20 rows and one of 24 run on one kept program, with each state's forces the same."""
    import numpy as np

    from gsp_jax import internal

    monkeypatch.setattr(internal.compile_cache, "programs_folder", tmp_path)
    monkeypatch.setattr(internal.compile_cache, "loaded", {})
    paper = gsp_jax.paper_platform()
    rng = np.random.default_rng(1)
    rho = np.array([0.3, -0.3, 2.5, -0.3, 0.4, 0.3]) + rng.uniform(-0.1, 0.1, (24, 6))
    rates = rng.normal(size=(24, 6)), rng.normal(size=(24, 6))
    short = gsp_jax.actuator_forces_batch(paper, rho[:20], rates[0][:20], rates[1][:20])
    assert len(list(tmp_path.glob("kernel-*.bin"))) == 1
    long = gsp_jax.actuator_forces_batch(paper, rho, *rates)
    assert len(list(tmp_path.glob("kernel-*.bin"))) == 1
    assert short.shape == (20, 6) and long.shape == (24, 6)
    np.testing.assert_allclose(short, long[:20], rtol=1e-12, atol=1e-9)


def test_without_the_cache_it_is_jit(monkeypatch):
    import numpy as np

    from gsp_jax import internal

    monkeypatch.setattr(internal.compile_cache, "programs_folder", None)
    assert (
        float(internal.compile_cache.cached_call("probe", lambda x: x * 2, np.float64(3.0))) == 6.0
    )


def test_only_programs_a_name_can_vouch_for_are_kept():
    from functools import partial

    from gsp_jax import internal

    row = internal.analysis_row_program("paper")  # what force_analysis maps
    assert internal.compile_cache.stable_name(row) == (
        "gsp_jax.forces._analysis.analysis_of_row([('method', 'paper'), ('parametrisation', 'zxz')])"
    )
    assert (
        internal.compile_cache.stable_name(gsp_jax.force_analysis)
        == "gsp_jax.forces._analysis.force_analysis"
    )
    scale = 2.0
    assert internal.compile_cache.stable_name(lambda x: x) is None
    assert internal.compile_cache.stable_name(lambda x: scale * x) is None  # closes over a value
    assert internal.compile_cache.stable_name(partial(internal.analysis_of_row, 1.0)) is None
    assert internal.compile_cache.stable_name(partial(internal.analysis_of_row, method=[1])) is None


def test_auto_evaluates_force_analyses_entrywise_only_where_it_pays(monkeypatch, tmp_path):
    """``backend="auto"``: a force analysis, whose entrywise program compiles seconds longer
    than its vmapped one, goes entrywise from HEAVY_ENTRYWISE_MIN_STATES states, or from
    ENTRYWISE_MIN_STATES where the command line keeps compiled programs across runs (the
    compilation is then paid once per installation); the forces from ENTRYWISE_MIN_STATES
    either way. Thresholds shrunk so that 16 states cross one and not the other."""
    import jax
    import numpy as np

    from gsp_jax import internal

    monkeypatch.setattr(internal.batching, "ENTRYWISE_MIN_STATES", 8)
    monkeypatch.setattr(internal.batching, "HEAVY_ENTRYWISE_MIN_STATES", 64)
    assert internal.entrywise_threshold() == 8
    assert internal.entrywise_threshold(compile_heavy=True) == 64
    monkeypatch.setattr(internal.compile_cache, "programs_folder", tmp_path)
    assert internal.entrywise_threshold(compile_heavy=True) == 8
    monkeypatch.setattr(internal.compile_cache, "programs_folder", None)

    evaluated = []
    evaluate = internal.entrywise.evaluate
    monkeypatch.setattr(
        internal.entrywise,
        "evaluate",
        lambda *a, **k: evaluated.append(1) or evaluate(*a, **k),
    )
    paper = gsp_jax.paper_platform()
    rng = np.random.default_rng(0)
    rho = np.array([0.3, -0.3, 2.5, -0.3, 0.4, 0.3]) + rng.uniform(-0.1, 0.1, (16, 6))
    rates = (rng.normal(size=(16, 6)), rng.normal(size=(16, 6)))
    jax.clear_caches()  # programs traced under the usual thresholds
    analysis = gsp_jax.force_analysis(paper, rho, *rates)
    assert evaluated == []  # vmapped
    forces = gsp_jax.actuator_forces_batch(paper, rho, *rates)
    assert evaluated != []  # entrywise
    np.testing.assert_allclose(forces, analysis.forces, rtol=1e-12, atol=1e-9)
    jax.clear_caches()
