"""Evaluate a one-state JAX program entry by entry, each entry a 1-D array over a block of
states: the accelerator behind ``jax.vmap`` of the library's per-state programs.

Why: XLA's CPU backend vectorises long 1-D elementwise loops well, and small-matrix code over
a leading batch axis poorly. The per-state code stays the one written for a single state (Ψ
and the rest are not written twice): it is traced to a jaxpr, and `evaluate` runs that
jaxpr with every value of shape ``S`` held as an *entry array* (``_entries``): a NumPy object
array of shape ``S`` whose entries are constants folded at trace time (``_fold``) or JAX
arrays over the block. Values used by many consumers are computed once (``_materialise``);
float64 sines and cosines come from a vectorised kernel (``_sin_cos``); what each primitive
does is in one table (``_primitives``).

The contract is ``jax.vmap``'s: same values up to the order of sums, never a different
answer (``tests/test_entrywise.py`` checks every per-state program the library ships against
the per-state program one state at a time). Derivatives are not taken through this
evaluation: callers give it a ``custom_jvp`` whose rule differentiates the vmapped program
(`gsp_jax._batching._map`).

The subset of JAX a per-state program may use to be evaluated here:

* elementwise arithmetic, comparisons, ``where``/``select_n``, casts, ``sqrt``, ``sin``,
  ``cos``, ``tan``, ``atan2``, ``exp``, ``log``, ``tanh``, ``abs``, ``sign``, integer
  powers, integer bitwise and/or/not (`PRIMITIVES`);
* static-shape structure: slicing, indexing by Python integers, reshapes, transposes,
  broadcasting, concatenation, stacking, splitting, padding, ``iota``, ``dot_general``
  (matrix products, einsum), ``reduce_sum``, ``reduce_max``/``min``/``and``/``or``;
* nested ``jit``, ``custom_jvp`` and ``custom_vjp`` functions (their primal bodies are
  evaluated; `gsp_jax._linalg`'s solve is written in this subset);
* ``fori_loop`` with static bounds (a ``scan`` without scanned inputs or stacked outputs): run as
  a loop over the entries stacked, its body evaluated entry by entry once (the singular values'
  Jacobi sweeps).

Not in it: ``while`` loops, ``scan`` over inputs, ``cond``, gathers and scatters (indexing by
traced integers), sorts, random numbers, LAPACK calls. A program that uses any of them is
reported by `unsupported` before anything is evaluated, and the batching module maps it
with ``vmap`` instead (loudly, where the entrywise evaluation was asked for by name).

Tested against JAX `TESTED_JAX` (primitive names and parameters are JAX internals; the
equivalence tests are what would catch a change).
"""

from ._entries import batch_entries as batch_entries
from ._entries import shared_entries as shared_entries
from ._entries import stack_entries as stack_entries
from ._evaluate import evaluate as evaluate
from ._primitives import PRIMITIVES as PRIMITIVES
from ._primitives import unsupported as unsupported
from ._sin_cos import SIN_COS_LIMIT as SIN_COS_LIMIT
from ._sin_cos import sin_cos as sin_cos

#: The JAX versions the entrywise evaluation is tested against.
TESTED_JAX = ("0.10.2",)
