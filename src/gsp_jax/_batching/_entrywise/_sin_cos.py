"""The sine and cosine of a float64 entry, together, by a vectorised kernel.

XLA's own float64 sine and cosine are not vectorised on CPU; this kernel is all multiply-adds,
which XLA vectorises, and is within 1 ulp of glibc's (tested).
"""

import jax.numpy as jnp
from jax import lax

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
    """sin and cos of float64 ``x`` with |x| <= `SIN_COS_LIMIT`, within 1 ulp (tested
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


def sin_cos(x):
    """(sin x, cos x) of a batched float64 entry: `_sin_cos_reduced`, unless some |x|
    in the block exceeds `SIN_COS_LIMIT` (then jnp's, for the whole block)."""
    return lax.cond(
        jnp.any(jnp.abs(x) > SIN_COS_LIMIT),
        lambda x: (jnp.sin(x), jnp.cos(x)),
        _sin_cos_reduced,
        x,
    )
