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
from jax.custom_derivatives import SymbolicZero

#: One-sided Jacobi sweeps over the triangular factor (`_jacobi`): for 6x6 up to cond 1e12,
#: 4 reach LAPACK's accuracy on graded, clustered and random spectra where sweeps over the
#: matrix itself took 6 (3 fail random matrices at cond 1e2), but leave up to 1e-2 relative
#: on matrices near a multiple of the identity (median cond 7, like a homogenised hexapod
#: Jacobian), where Jacobi converges last; 5 reach it on nearly all of those too.
JACOBI_SWEEPS = 5


@jax.custom_jvp
@jax.jit
def solve(A: Array, b: Array) -> Array:
    """``x`` with ``A @ x = b`` by Householder QR and back substitution.

    Backward stable without pivoting, so every system runs the same multiply-adds: there is no
    data-dependent row choice, which keeps the code elementwise when evaluated entry by entry
    over a batch (`gsp_jax._batching._entrywise`). Error about ``cond(A) * eps`` relative, like
    LAPACK's pivoted LU (tested to cond 1e8). Differentiated as a second solve with the same
    matrix, ``dx = A⁻¹ (db - dA x)``, not through the reflections (a smaller program and fewer
    operations); forward derivatives of every order keep to that rule, while a derivative of
    a reverse-mode one (``jax.hessian``) differentiates the factors the transposed solve
    keeps.

    Args:
        A: ``(n, n)``; b: ``(n,)``.

    Returns:
        ``(n,)``; inf or NaN where ``A`` is exactly singular (flag it with ``isfinite``).
    """
    R, reflectors = _triangularise(A)
    return _back_substitute(R, _reflect(reflectors, b))


def _solve_jvp(primals, tangents):
    # Symbolic zeros: a constant matrix or right-hand side adds no term (nor a NaN from a
    # non-finite x times a zero tangent). XLA merges the two solves' factorisations of A
    # within a compiled program.
    (A, b), (dA, db) = primals, tangents
    x = solve(A, b)
    if isinstance(dA, SymbolicZero):
        rhs = db
    elif isinstance(db, SymbolicZero):
        rhs = -(dA @ x)
    else:
        rhs = db - dA @ x
    return x, solve(A, rhs)


solve.defjvp(_solve_jvp, symbolic_zeros=True)


def _back_substitute(R: Array, y: Array) -> Array:
    """``x`` with ``R @ x = y``, R upper triangular (its lower part is not read)."""
    n = R.shape[0]
    x = [None] * n
    for k in reversed(range(n)):
        acc = y[k]
        for j in range(k + 1, n):
            acc = acc - R[k, j] * x[j]
        x[k] = acc / R[k, k]
    return jnp.stack(x)


def solve_columns(A: Array, B: Array) -> Array:
    """``X`` with ``A @ X = B``, ``B`` ``(n, k)``: `solve` for each column (the inverse
    for ``B = I``)."""
    return jax.vmap(solve, (None, 1), 1)(A, B)


def _triangularise(A: Array) -> tuple[Array, list]:
    """Householder reflections applied to ``A`` until it is upper triangular: ``R`` and the
    reflections ``(v, beta)`` (``H = I - beta v vᵀ``), in order, for `_reflect`."""
    n = A.shape[0]
    rows = jnp.arange(n)
    reflectors = []
    for k in range(n - 1):
        # Reflect column k's entries k..n-1 onto e_k: H = I - beta v vᵀ, v zero above row k.
        column = jnp.where(rows >= k, A[:, k], 0)
        norm = jnp.sqrt(jnp.sum(column**2))
        alpha = -jnp.where(column[k] >= 0, 1, -1) * norm
        v = jnp.where(rows == k, column - alpha, column)
        vtv = jnp.sum(v**2)
        # Reflected even where the column is zero below the diagonal already: skipping it (as
        # LAPACK's dlarfg does) would keep a diagonal matrix exact, but drop the derivative
        # with respect to the zero entries.
        beta = jnp.where(vtv > 0, 2 / jnp.where(vtv > 0, vtv, 1), 0)
        A = A - (beta * v)[:, None] * (v @ A)[None, :]
        reflectors.append((v, beta))
    return A, reflectors


def _reflect(reflectors: list, b: Array) -> Array:
    """``Qᵀ b`` for the reflections of `_triangularise` (linear in ``b``)."""
    for v, beta in reflectors:
        b = b - beta * v * (v @ b)
    return b


@jax.jit
def frobenius_condition(A: Array) -> Array:
    """``‖A‖_F ‖A⁻¹‖_F`` of a square matrix: at least its 2-norm condition number and at most
    ``n`` times it, so it bounds the condition number from both sides at the cost of one QR
    (``‖A⁻¹‖_F = ‖R⁻¹‖_F``), elementwise like `solve`. Inf or NaN where ``A`` is exactly
    singular."""
    R, _ = _triangularise(A)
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


