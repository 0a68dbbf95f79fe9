"""Strict JAX settings for the whole suite: x64 on, dtype and rank promotion checked."""

import jax
import pytest

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
jax.config.update("jax_numpy_rank_promotion", "raise")


@pytest.fixture(scope="session")
def paper():
    import gsp_jax

    return gsp_jax.paper_platform()
