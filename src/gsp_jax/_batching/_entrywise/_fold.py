"""Constant folding on entries: the arithmetic of an entry that may be a constant known at
trace time (a NumPy scalar) or a JAX array, with the zeros and ones of the per-state program
folded away (``0 · x`` folds to 0 even where x is NaN: a NaN still reaches every output that
depends on it through other terms, which the tests check).
"""

import jax.numpy as jnp
import numpy as np
from jax import lax


def is_const(x) -> bool:
    return isinstance(x, (np.generic, int, float, bool))


def _zero(c):
    return np.zeros((), np.asarray(c).dtype)[()]


def fold_mul(a, b):
    for c, other in ((a, b), (b, a)):
        if is_const(c) and not is_const(other):
            if c == 0:
                return _zero(c)
            if c == 1:
                return other
    return a * b


def fold_add(a, b):
    if is_const(a) and a == 0:
        return b
    if is_const(b) and b == 0:
        return a
    return a + b


def fold_sub(a, b):
    if is_const(b) and b == 0:
        return a
    if is_const(a) and a == 0 and not is_const(b):
        return -b
    return a - b


def fold_div(a, b):
    return a if is_const(b) and b == 1 else a / b  # 0 / x is not folded: x may be 0 or NaN


def fold_select(which, *cases):
    if is_const(which):
        return cases[int(which)]
    if all(is_const(c) for c in cases) and all(c == cases[0] for c in cases):
        return cases[0]
    if len(cases) == 2:
        return jnp.where(which, cases[1], cases[0])
    return lax.select_n(which, *jnp.broadcast_arrays(*cases))


def lift(numpy_fn, jax_fn):
    """An entry operation: NumPy on constants (folded at trace time), JAX otherwise."""

    def op(*xs):
        return numpy_fn(*xs) if all(is_const(x) for x in xs) else jax_fn(*xs)

    return op


def fold_sum(entries):
    total = entries[0]
    for e in entries[1:]:
        total = fold_add(total, e)
    return total
