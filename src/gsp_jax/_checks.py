"""Input checks on the Python side: shapes always (they are static), values when concrete."""

import jax
import numpy as np


def is_concrete(*trees) -> bool:
    """No leaf of the pytrees is a tracer: their values can be checked now."""
    leaves = jax.tree_util.tree_leaves(trees)
    return not any(isinstance(x, jax.core.Tracer) for x in leaves)


def check_array(
    name: str,
    x,
    shape: tuple[int, ...],
    *,
    positive: bool = False,
    finite: bool = True,
    states: bool = False,
):
    """Raise ``ValueError`` naming ``name`` for a wrong shape, or (if concrete) NaN/inf/<= 0.

    A ``-1`` in ``shape`` matches any size; ``finite=False`` leaves values unchecked;
    ``states=True`` (a batch of states along all axes but the last) names the states with a
    NaN or inf rather than printing the values.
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
        if not states or values.ndim < 2:
            raise ValueError(f"{name}: contains NaN or inf: {values}")
        bad = ~np.isfinite(values).all(axis=-1)
        raise ValueError(f"{name}: NaN or inf in {describe_states(bad)}")
    if positive and np.any(values <= 0):
        raise ValueError(f"{name}: must be > 0, got {values}")


#: States named in a message; the count says how many there are in all.
NAMED_STATES = 5


def describe_states(mask: np.ndarray) -> str:
    """``"3 of 1000 states (indices 4, 17, 99)"`` for a boolean mask over a batch of any shape
    (indices are tuples for several batch dimensions)."""
    found = np.argwhere(mask)
    shown = [str(tuple(int(i) for i in x)) if mask.ndim > 1 else str(int(x[0])) for x in found]
    more = ", …" if len(shown) > NAMED_STATES else ""
    indices = ", ".join(shown[:NAMED_STATES]) + more
    return f"{len(found)} of {mask.size} states (indices {indices})"


def check_count(name: str, value) -> int:
    """``value`` as an int, or ``ValueError`` naming ``name`` unless it is an integer >= 1
    (``True``, ``2.5`` and ``0`` are not counts)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
    return int(value)