def _jacobi(A: Array) -> Array:
    """One-sided Jacobi on ``Rᵀ`` of ``Aᵀ = Q R``: columns rotated in pairs until mutually
    orthogonal. ``A = Rᵀ Qᵀ`` has ``Rᵀ``'s singular values and left singular vectors, and on
    the triangular factor the sweeps converge in fewer than on ``A`` itself (QR preconditioning,
    as in Drmač and Veselić's Jacobi SVD; see `JACOBI_SWEEPS`).

    Every entry is carried as its own scalar, so under ``jax.vmap`` each is one array over the
    batch and the sweeps are elementwise arithmetic on them (a batch of small matrices would
    vectorise along their size-6 axes, which XLA on CPU does poorly); the entrywise evaluator
    runs the same loop.

    Returns ``cols``: row j is column j of ``Rᵀ V`` (its norm a singular value, its direction
    a left singular vector of ``A``).
    """
    n = A.shape[0]
    R, _ = _triangularise(A.T)
    tiny = jnp.finfo(A.dtype).tiny

    def dot(x, y):
        return sum(a * b for a, b in zip(x, y, strict=True))

    def sweep(_, state):
        # state: column j of Rᵀ V as n scalars, j = 0..n-1; every pair once (unrolled).
        cols = [list(state[j * n : (j + 1) * n]) for j in range(n)]
        # Squared column norms, recomputed once per sweep and updated after each rotation
        # (‖a_p'‖² = ‖a_p‖² - t γ, ‖a_q'‖² = ‖a_q‖² + t γ): one dot product per pair, not three.
        norms = [dot(a, a) for a in cols]
        for p in range(n - 1):
            for q in range(p + 1, n):
                alpha, beta, gamma = norms[p], norms[q], dot(cols[p], cols[q])
                # tan of the rotation angle, the root of t² + 2ζt - 1 = 0 (ζ = (β - α)/2γ)
                # of least modulus, written without forming ζ: one square root, one division.
                d = beta - alpha
                den = jnp.abs(d) + jnp.sqrt(d * d + 4 * gamma * gamma)
                t = jnp.where(d >= 0, 2.0, -2.0) * gamma / jnp.where(den > tiny, den, 1.0)
                c = jax.lax.rsqrt(1 + t * t)
                s = c * t
                pairs = list(zip(cols[p], cols[q], strict=True))
                cols[p] = [c * a - s * b for a, b in pairs]
                cols[q] = [s * a + c * b for a, b in pairs]
                norms[p], norms[q] = alpha - t * gamma, beta + t * gamma
        return tuple(x for col in cols for x in col)

    # The zeros below the diagonal selected out of R rather than made as constants: under
    # vmap every carried entry is then batched from the start, and the loop's batching rule
    # batches the body once instead of twice (half the loop's tracing).
    upper = jnp.triu(R)
    init = tuple(upper[j, i] for j in range(n) for i in range(n))
    out = jax.lax.fori_loop(0, JACOBI_SWEEPS, sweep, init)
    return jnp.stack(out).reshape(n, n)


@jax.custom_jvp
@jax.jit
def singular_values(A: Array) -> Array:
    """Singular values of a square matrix, largest first, by one-sided Jacobi.

    Agrees with LAPACK's SVD to about ``cond * eps`` relative (tested to cond 1e12); on rare
    matrices (about 1 in 40,000 near a multiple of the identity) up to about 3e4
    ``cond * eps`` (2e-11 relative).
    Differentiable: ``dσ_j = u_jᵀ dA v_j`` (the singular vectors are computed only when
    differentiated), exact where the singular values are distinct, to about
    ``(σ_1/σ_j) eps · ‖dA‖``.
    """
    cols = _jacobi(A)
    return descending(jnp.sqrt(jnp.sum(cols * cols, axis=1)))


def descending(x: Array) -> Array:
    """``x`` (static length n) sorted largest first by an odd-even transposition network of
    ``max``/``min``: n rounds of compare-exchanges, the same for every input, so elementwise
    (in `gsp_jax._batching._entrywise`'s subset, unlike ``sort``). NaN propagates through the pairs
    it meets instead of sorting last."""
    v = [x[i] for i in range(x.shape[0])]
    for r in range(len(v)):
        for i in range(r % 2, len(v) - 1, 2):
            v[i], v[i + 1] = jnp.maximum(v[i], v[i + 1]), jnp.minimum(v[i], v[i + 1])
    # Assembled by selects rather than jnp.stack: under vmap a stack of batched scalars comes
    # out with its batch axis last, and jax.grad of jit of vmap of this custom_jvp function
    # then mislabels it (jax 0.10.2: a slice of the result fails).
    index = jnp.arange(len(v))
    out = jnp.zeros_like(x)
    for i, value in enumerate(v):
        out = jnp.where(index == i, value, out)
    return out


@singular_values.defjvp
@jax.jit
def _singular_values_jvp(primals, tangents):
    (A,), (dA,) = primals, tangents
    cols = _jacobi(A)
    sigma = jnp.sqrt(jnp.sum(cols * cols, axis=1))
    safe = jnp.where(sigma > 0, sigma, 1.0)[:, None]
    U = cols / safe  # rows: left singular vectors u_j (A V = U Σ)
    # Rows v_jᵀ = u_jᵀ A / σ_j (Aᵀ u_j = σ_j v_j) rather than the rotations accumulated, which
    # would double the sweeps' work; v_j then carries an error of about (σ_1/σ_j) eps, and so
    # does dσ_j relative to ‖dA‖.
    V_T = U @ A / safe
    d_sigma = jnp.einsum("ji,ik,jk->j", U, dA, V_T)
    order = jnp.argsort(-sigma)
    return sigma[order], d_sigma[order]
