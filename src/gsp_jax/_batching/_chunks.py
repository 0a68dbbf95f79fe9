"""Chunked calls over a large batch, with a progress bar."""

import jax
import numpy as np
from tqdm import tqdm

from .._checks import check_count
from ._memory import release_freed_memory
from ._pieces import piece_starts


def map_chunks(call, arrays: list, *, chunk_size: int, progress: bool = False):
    """``call(*chunk)`` on chunks of ``chunk_size`` states of the leading axis of ``arrays``
    (NumPy), with a progress bar if asked; the results (a pytree of arrays whose leading axis
    is the chunk's) written into NumPy arrays over the ``n`` states, allocated once (memory:
    the results and one chunk's work).

    For batches too large for one call, or long enough to want a progress bar. Chunks follow
    `piece_rows` (the last shifted back over the one before), so every call has the same
    shape and ``call`` compiles once."""
    chunk_size = check_count("chunk_size", chunk_size)
    n = arrays[0].shape[0]
    if n == 0:
        return jax.tree_util.tree_map(np.asarray, call(*arrays))
    return map_ranges(
        lambda start, size: call(*(x[start : start + size] for x in arrays)),
        n,
        chunk_size=chunk_size,
        progress=progress,
    )


def map_ranges(call, n: int, *, chunk_size: int, progress: bool = False):
    """``call(start, size)`` on the ranges ``start .. start + size - 1`` of `map_chunks`'s chunks
    over ``n >= 1`` states, for a batch whose states ``call`` makes itself (a dense check's
    times, from the knots), so that no array over all of them is held but the results."""
    chunk_size = check_count("chunk_size", chunk_size)
    size = min(chunk_size, n)
    count = -(-n // size)
    starts = piece_starts(n, count, size)
    joined = None  # the outputs over the n states, allocated once the first chunk shows them

    def allocate(x):
        return np.empty((n, *np.shape(x)[1:]), np.asarray(x).dtype)

    for i in tqdm(range(count), disable=not progress, desc="states", unit="chunk"):
        start = int(starts[i])
        out = call(start, size)
        joined = jax.tree_util.tree_map(allocate, out) if joined is None else joined
        skip = i * size - start  # states the chunk before already gave

        def put(whole, part, start=start, skip=skip):
            whole[start + skip : start + size] = np.asarray(part)[skip:]

        jax.tree_util.tree_map(put, joined, out)
        del out
        if count > 1:
            release_freed_memory()
    return joined
