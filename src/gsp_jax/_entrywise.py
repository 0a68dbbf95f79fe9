"""Evaluate a one-state JAX program entry by entry, each entry a 1-D array over the batch.

Why: XLA's CPU backend vectorises long 1-D elementwise loops well, and small-matrix code over
a leading batch axis poorly (measured on the force solve, 2-core CPU, float64, N = 1e6: 7e5
states/s vmapped; the same per-state program evaluated here 4.0e6-4.9e6/s). The per-state code stays
the one written for a single state (Ψ and the rest are not written twice): it is traced to a
jaxpr, and
:func:`evaluate` runs that jaxpr with every value of shape ``S`` held as a NumPy object array of
shape ``S`` whose entries are

* constants known at trace time (NumPy scalars): folded, so the zeros and ones of rotation
  matrices, seeds and masks cost nothing (``0 · x`` folds to 0 even where x is NaN: a NaN
  input still reaches every output that depends on it through other terms, as the tests
  check); or
* JAX arrays of shape ``(B,)`` (one value per state: the batch on the fast axis) or ``()``
  (shared by every state, e.g. the platform's parameters).

XLA's CPU fusion copies cheap producers into each of their consumers, so values used by many
(the inputs, sines and cosines, square roots and quotients) would be recomputed dozens of
times; :func:`materialise` makes XLA compute them once, and an elementwise operation asked for
twice on the same entries (the sine of one angle in R, Γ1 and Γ̇1) is traced once. The sine
and cosine of a float64 entry are computed together by a vectorised kernel of this module
(XLA's own float64 sine is not vectorised on CPU: measured 4x slower for both). Programs
with a primitive outside :data:`PRIMITIVES` (loops, gathers, scatters) are not handled:
:func:`missing` names them before anything is traced, and the caller maps them with ``vmap``.
Derivatives are not taken through this evaluation: callers give it a ``custom_jvp`` whose rule
differentiates the compact program.
"""

import operator

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.extend import core as jcore


def _is_const(x) -> bool:
    return isinstance(x, (np.generic, int, float, bool))


def _zero(c):
    return np.zeros((), np.asarray(c).dtype)[()]


def _mul(a, b):
    for c, other in ((a, b), (b, a)):
        if _is_const(c) and not _is_const(other):
            if c == 0:
                return _zero(c)
            if c == 1:
                return other
    return a * b


def _add(a, b):
    if _is_const(a) and a == 0:
        return b
    if _is_const(b) and b == 0:
        return a
    return a + b


def _sub(a, b):
    if _is_const(b) and b == 0:
        return a
    if _is_const(a) and a == 0 and not _is_const(b):
        return -b
    return a - b


def _div(a, b):
    return a if _is_const(b) and b == 1 else a / b  # 0 / x is not folded: x may be 0 or NaN


def _select(which, *cases):
    if _is_const(which):
        return cases[int(which)]
    if all(_is_const(c) for c in cases) and all(c == cases[0] for c in cases):
        return cases[0]
    if len(cases) == 2:
        return jnp.where(which, cases[1], cases[0])
    return lax.select_n(which, *jnp.broadcast_arrays(*cases))


def _lift(numpy_fn, jax_fn):
    """An entry operation: NumPy on constants (folded at trace time), JAX otherwise."""

    def op(*xs):
        return numpy_fn(*xs) if all(_is_const(x) for x in xs) else jax_fn(*xs)

    return op


_ELEMENTWISE = {
    "neg": _lift(np.negative, jnp.negative),
    "sin": _lift(np.sin, jnp.sin),
    "cos": _lift(np.cos, jnp.cos),
    "tan": _lift(np.tan, jnp.tan),
    "atan2": _lift(np.arctan2, jnp.arctan2),
    "sqrt": _lift(np.sqrt, jnp.sqrt),
    "rsqrt": _lift(lambda x: 1 / np.sqrt(x), lax.rsqrt),
    "abs": _lift(np.abs, jnp.abs),
    "sign": _lift(np.sign, jnp.sign),
    "exp": _lift(np.exp, jnp.exp),
    "log": _lift(np.log, jnp.log),
    "tanh": _lift(np.tanh, jnp.tanh),
    "square": _lift(np.square, jnp.square),
    "not": _lift(np.invert, jnp.invert),  # bitwise, as lax.not_ (logical on booleans)
    "is_finite": _lift(np.isfinite, jnp.isfinite),
    "add": _lift(operator.add, _add),
    "add_any": _lift(operator.add, _add),
    "sub": _lift(operator.sub, _sub),
    "mul": _lift(operator.mul, _mul),
    "div": _lift(operator.truediv, _div),
    "pow": _lift(np.power, jnp.power),
    "max": _lift(np.maximum, jnp.maximum),
    "min": _lift(np.minimum, jnp.minimum),
    "lt": _lift(np.less, jnp.less),
    "le": _lift(np.less_equal, jnp.less_equal),
    "gt": _lift(np.greater, jnp.greater),
    "ge": _lift(np.greater_equal, jnp.greater_equal),
    "eq": _lift(np.equal, jnp.equal),
    "ne": _lift(np.not_equal, jnp.not_equal),
    "and": _lift(np.bitwise_and, jnp.bitwise_and),
    "or": _lift(np.bitwise_or, jnp.bitwise_or),
    "select_n": _select,
}


