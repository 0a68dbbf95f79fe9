"""Input checks on the Python side: shapes always (they are static), values when concrete."""

import jax
import numpy as np


def check_array(
    name: str, x, shape: tuple[int, ...], *, positive: bool = False, finite: bool = True
):
    """Raise ``ValueError`` naming ``name`` for a wrong shape, or (if concrete) NaN/inf/<= 0.

    A ``-1`` in ``shape`` matches any size; ``finite=False`` leaves values unchecked.
    """
    got = np.shape(x)
    if len(got) != len(shape) or any(s not in (-1, g) for s, g in zip(shape, got, strict=True)):
        expected = tuple("N" if s == -1 else s for s in shape)
        raise ValueError(f"{name}: expected shape {expected}, got {got}")
    if isinstance(x, jax.core.Tracer) or not finite:
        return
    values = np.asarray(x)
    if values.dtype.kind not in "biuf":
        raise ValueError(f"{name}: expected real numbers, got {values.dtype} values")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name}: contains NaN or inf: {values}")
    if positive and np.any(values <= 0):
        raise ValueError(f"{name}: must be > 0, got {values}")


def check_count(name: str, value) -> int:
    """``value`` as an int, or ``ValueError`` naming ``name`` unless it is an integer >= 1
    (``True``, ``2.5`` and ``0`` are not counts)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
    return int(value)
