"""Strict JAX settings for the whole suite: x64 on, dtype and rank promotion checked."""

import gc
import os

import jax
import pytest

# The command line caches compiled programs in the user's cache folder by default; the suite
# (in process and in the commands it starts) runs uncached, so that it neither writes there nor
# depends on what an earlier run left. tests/test_compile_cache.py turns it on in a tmp folder.
os.environ["GSP_JAX_CACHE_DIR"] = ""

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
jax.config.update("jax_numpy_rank_promotion", "raise")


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

    saved = _batching.ENTRYWISE_MIN_STATES
    jax.clear_caches()  # programs traced under the other threshold
    _batching.ENTRYWISE_MIN_STATES = 0
    yield
    _batching.ENTRYWISE_MIN_STATES = saved
    jax.clear_caches()
