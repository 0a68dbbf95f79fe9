"""The primitive table: what each JAX primitive of the supported subset does to entry arrays.

Elementwise primitives act entry by entry (folded where every input is a constant);
structural ones (slices, reshapes, dot products, reductions, concatenation, padding) rearrange
entries and build sums of products; calls (``jit``, ``custom_jvp_call``, ...) are evaluated
inline. Anything else is `unsupported`.
"""

import functools
import operator

import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.extend import core as jcore

from ._entries import constant_entries
from ._fold import fold_add, fold_div, fold_mul, fold_select, fold_sub, fold_sum, lift

ELEMENTWISE = {
    "neg": lift(np.negative, jnp.negative),
    "sin": lift(np.sin, jnp.sin),
    "cos": lift(np.cos, jnp.cos),
    "tan": lift(np.tan, jnp.tan),
    "atan2": lift(np.arctan2, jnp.arctan2),
    "sqrt": lift(np.sqrt, jnp.sqrt),
    "rsqrt": lift(lambda x: 1 / np.sqrt(x), lax.rsqrt),
    "abs": lift(np.abs, jnp.abs),
    "sign": lift(np.sign, jnp.sign),
    "exp": lift(np.exp, jnp.exp),
    "log": lift(np.log, jnp.log),
    "tanh": lift(np.tanh, jnp.tanh),
    "square": lift(np.square, jnp.square),
    "not": lift(np.invert, jnp.invert),  # bitwise, as lax.not_ (logical on booleans)
    "is_finite": lift(np.isfinite, jnp.isfinite),
    "add": lift(operator.add, fold_add),
    "add_any": lift(operator.add, fold_add),
    "sub": lift(operator.sub, fold_sub),
    "mul": lift(operator.mul, fold_mul),
    "div": lift(operator.truediv, fold_div),
    "pow": lift(np.power, jnp.power),
    "max": lift(np.maximum, jnp.maximum),
    "min": lift(np.minimum, jnp.minimum),
    "lt": lift(np.less, jnp.less),
    "le": lift(np.less_equal, jnp.less_equal),
    "gt": lift(np.greater, jnp.greater),
    "ge": lift(np.greater_equal, jnp.greater_equal),
    "eq": lift(np.equal, jnp.equal),
    "ne": lift(np.not_equal, jnp.not_equal),
    "and": lift(np.bitwise_and, jnp.bitwise_and),
    "or": lift(np.bitwise_or, jnp.bitwise_or),
    "select_n": fold_select,
}


def integer_pow(y: int):
    return lift(lambda a: a**y, lambda a: lax.integer_pow(a, y))


def _dot_general(lhs, rhs, *, dimension_numbers, **_):
    (lhs_contract, rhs_contract), (lhs_batch, rhs_batch) = dimension_numbers
    lhs_free = [d for d in range(lhs.ndim) if d not in (*lhs_contract, *lhs_batch)]
    rhs_free = [d for d in range(rhs.ndim) if d not in (*rhs_contract, *rhs_batch)]
    lhs = lhs.transpose([*lhs_batch, *lhs_free, *lhs_contract])
    rhs = rhs.transpose([*rhs_batch, *rhs_contract, *rhs_free])
    nb, nl = len(lhs_batch), len(lhs_free)
    batch, free_l, free_r = (
        lhs.shape[:nb],
        lhs.shape[nb : nb + nl],
        rhs.shape[nb + len(rhs_contract) :],
    )
    k = int(np.prod(lhs.shape[nb + nl :], dtype=int))
    lhs = lhs.reshape(-1, int(np.prod(free_l, dtype=int)), k)
    rhs = rhs.reshape(lhs.shape[0], k, -1)
    out = np.empty((lhs.shape[0], lhs.shape[1], rhs.shape[2]), object)
    for idx in np.ndindex(out.shape):
        b, i, j = idx
        out[idx] = (
            fold_sum([fold_mul(lhs[b, i, t], rhs[b, t, j]) for t in range(k)])
            if k
            else np.float64(0)
        )
    return out.reshape((*batch, *free_l, *free_r))


def _reduction(combine):
    """A reduction over ``axes`` whose entries are ``combine`` of the reduced entries' list."""

    def reduce(x, *, axes, **_):
        x = np.moveaxis(x, list(axes), list(range(x.ndim - len(axes), x.ndim)))
        kept = x.shape[: x.ndim - len(axes)]
        x = x.reshape(*kept, -1)
        out = np.empty(kept, object)
        for idx in np.ndindex(kept):
            out[idx] = combine(list(x[idx]))
        return out

    return reduce


