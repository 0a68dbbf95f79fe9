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
# module after jax.clear_caches() read back what another compiled, and nothing depends on an
# earlier run or touches the user's cache folder. tests/test_compile_cache.py points the
# command line at folders of its own.
if "GSP_JAX_TEST_CACHE" not in os.environ:
    os.environ["GSP_JAX_TEST_CACHE"] = tempfile.mkdtemp(prefix="gsp_jax-test-cache-")
    _OWNS_CACHE = True
else:
    _OWNS_CACHE = False
os.environ["GSP_JAX_CACHE_DIR"] = os.environ["GSP_JAX_TEST_CACHE"]
jax.config.update("jax_compilation_cache_dir", os.environ["GSP_JAX_TEST_CACHE"])
# Every program, however quick to compile: the eager op-by-op ones (about 11,000 compiles in
# a run, a fifth of its compile time) are otherwise compiled again after each module's clear.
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


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Free each module's compiled programs when it ends. Every live XLA CPU executable holds
    a few memory maps of its own, and the suite compiles thousands: in one process they
    reached Linux's limit of 65,530 maps (``vm.max_map_count``), where XLA's compiler
    segfaulted; clearing after a module brought one module's 4,304 maps back to 684."""
    yield
    jax.clear_caches()
    gc.collect()


@pytest.fixture(scope="module")
def entrywise_always():
    """``backend="auto"`` evaluates entrywise at every batch size in the module using it, so
    that the entrywise route is tested on small batches (cheap to compile), which it otherwise
    leaves to vmap."""
    from gsp_jax import _batching

    saved = _batching.ENTRYWISE_MIN_STATES, _batching.HEAVY_ENTRYWISE_MIN_STATES
    jax.clear_caches()  # programs traced under the other thresholds
    _batching.ENTRYWISE_MIN_STATES = _batching.HEAVY_ENTRYWISE_MIN_STATES = 0
    yield
    _batching.ENTRYWISE_MIN_STATES, _batching.HEAVY_ENTRYWISE_MIN_STATES = saved
    jax.clear_caches()