def _integer_pow(y: int):
    return _lift(lambda a: a**y, lambda a: lax.integer_pow(a, y))


def _entries(fn, *arrays):
    out = np.frompyfunc(fn, len(arrays), 1)(*arrays)
    return out if isinstance(out, np.ndarray) else _scalar(out)


def _scalar(entry):
    out = np.empty((), object)
    out[()] = entry
    return out


def _sum(entries):
    total = entries[0]
    for e in entries[1:]:
        total = _add(total, e)
    return total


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
            _sum([_mul(lhs[b, i, t], rhs[b, t, j]) for t in range(k)]) if k else np.float64(0)
        )
    return out.reshape((*batch, *free_l, *free_r))


def _reduce_sum(x, *, axes, **_):
    x = np.moveaxis(x, list(axes), list(range(x.ndim - len(axes), x.ndim)))
    kept = x.shape[: x.ndim - len(axes)]
    x = x.reshape(*kept, -1)
    out = np.empty(kept, object)
    for idx in np.ndindex(kept):
        out[idx] = _sum(list(x[idx]))
    return out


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


def _iota(*, dtype, shape, dimension, **_):
    along = np.arange(shape[dimension]).reshape(
        [-1 if d == dimension else 1 for d in range(len(shape))]
    )
    return _constant(np.broadcast_to(along, shape).astype(dtype))


_STRUCTURAL = {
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
    "reduce_sum": _reduce_sum,
    "concatenate": lambda *xs, dimension: np.concatenate(xs, axis=dimension),
    "stack": lambda *xs, axis: np.stack(xs, axis=axis),
    "pad": _pad,
}

_CALLS = {
    "jit": "jaxpr",
    "pjit": "jaxpr",
    "custom_jvp_call": "call_jaxpr",
    "custom_vjp_call": "call_jaxpr",
}

#: Primitives that :func:`evaluate` handles.
PRIMITIVES = frozenset(
    [
        *_ELEMENTWISE,
        *_STRUCTURAL,
        *_CALLS,
        "integer_pow",
        "convert_element_type",
        "iota",
        "split",
        "unstack",
    ]
)

#: Primitives whose results are materialised (see the module docstring).
MATERIALISED = frozenset(["sin", "cos", "sqrt", "div"])


def missing(jaxpr: jcore.Jaxpr) -> set[str]:
    """The primitives of ``jaxpr`` (and of the calls inside it) not in :data:`PRIMITIVES`;
    empty where :func:`evaluate` can run it."""
    out = set()
    for eqn in jaxpr.eqns:
        name = eqn.primitive.name
        if name not in PRIMITIVES:
            out.add(name)
        elif name in _CALLS:
            out |= missing(eqn.params[_CALLS[name]].jaxpr)
    return out


def _split(x, shape) -> np.ndarray:
    """An object array of ``shape`` holding ``x[idx]`` at each index ``idx``."""
    out = np.empty(shape, object)
    for idx in np.ndindex(shape):
        out[idx] = x[idx]
    return out


def _constant(value) -> np.ndarray:
    value = np.asarray(value)
    return _split(value, value.shape)  # NumPy scalars of the array's dtype


def shared(x) -> np.ndarray:
    """Entries of a value shared by the whole batch: constants if concrete, else 0-d arrays."""
    return _split(x, x.shape) if isinstance(x, jax.core.Tracer) else _constant(x)


def batched(xs: list[jax.Array]) -> list[np.ndarray]:
    """Entries of batched values, each held as ``(B, *shape)``: ``(B,)`` arrays, the columns
    ``x[:, *idx]``, materialised together (read once with a stride, then by each consumer
    contiguously: measured faster than a transpose of each block, 2-core CPU)."""
    columns = materialise([x[(slice(None), *idx)] for x in xs for idx in np.ndindex(x.shape[1:])])
    columns = iter(columns)
    out = []
    for x in xs:
        entries = np.empty(x.shape[1:], object)
        for idx in np.ndindex(x.shape[1:]):
            entries[idx] = next(columns)
        out.append(entries)
    return out