def _pairwise(op):
    return lambda entries: functools.reduce(op, entries)


def _broadcast_in_dim(x, *, shape, broadcast_dimensions, **_):
    expanded = [1] * len(shape)
    for axis, d in enumerate(broadcast_dimensions):
        expanded[d] = x.shape[axis]
    return np.broadcast_to(x.reshape(expanded), shape)


def _slice(x, *, start_indices, limit_indices, strides):
    strides = strides or (1,) * x.ndim
    return x[tuple(slice(*s) for s in zip(start_indices, limit_indices, strides, strict=True))]


def _pad(x, value, *, padding_config):
    fill = value[()]
    for axis, (low, high, interior) in enumerate(padding_config):
        n = x.shape[axis]
        shape = list(x.shape)
        shape[axis] = max(n + (n - 1) * interior, 0) + max(low, 0) + max(high, 0)
        out = np.empty(shape, object)
        out.fill(fill)
        index = [slice(None)] * x.ndim
        index[axis] = slice(max(low, 0), max(low, 0) + n + (n - 1) * interior, interior + 1)
        out[tuple(index)] = x
        index[axis] = slice(-min(low, 0), shape[axis] + min(high, 0))
        x = out[tuple(index)]
    return x


def iota(*, dtype, shape, dimension, **_):
    along = np.arange(shape[dimension]).reshape(
        [-1 if d == dimension else 1 for d in range(len(shape))]
    )
    return constant_entries(np.broadcast_to(along, shape).astype(dtype))


STRUCTURAL = {
    "slice": _slice,
    "squeeze": lambda x, *, dimensions: x.reshape(
        [n for d, n in enumerate(x.shape) if d not in dimensions]
    ),
    "reshape": lambda x, *, new_sizes, **_: x.reshape(new_sizes),
    "transpose": lambda x, *, permutation: x.transpose(permutation),
    "broadcast_in_dim": _broadcast_in_dim,
    "rev": lambda x, *, dimensions: np.flip(x, dimensions),
    "copy": lambda x: x,
    "copy_p": lambda x: x,
    "dot_general": _dot_general,
    "reduce_sum": _reduction(fold_sum),
    "reduce_max": _reduction(_pairwise(ELEMENTWISE["max"])),
    "reduce_min": _reduction(_pairwise(ELEMENTWISE["min"])),
    "reduce_and": _reduction(_pairwise(ELEMENTWISE["and"])),
    "reduce_or": _reduction(_pairwise(ELEMENTWISE["or"])),
    "concatenate": lambda *xs, dimension: np.concatenate(xs, axis=dimension),
    "stack": lambda *xs, axis: np.stack(xs, axis=axis),
    "pad": _pad,
}


CALLS = {
    "jit": "jaxpr",
    "pjit": "jaxpr",
    "custom_jvp_call": "call_jaxpr",
    "custom_vjp_call": "call_jaxpr",
}


#: Primitives that `evaluate` handles.
PRIMITIVES = frozenset(
    [
        *ELEMENTWISE,
        *STRUCTURAL,
        *CALLS,
        "integer_pow",
        "convert_element_type",
        "iota",
        "split",
        "unstack",
        "scan",  # without scanned inputs or stacked outputs: see unsupported
    ]
)


#: Primitives whose results are materialised (see the module docstring).
MATERIALISED = frozenset(["sin", "cos", "sqrt", "div"])


def unsupported(jaxpr: jcore.Jaxpr) -> set[str]:
    """The primitives of ``jaxpr`` (and of the calls inside it) not in `PRIMITIVES`;
    empty where `evaluate` can run it."""
    out = set()
    for eqn in jaxpr.eqns:
        name = eqn.primitive.name
        if name == "scan":
            carried = eqn.params["num_carry"]
            scanned = len(eqn.invars) - eqn.params["num_consts"] - carried
            if scanned or len(eqn.outvars) != carried:
                out.add("scan (with scanned inputs or stacked outputs)")
            out |= unsupported(eqn.params["jaxpr"].jaxpr)
        elif name not in PRIMITIVES:
            out.add(name)
        elif name in CALLS:
            out |= unsupported(eqn.params[CALLS[name]].jaxpr)
    return out
