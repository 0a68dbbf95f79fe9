"""The interpreter: a one-state jaxpr run on entry arrays, elementwise results traced once per
distinct input and materialised where they are reused.
"""

import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.extend import core as jcore

from ._entries import constant_entries, map_entries, shared_entries, split_entries
from ._fold import is_const
from ._materialise import materialise
from ._primitives import CALLS, ELEMENTWISE, MATERIALISED, STRUCTURAL, integer_pow, iota
from ._sin_cos import sin_cos


def _conform(x: np.ndarray, aval) -> np.ndarray:
    """Entries cast to the jaxpr variable's dtype (folding must not change types)."""
    dtype = aval.dtype

    def cast(e):
        if is_const(e):
            return np.asarray(e, dtype)[()]
        return e if e.dtype == dtype else e.astype(dtype)

    return map_entries(cast, x) if x.size else x


def _memoised(name: str, fn, memo: dict, pending: list):
    """``fn`` on entries, computed once per distinct input (the same sine of the same angle is
    asked for by the rotation, Γ1 and its derivative). Results to materialise (``name`` in
    `MATERIALISED`, batched) are listed in ``pending`` by their memo keys, for
    `_materialise_pending`. The sine and cosine of one batched float64 entry are
    computed together by `sin_cos`."""

    def op(*xs):
        if all(is_const(x) for x in xs):
            return fn(*xs)
        if name in ("sin", "cos") and jnp.ndim(xs[0]) > 0 and xs[0].dtype == jnp.float64:
            key = ("sin_cos", id(xs[0]))
            if key not in memo:
                memo[key] = (list(sin_cos(xs[0])), xs)
                pending.append(key)
            return memo[key][0][name == "cos"]
        key = (name, *map(id, xs))
        if key not in memo:
            out = fn(*xs)
            memo[key] = ([out], xs)  # the inputs are kept alive so that their ids stay unique
            if name in MATERIALISED and not is_const(out) and jnp.ndim(out) > 0:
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
    return map_entries(lambda e: done.get(id(e), e), out)


def evaluate(
    jaxpr: jcore.Jaxpr,
    consts: list,
    args: list[np.ndarray],
    memo: dict | None = None,
    *,
    materialised: bool = True,
) -> list[np.ndarray]:
    """Run ``jaxpr`` on entry arrays (see the module docstring); returns entry arrays."""
    env = {}
    memo = {} if memo is None else memo

    def read(v):
        if isinstance(v, jcore.Literal):
            return constant_entries(np.asarray(v.val, v.aval.dtype))
        return env[v]

    for v, x in zip(jaxpr.constvars, consts, strict=True):
        env[v] = shared_entries(x)
    for v, x in zip(jaxpr.invars, args, strict=True):
        env[v] = x
    for eqn in jaxpr.eqns:
        name, params = eqn.primitive.name, eqn.params
        ins = [read(v) for v in eqn.invars]
        if name in ELEMENTWISE:
            pending = []
            out = map_entries(_memoised(name, ELEMENTWISE[name], memo, pending), *ins)
            outs = [_materialise_pending(out, pending, memo) if materialised else out]
        elif name in STRUCTURAL:
            outs = [STRUCTURAL[name](*ins, **params)]
        elif name == "integer_pow":
            y = params["y"]
            outs = [map_entries(_memoised(f"integer_pow{y}", integer_pow(y), memo, []), ins[0])]
        elif name == "convert_element_type":
            outs = [ins[0]]  # cast by _conform
        elif name == "iota":
            outs = [iota(**params)]
        elif name == "unstack":
            x = np.moveaxis(ins[0], params["axis"], 0)
            outs = [x[i : i + 1].reshape(x.shape[1:]) for i in range(x.shape[0])]
        elif name == "split":
            outs = np.split(ins[0], np.cumsum(params["sizes"])[:-1], axis=params["axis"])
        elif name in CALLS:
            closed = params[CALLS[name]]
            outs = evaluate(closed.jaxpr, closed.consts, ins, memo, materialised=materialised)
        elif name == "scan":
            outs = _loop(params, ins)
        else:
            raise NotImplementedError(f"entrywise evaluation of {name}")
        for v, out in zip(eqn.outvars, outs, strict=True):
            out = _conform(out.reshape(v.aval.shape), v.aval)
            env[v] = out
    return [read(v) for v in jaxpr.outvars]


def _block_size(values: list[np.ndarray]) -> tuple[int, ...]:
    """``(B,)`` if any entry is batched over a block of B states, else ``()``."""
    for x in values:
        for e in x.reshape(-1):
            if not is_const(e) and jnp.ndim(e) == 1:
                return (e.shape[0],)
    return ()


def _loop(params: dict, ins: list[np.ndarray]) -> list[np.ndarray]:
    """A ``scan`` without scanned inputs or stacked outputs (``fori_loop`` with static bounds)
    as a loop whose carry is the entries stacked, ``(*shape, B)``, and whose body evaluates the
    scan's body entry by entry: the body is traced once, not unrolled ``length`` times. Every
    carried entry is an array (constants cannot be folded across iterations). Nothing in the
    body is materialised: XLA fuses a loop body only within itself, and measured on the
    library's Jacobi sweeps, barriers there cost compile time and run time alike."""
    closed = params["jaxpr"]
    consts, carry = ins[: params["num_consts"]], ins[params["num_consts"] :]
    size = _block_size(ins)
    avals = [v.aval for v in closed.jaxpr.outvars]

    def pack(values):
        return [
            jnp.stack(
                [jnp.broadcast_to(jnp.asarray(e, a.dtype), size) for e in x.reshape(-1)], axis=0
            ).reshape(*a.shape, *size)
            for x, a in zip(values, avals, strict=True)
        ]

    def unpack(arrays):
        return [split_entries(x, x.shape[: x.ndim - len(size)]) for x in arrays]

    def body(_, arrays):
        return pack(
            evaluate(closed.jaxpr, closed.consts, [*consts, *unpack(arrays)], materialised=False)
        )

    return unpack(lax.fori_loop(0, params["length"], body, pack(carry)))
