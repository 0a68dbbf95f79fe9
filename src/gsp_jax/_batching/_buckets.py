"""Bucketed batch sizes: eager batches of nearby sizes padded to one size, so that they share one
compiled program."""

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ._pieces import piece_rows


def flat(x, batch_shape) -> jax.Array:
    """``x`` broadcast to ``(*batch_shape, k)`` and flattened to ``(N, k)``."""
    return jnp.broadcast_to(x, (*batch_shape, x.shape[-1])).reshape(-1, x.shape[-1])


def unflat(x, lead: int, batch_shape: tuple):
    """``x`` with its flat state axis ``lead`` given the batch's shape (NumPy or JAX)."""
    return x.reshape(*x.shape[:lead], *batch_shape, *x.shape[lead + 1 :])


#: Eager batches of at most this many states run on the program compiled for their
#: `bucket_size`, padded with copies of their last state and cut back: batches of nearby
#: sizes (logs of different lengths, a command run again on a longer file) then share one
#: compiled program instead of compiling one each (seconds), for at most half as many states
#: again computed. Above it, computing a batch costs more than compiling its program.
SHARED_SIZE_MAX_STATES = 65536

#: The least bucket: every eager batch of at most this many states runs on one program.
#: Computing that many states costs far less than compiling a program (a few states at a
#: time, as a calibration or an interactive session asks for them, would otherwise compile
#: one program per count).
SMALLEST_BUCKET = 128


def bucket_size(n: int, smallest: int = SMALLEST_BUCKET) -> int:
    """The size whose program an eager batch of ``n`` states runs on: ``smallest`` up to it,
    above it the least ``2^k`` or ``3 · 2^k`` holding ``n`` (so at most 1.5 ``n``), and
    ``n`` itself above `SHARED_SIZE_MAX_STATES`."""
    if n > SHARED_SIZE_MAX_STATES:
        return n
    if n <= smallest:
        return smallest
    power = 1 << (n - 1).bit_length()  # the least power of two >= n
    return 3 * power // 4 if n <= 3 * power // 4 else power


@partial(jax.jit, static_argnames=("batch_shape", "size"))
def padded(states, *, batch_shape, size):
    """The states flattened and completed to ``size`` with copies of the last (`piece_rows`,
    one piece)."""
    n = int(np.prod(batch_shape, dtype=int))
    rows = piece_rows(n, 1, size)
    return tuple(flat(x, batch_shape)[rows] for x in states)


@partial(jax.jit, static_argnames=("lead", "batch_shape"))
def cut(out, *, lead, batch_shape):
    """`padded`'s results cut back to the batch's states, with its shape."""
    n = int(np.prod(batch_shape, dtype=int))

    def cut(x):
        return unflat(jax.lax.slice_in_dim(x, 0, n, axis=lead), lead, batch_shape)

    return jax.tree_util.tree_map(cut, out)
