"""Strict JAX settings for the whole suite: x64 on, dtype and rank promotion checked."""

import gc

import jax
import pytest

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