def gather(entries: np.ndarray, size: int, dtype) -> jax.Array:
    """The inverse of :func:`batched`: ``(size, *shape)`` from entries of any kind."""
    flat = [jnp.broadcast_to(jnp.asarray(e, dtype), (size,)) for e in entries.reshape(-1)]
    return jnp.stack(flat, axis=-1).reshape(size, *entries.shape)


def materialise(values: list) -> list:
    """The same arrays, computed once into memory rather than re-fused into each consumer.

    They pass through a ``while_loop`` whose trip count (one) XLA cannot know at compile time,
    so it can neither fold the loop away nor fuse across it (``lax.optimization_barrier`` is
    dropped by the CPU pipeline before fusion). The loop rewrites one entry of each value in
    place, with itself plus a zero known only at run time, so it costs O(1) per value.
    """
    if not values:
        return values
    probe = values[0].reshape(-1)[0]
    unknown = (probe != probe).astype(jnp.int32)  # 0, but only at run time
    zero = unknown.astype(values[0].dtype) * 0

    def touch(v):
        at = (unknown,) * v.ndim
        one = lax.dynamic_slice(v, at, (1,) * v.ndim)
        return lax.dynamic_update_slice(v, one + zero.astype(v.dtype), at)

    def body(carry):
        trip, vals = carry
        return trip + 1, [touch(v) for v in vals]

    _, values = lax.while_loop(lambda c: c[0] < 1 + unknown, body, (jnp.int32(0), list(values)))
    return values


def _conform(x: np.ndarray, aval) -> np.ndarray:
    """Entries cast to the jaxpr variable's dtype (folding must not change types)."""
    dtype = aval.dtype

    def cast(e):
        if _is_const(e):
            return np.asarray(e, dtype)[()]
        return e if e.dtype == dtype else e.astype(dtype)

    return _entries(cast, x) if x.size else x


def _memoised(name: str, fn, memo: dict, pending: list):
    """``fn`` on entries, computed once per distinct input (the same sine of the same angle is
    asked for by the rotation, Γ1 and its derivative). Results to materialise (``name`` in
    :data:`MATERIALISED`, batched) are listed in ``pending`` by their memo keys, for
    :func:`_materialise_pending`. The sine and cosine of one batched float64 entry are computed
    together by :func:`_sin_cos`."""

    def op(*xs):
        if all(_is_const(x) for x in xs):
            return fn(*xs)
        if name in ("sin", "cos") and jnp.ndim(xs[0]) > 0 and xs[0].dtype == jnp.float64:
            key = ("sin_cos", id(xs[0]))
            if key not in memo:
                memo[key] = (list(_sin_cos(xs[0])), xs)
                pending.append(key)
            return memo[key][0][name == "cos"]
        key = (name, *map(id, xs))
        if key not in memo:
            out = fn(*xs)
            memo[key] = ([out], xs)  # the inputs are kept alive so that their ids stay unique
            if name in MATERIALISED and not _is_const(out) and jnp.ndim(out) > 0:
                pending.append(key)
        return memo[key][0][0]

    return op


def _materialise_pending(out: np.ndarray, pending: list, memo: dict) -> np.ndarray:
    """The results listed in ``pending`` (by one equation over all its entries) materialised
    together, in one loop rather than one per entry; ``out`` with them in place."""
    if not pending:
        return out
    raw = [v for key in pending for v in memo[key][0]]
    done = dict(zip(map(id, raw), materialise(raw), strict=True))
    for key in pending:
        values, xs = memo[key]
        memo[key] = ([done[id(v)] for v in values], xs)
    return _entries(lambda e: done.get(id(e), e), out)


# Reduction by π/2 and kernels on [-π/4, π/4], after fdlibm (e_rem_pio2.c, k_sin.c, k_cos.c):
# π/2 in three 33-bit parts (each with its tail), so fn · part is exact for |fn| < 2**20.
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2 = (
    (1.57079632673412561417e00, 6.07710050650619224932e-11),
    (6.07710050630396597660e-11, 2.02226624879595063154e-21),
    (2.02226624871116645580e-21, 8.47842766036889956997e-32),
)
_SIN = (
    -1.66666666666666324348e-01,
    8.33333333332248946124e-03,
    -1.98412698298579493134e-04,
    2.75573137070700676789e-06,
    -2.50507602534068634195e-08,
    1.58969099521155010221e-10,
)
_COS = (
    4.16666666666666019037e-02,
    -1.38888888888741095749e-03,
    2.48015872894767294178e-05,
    -2.75573143513906633035e-07,
    2.08757232129817482790e-09,
    -1.13596475577881948265e-11,
)
#: Largest |x| the fast sine and cosine reduce (fn < 2**20); beyond it a block uses jnp's.
SIN_COS_LIMIT = 1e6


