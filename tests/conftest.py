"""Strict JAX settings for the whole suite: x64 on, dtype and rank promotion checked."""

import gc
import os
import shutil
import tempfile

import jax
import pytest

# One compilation cache for the whole run, new each run and removed at its end: both xdist
# workers (started after this module runs in the controller, they inherit its environment),
# every command the tests start (through the command line's own GSP_JAX_CACHE_DIR) and every
# test after a jax.clear_caches() (per module, or per test past the memory limit below) read
# back what another compiled, and nothing depends on an earlier run or touches the user's
# cache folder. tests/test_compile_cache.py points the command line at folders of its own.
if "GSP_JAX_TEST_CACHE" not in os.environ:
    os.environ["GSP_JAX_TEST_CACHE"] = tempfile.mkdtemp(prefix="gsp_jax-test-cache-")
    _OWNS_CACHE = True
else:
    _OWNS_CACHE = False
os.environ["GSP_JAX_CACHE_DIR"] = os.environ["GSP_JAX_TEST_CACHE"]
jax.config.update("jax_compilation_cache_dir", os.environ["GSP_JAX_TEST_CACHE"])
# Every program, however quick to compile: the eager op-by-op ones (about 11,000 compiles in
# a run, a fifth of its compile time) are otherwise compiled again after each clear.
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
jax.config.update("jax_numpy_rank_promotion", "raise")


def pytest_unconfigure(config):
    if _OWNS_CACHE:
        shutil.rmtree(os.environ["GSP_JAX_TEST_CACHE"], ignore_errors=True)


@pytest.fixture(scope="session")
def paper():
    import gsp_jax

    return gsp_jax.paper_platform()


#: A worker's resident memory above which each test's compiled programs are freed when it
#: ends; below it they are kept for the module's later tests and freed when the module ends.
#: GSP_JAX_TEST_MEMORY_LIMIT (bytes) moves it: higher where a process starts larger (a GPU
#: build), 0 to free after every test (which finds tests that lean on an earlier one's cache).
MEMORY_LIMIT_BYTES = float(os.environ.get("GSP_JAX_TEST_MEMORY_LIMIT", 1.5e9))


def _resident_bytes() -> int:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:  # not Linux: programs are freed at each module's end only
        return 0


def _free_compiled_programs():
    """Live XLA CPU executables hold memory and a few memory maps each: in one process they
    once reached Linux's limit of 65,530 maps (``vm.max_map_count``), where XLA's compiler
    segfaulted (freeing after a module brought one module's 4,304 maps back to 684). What they
    free glibc keeps for the process unless trimmed: a worker only grew, past 3 GB. The run's
    persistent cache (above) still serves a program freed here to the next test needing it."""
    from gsp_jax.internal import release_freed_memory

    jax.clear_caches()
    gc.collect()
    release_freed_memory()


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs_of_the_module():
    yield
    _free_compiled_programs()


@pytest.fixture(autouse=True)
def _release_compiled_programs_past_the_limit():
    yield
    if _resident_bytes() > MEMORY_LIMIT_BYTES:
        _free_compiled_programs()


@pytest.fixture(scope="module")
def entrywise_always():
    """``backend="auto"`` evaluates entrywise at every batch size in the module using it, so
    that the entrywise route is tested on small batches (cheap to compile), which it otherwise
    leaves to vmap."""
    from gsp_jax import internal

    saved = internal.batching.ENTRYWISE_MIN_STATES, internal.batching.HEAVY_ENTRYWISE_MIN_STATES
    jax.clear_caches()  # programs traced under the other thresholds
    internal.batching.ENTRYWISE_MIN_STATES = internal.batching.HEAVY_ENTRYWISE_MIN_STATES = 0
    yield
    internal.batching.ENTRYWISE_MIN_STATES, internal.batching.HEAVY_ENTRYWISE_MIN_STATES = saved
    jax.clear_caches()
