"""Small dense linear algebra in plain jnp: a 6x6 solve, a condition bound and singular values.

Written out here rather than taken from ``jnp.linalg`` because the batched LAPACK custom calls
of jaxlib 0.10 on CPU deadlock when two of them run at once in one program (seen here on two
cores: ``lapack_dgetrf_ffi`` and ``lapack_dgesdd_ffi`` each waiting in ``ParallelBatchMap``),
and because elementwise code over a vmapped batch is what XLA fuses and vectorises best. The
loops are over the static matrix size, unrolled at trace time, and each function is jitted
(eager calls would dispatch thousands of scalar operations); batch with ``jax.vmap``.
"""

import jax
import jax.numpy as jnp
from jax import Array

#: One-sided Jacobi sweeps: for 6x6 up to cond 1e8, 6 reach LAPACK's accuracy (measured:
#: 5 leave 7e-8 relative error at cond 1e8, 4 leave O(1)); one spare.
JACOBI_SWEEPS = 7


@jax.jit
def solve(A: Array, b: Array) -> Array:
    """``x`` with ``A @ x = b`` by Householder QR and back substitution.

    Backward stable without pivoting, so every system runs the same multiply-adds: there is no
    data-dependent row choice, which keeps the code elementwise when evaluated entry by entry
    over a batch (:mod:`gsp_jax._entrywise`). Error about ``cond(A) * eps`` relative, like
    LAPACK's pivoted LU (tested to cond 1e8).

    Args:
        A: ``(n, n)``; b: ``(n,)``.

    Returns:
        ``(n,)``; inf or NaN where ``A`` is exactly singular (flag it with ``isfinite``).
    """
    A, b = _triangularise(A, b)
    n = A.shape[0]
    x = [None] * n
    for k in reversed(range(n)):
        acc = b[k]
        for j in range(k + 1, n):
            acc = acc - A[k, j] * x[j]
        x[k] = acc / A[k, k]
    return jnp.stack(x)


def _triangularise(A: Array, b: Array | None):
    """Householder reflections applied to ``A`` (and ``b``, if given) until ``A`` is upper
    triangular: ``(R, Qᵀ b)``."""
    n = A.shape[0]
    rows = jnp.arange(n)
    for k in range(n - 1):
        # Reflect column k's entries k..n-1 onto e_k: H = I - beta v vᵀ, v zero above row k.
        column = jnp.where(rows >= k, A[:, k], 0)
        norm = jnp.sqrt(jnp.sum(column**2))
        alpha = -jnp.where(column[k] >= 0, 1, -1) * norm
        v = jnp.where(rows == k, column - alpha, column)
        vtv = jnp.sum(v**2)
        beta = jnp.where(vtv > 0, 2 / jnp.where(vtv > 0, vtv, 1), 0)
        A = A - (beta * v)[:, None] * (v @ A)[None, :]
        if b is not None:
            b = b - beta * v * (v @ b)
    return A, b


@jax.jit
def frobenius_condition(A: Array) -> Array:
    """``‖A‖_F ‖A⁻¹‖_F`` of a square matrix: at least its 2-norm condition number and at most
    ``n`` times it, so it bounds the condition number from both sides at the cost of one QR
    (``‖A⁻¹‖_F = ‖R⁻¹‖_F``), elementwise like :func:`solve`. Inf or NaN where ``A`` is exactly
    singular."""
    R, _ = _triangularise(A, None)
    n = A.shape[0]
    inverse = {}  # (k, j) -> entry of R⁻¹, upper triangular: column j by back substitution
    for j in range(n):
        for k in range(j, -1, -1):
            acc = jnp.ones((), A.dtype) if k == j else jnp.zeros((), A.dtype)
            for m in range(k + 1, j + 1):
                acc = acc - R[k, m] * inverse[m, j]
            inverse[k, j] = acc / R[k, k]
    inverse_norm = jnp.sqrt(sum(x * x for x in inverse.values()))
    return jnp.sqrt(jnp.sum(A * A)) * inverse_norm


def _jacobi(A: Array, with_vectors: bool):
    """One-sided Jacobi: columns of ``A V`` rotated in pairs until mutually orthogonal.

    Returns ``(cols, V)``: ``cols[j]`` is column j of ``A V`` (its norm a singular value),
    ``V`` the accumulated rotations (None unless ``with_vectors``).
    """
    n = A.shape[0]
    tiny = jnp.finfo(A.dtype).tiny

    def sweep(_, state):
        # state[0][j] is column j of A V, state[1][j] row j of Vᵀ; every pair once (unrolled).
        cols, vecs = list(state[0]), list(state[1]) if with_vectors else None
        for p in range(n - 1):
            for q in range(p + 1, n):
                a_p, a_q = cols[p], cols[q]
                alpha, beta, gamma = a_p @ a_p, a_q @ a_q, a_p @ a_q
                rotate = jnp.abs(gamma) > tiny
                safe_gamma = jnp.where(rotate, gamma, 1.0)
                zeta = (beta - alpha) / (2 * safe_gamma)
                t = jnp.where(zeta >= 0, 1.0, -1.0) / (jnp.abs(zeta) + jnp.sqrt(1 + zeta * zeta))
                c = jnp.where(rotate, 1 / jnp.sqrt(1 + t * t), 1.0)
                s = jnp.where(rotate, c * t, 0.0)
                cols[p], cols[q] = c * a_p - s * a_q, s * a_p + c * a_q
                if with_vectors:
                    v_p, v_q = vecs[p], vecs[q]
                    vecs[p], vecs[q] = c * v_p - s * v_q, s * v_p + c * v_q
        return jnp.stack(cols), jnp.stack(vecs) if with_vectors else state[1]

    init = (A.T, jnp.eye(n, dtype=A.dtype) if with_vectors else jnp.zeros((), A.dtype))
    cols, vecs_T = jax.lax.fori_loop(0, JACOBI_SWEEPS, sweep, init)
    return cols, vecs_T.T if with_vectors else None


@jax.custom_jvp
@jax.jit
def singular_values(A: Array) -> Array:
    """Singular values of a square matrix, largest first, by one-sided Jacobi.

    Agrees with LAPACK's SVD to about ``cond * eps`` relative (tested to cond 1e12).
    Differentiable: ``dσ_j = u_jᵀ dA v_j`` (the singular vectors are computed only when
    differentiated), exact where the singular values are distinct.
    """
    cols, _ = _jacobi(A, with_vectors=False)
    return jnp.sort(jnp.sqrt(jnp.sum(cols * cols, axis=1)))[::-1]


@singular_values.defjvp
@jax.jit
def _singular_values_jvp(primals, tangents):
    (A,), (dA,) = primals, tangents
    cols, V = _jacobi(A, with_vectors=True)
    sigma = jnp.sqrt(jnp.sum(cols * cols, axis=1))
    order = jnp.argsort(-sigma)
    U = cols / jnp.where(sigma > 0, sigma, 1.0)[:, None]  # rows: left singular vectors
    d_sigma = jnp.einsum("ji,ik,kj->j", U, dA, V)
    return sigma[order], d_sigma[order]
