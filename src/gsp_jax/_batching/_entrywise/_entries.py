"""Values as entry arrays: a value of shape ``S`` is a NumPy object array of shape ``S`` whose
entries are constants (NumPy scalars), JAX arrays ``(B,)`` (one value per state of the block) or
``()`` (shared by every state).
"""

import jax
import jax.numpy as jnp
import numpy as np

from ._materialise import materialise


def map_entries(fn, *arrays):
    out = np.frompyfunc(fn, len(arrays), 1)(*arrays)
    return out if isinstance(out, np.ndarray) else _scalar(out)


def _scalar(entry):
    out = np.empty((), object)
    out[()] = entry
    return out


def split_entries(x, shape) -> np.ndarray:
    """An object array of ``shape`` holding ``x[idx]`` at each index ``idx``."""
    out = np.empty(shape, object)
    for idx in np.ndindex(shape):
        out[idx] = x[idx]
    return out


def constant_entries(value) -> np.ndarray:
    value = np.asarray(value)
    return split_entries(value, value.shape)  # NumPy scalars of the array's dtype


def shared_entries(x) -> np.ndarray:
    """Entries of a value shared by the whole batch: constants if concrete, else 0-d arrays."""
    return split_entries(x, x.shape) if isinstance(x, jax.core.Tracer) else constant_entries(x)


def batch_entries(xs: list[jax.Array]) -> list[np.ndarray]:
    """Entries of batched values, each held as ``(B, *shape)``: ``(B,)`` arrays, the columns
    ``x[:, *idx]``, materialised together (read once with a stride, then by each consumer
    contiguously, which XLA on CPU runs faster than a transpose of each block)."""
    columns = materialise([x[(slice(None), *idx)] for x in xs for idx in np.ndindex(x.shape[1:])])
    columns = iter(columns)
    out = []
    for x in xs:
        entries = np.empty(x.shape[1:], object)
        for idx in np.ndindex(x.shape[1:]):
            entries[idx] = next(columns)
        out.append(entries)
    return out


def stack_entries(entries: np.ndarray, size: int, dtype) -> jax.Array:
    """The inverse of `batch_entries`: ``(size, *shape)`` from entries of any kind."""
    flat = [jnp.broadcast_to(jnp.asarray(e, dtype), (size,)) for e in entries.reshape(-1)]
    return jnp.stack(flat, axis=-1).reshape(size, *entries.shape)
