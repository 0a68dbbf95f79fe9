"""The command line's persistent compilation cache: where it goes, how it is turned off, and
that a second run reads what the first wrote and prints the same."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import gsp_jax
from gsp_jax._compile_cache import CACHE_ENV, cache_dir, default_cache_dir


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
