"""Materialisation: values computed once into memory rather than re-fused into each consumer.

XLA's CPU fusion copies cheap producers into each of their consumers, so a value used by many
(an input, a sine, a square root, a quotient) would be recomputed once per consumer.
"""

import jax.numpy as jnp
from jax import lax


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