def _sin_cos_reduced(x):
    """sin and cos of float64 ``x`` with |x| <= :data:`SIN_COS_LIMIT`, within 1 ulp (tested
    against NumPy): one reduction by π/2 and two polynomials, all multiply-adds that XLA
    vectorises (its own float64 sine and cosine are several times slower on this CPU)."""
    fn = jnp.round(x * _INV_PIO2)
    r = x
    for part, tail in _PIO2:  # x - fn π/2 as y0 + y1, good to about 150 bits
        t = r
        w = fn * part
        r = t - w
        w = fn * tail - ((t - r) - w)
    y0 = r - w
    y1 = (r - y0) - w
    z = y0 * y0
    zz = z * z
    rs = _SIN[1] + z * (_SIN[2] + z * _SIN[3]) + z * zz * (_SIN[4] + z * _SIN[5])
    v = z * y0
    s = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * _SIN[0])
    rc = z * (_COS[0] + z * (_COS[1] + z * _COS[2])) + zz * zz * (
        _COS[3] + z * (_COS[4] + z * _COS[5])
    )
    half_z = 0.5 * z
    w = 1.0 - half_z
    c = w + (((1.0 - w) - half_z) + (z * rc - y0 * y1))
    quadrant = fn.astype(jnp.int32) & 3  # any value where x is NaN: then s and c are NaN
    sin = lax.select_n(quadrant, s, c, -s, -c)
    cos = lax.select_n(quadrant, c, -s, -c, s)
    tiny = jnp.abs(x) < 2.0**-27  # sin x = x and cos x = 1 when rounded (keeps -0, subnormals)
    return jnp.where(tiny, x, sin), jnp.where(tiny, 1.0, cos)


def _sin_cos(x):
    """(sin x, cos x) of a batched float64 entry: :func:`_sin_cos_reduced`, unless some |x|
    in the block exceeds :data:`SIN_COS_LIMIT` (then jnp's, for the whole block)."""
    return lax.cond(
        jnp.any(jnp.abs(x) > SIN_COS_LIMIT),
        lambda x: (jnp.sin(x), jnp.cos(x)),
        _sin_cos_reduced,
        x,
    )


def evaluate(
    jaxpr: jcore.Jaxpr, consts: list, args: list[np.ndarray], memo: dict | None = None
) -> list[np.ndarray]:
    """Run ``jaxpr`` on entry arrays (see the module docstring); returns entry arrays."""
    env = {}
    memo = {} if memo is None else memo

    def read(v):
        if isinstance(v, jcore.Literal):
            return _constant(np.asarray(v.val, v.aval.dtype))
        return env[v]

    for v, x in zip(jaxpr.constvars, consts, strict=True):
        env[v] = shared(x)
    for v, x in zip(jaxpr.invars, args, strict=True):
        env[v] = x
    for eqn in jaxpr.eqns:
        name, params = eqn.primitive.name, eqn.params
        ins = [read(v) for v in eqn.invars]
        if name in _ELEMENTWISE:
            pending = []
            out = _entries(_memoised(name, _ELEMENTWISE[name], memo, pending), *ins)
            outs = [_materialise_pending(out, pending, memo)]
        elif name in _STRUCTURAL:
            outs = [_STRUCTURAL[name](*ins, **params)]
        elif name == "integer_pow":
            y = params["y"]
            outs = [_entries(_memoised(f"integer_pow{y}", _integer_pow(y), memo, []), ins[0])]
        elif name == "convert_element_type":
            outs = [ins[0]]  # cast by _conform
        elif name == "iota":
            outs = [_iota(**params)]
        elif name == "unstack":
            x = np.moveaxis(ins[0], params["axis"], 0)
            outs = [x[i : i + 1].reshape(x.shape[1:]) for i in range(x.shape[0])]
        elif name == "split":
            outs = np.split(ins[0], np.cumsum(params["sizes"])[:-1], axis=params["axis"])
        elif name in _CALLS:
            closed = params[_CALLS[name]]
            outs = evaluate(closed.jaxpr, closed.consts, ins, memo)
        else:
            raise NotImplementedError(f"entrywise evaluation of {name}")
        for v, out in zip(eqn.outvars, outs, strict=True):
            out = _conform(out.reshape(v.aval.shape), v.aval)
            env[v] = out
    return [read(v) for v in jaxpr.outvars]
