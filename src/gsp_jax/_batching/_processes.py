"""Batches across processes: with JAX's multi-process runtime started (``jax.distributed``,
one process per host), every batched call of the library splits its states between the
processes, each computes its own piece on its own devices, and every process gets the whole
result.

The contract is SPMD, as JAX's own: every process runs the same script and calls the library
with the same arguments, in the same order (each builds the same grid, or reads the same file).
The pieces follow `_pieces.pieces_for` (equal pieces, the last shifted back),
and the results are gathered with `jax.experimental.multihost_utils.process_allgather`
(on CPU through the gloo collectives: ``jax.config.update("jax_cpu_collectives_implementation",
"gloo")`` before ``jax.distributed.initialize``). Each state is computed by the same per-state
program as in one process, and the evaluator is chosen for the whole batch (not for a
process's piece), so the values are the single process's.

Under ``jit`` the states are not known when the call is traced and nothing is split: each
process computes the whole batch.
"""

import jax
import numpy as np
from jax.experimental import multihost_utils

from .._checks import is_concrete
from ._pieces import pieces_for


def split_between_processes(batch_shape: tuple, *trees) -> bool:
    """Whether a batch of ``batch_shape`` is split between processes: several are running
    and every argument is concrete (not traced)."""
    return jax.process_count() > 1 and bool(batch_shape) and is_concrete(*trees)


def process_rows(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows of a batch of ``n`` states that this process computes (one equal piece per
    process), and for each state the position in the gathered pieces whose result it keeps."""
    rows, kept = pieces_for(n, jax.process_count())
    return rows[jax.process_index()], kept


def gather_pieces(local, lead: int):
    """Every process's ``local`` results (a pytree whose arrays hold one piece along axis
    ``lead``), joined along that axis in process order: NumPy arrays, the same in every
    process."""

    def join(x):
        x = np.moveaxis(np.asarray(x), 0, lead)  # (count, ...) -> the pieces' axis at lead
        return x.reshape(*x.shape[:lead], -1, *x.shape[lead + 2 :])

    return jax.tree_util.tree_map(join, multihost_utils.process_allgather(local, tiled=False))
