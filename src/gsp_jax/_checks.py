"""Input checks on the Python side: shapes always (they are static), values when concrete."""

import jax
import numpy as np


def check_array(name: str, x, shape: tuple[int, ...], *, positive: bool = False):
    """Raise ``ValueError`` naming ``name`` for a wrong shape, or (if concrete) NaN/inf/<= 0."""
    got = np.shape(x)
    if got != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {got}")
    if isinstance(x, jax.core.Tracer):
        return
    values = np.asarray(x)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name}: contains NaN or inf: {values}")
    if positive and np.any(values <= 0):
        raise ValueError(f"{name}: must be > 0, got {values}")
