"""The hand-written 6x6 solve and singular values against LAPACK, up to cond 1e8 (the
singular values up to 1e12)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gsp_jax.internal import singular_values, solve


def _matrices(cond, num=100, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(num):
        U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        s = np.logspace(0, -np.log10(cond), 6) * rng.uniform(0.1, 10)
        yield U @ np.diag(s) @ V.T, rng.normal(size=6)


@pytest.mark.parametrize("cond", [1.0, 1e2, 1e4, 1e8])
def test_solve_and_singular_values_match_lapack(cond):
    worst_x = worst_s = worst_residual = 0.0
    for A, b in _matrices(cond):
        x = np.asarray(solve(jnp.asarray(A), jnp.asarray(b)))
        ref = np.linalg.solve(A, b)
        worst_x = max(worst_x, np.max(np.abs(x - ref)) / np.max(np.abs(ref)))
        worst_residual = max(
            worst_residual, np.max(np.abs(A @ x - b)) / (np.abs(A).max() * np.abs(x).max())
        )
        s = np.asarray(singular_values(jnp.asarray(A)))
        ref_s = np.linalg.svd(A, compute_uv=False)
        worst_s = max(worst_s, np.max(np.abs(s - ref_s) / ref_s))
    eps = np.finfo(float).eps
    # Both are backward stable: forward differences grow like cond * eps (measured: 4e-9 at 1e8).
    assert worst_x < 100 * cond * eps
    assert worst_s < 100 * cond * eps
    assert worst_residual < 100 * eps  # the residual does not grow with cond: backward stable


def _hard_spectra(kind, cond, num=50, seed=1):
    """Matrices of condition about ``cond`` that slow Jacobi sweeps down: rows or columns
    graded over ``cond``, five clustered singular values and one small, two small ones."""
    rng = np.random.default_rng(seed)
    for _ in range(num):
        grading = np.logspace(0, -np.log10(cond), 6)
        if kind == "graded rows":
            yield rng.normal(size=(6, 6)) * grading[:, None]
        elif kind == "graded columns":
            yield rng.normal(size=(6, 6)) * grading[None, :]
        else:
            U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
            V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
            small = [1 / cond] if kind == "cluster" else [1 / cond, 2 / cond]
            s = np.array([1.0, 1 - 1e-9, 1 + 1e-9, 1, 1, 1][: 6 - len(small)] + small)
            yield U @ np.diag(s) @ V.T


@pytest.mark.parametrize("kind", ["graded rows", "graded columns", "cluster", "two small"])
@pytest.mark.parametrize("cond", [1e3, 1e8, 1e12])
def test_singular_values_of_hard_spectra_match_lapack(kind, cond):
    """The sweeps (`JACOBI_SWEEPS`, over the triangular factor) reach LAPACK's accuracy on
    spectra that slow Jacobi down (these pass with as few as 3 sweeps; 3 fail the random
    spectra at cond 1e2 above, and 4 fail the well conditioned matrices below)."""
    matrices = jnp.asarray(np.stack(list(_hard_spectra(kind, cond))))
    s = np.asarray(jax.vmap(singular_values)(matrices))
    ref = np.linalg.svd(np.asarray(matrices), compute_uv=False)
    assert np.max(np.abs(s - ref) / ref) < 100 * cond * np.finfo(float).eps


def test_singular_values_of_well_conditioned_matrices_match_lapack():
    """Matrices near a multiple of the identity (Gaussian plus 3·I: median cond 7, 85 % below
    20, like a homogenised hexapod Jacobian) are where the fixed sweeps converge last. On these
    20,000, 4 sweeps leave 4.9 % above 100 ``cond * eps`` (99.9th percentile 6e7), 5 leave all
    within 51 ``cond * eps``; in larger samples 5 leave about 1 in 40,000 up to 3e4
    ``cond * eps`` (2e-11 relative), which the loose second bound allows for."""
    rng = np.random.default_rng(0)
    matrices = rng.normal(size=(20_000, 6, 6)) + 3 * np.eye(6)
    s = np.asarray(jax.vmap(singular_values)(jnp.asarray(matrices)))
    ref = np.linalg.svd(matrices, compute_uv=False)
    error = np.max(np.abs(s - ref) / ref, axis=1) / (ref[:, 0] / ref[:, -1] * np.finfo(float).eps)
    assert np.quantile(error, 0.999) < 10
    assert np.max(error) < 1e5


def test_zero_leading_entry():
    """A system that elimination without pivoting cannot solve."""
    A = jnp.array([[0.0, 1.0], [1.0, 0.0]])
    np.testing.assert_allclose(solve(A, jnp.array([2.0, 3.0])), [3.0, 2.0])


def test_vmap_and_gradients():
    A = jnp.asarray(next(_matrices(10.0))[0])
    b = jnp.arange(6.0)
    batch = jax.vmap(solve)(jnp.stack([A, 2 * A]), jnp.stack([b, b]))
    np.testing.assert_allclose(batch[1], 0.5 * batch[0], rtol=1e-13)
    grad = jax.grad(lambda M: jnp.sum(solve(M, b)))(A)
    ref = jax.grad(lambda M: jnp.sum(jnp.linalg.solve(M, b)))(A)
    np.testing.assert_allclose(grad, ref, rtol=1e-10)
    g_cond = jax.grad(lambda M: singular_values(M)[0] / singular_values(M)[-1])(A)
    assert np.all(np.isfinite(np.asarray(g_cond)))


def test_derivatives_at_exact_zeros_below_the_diagonal():
    """A diagonal or triangular matrix: the solve's derivative with respect to its zero
    entries is LAPACK's (a QR that skipped the reflections of such columns dropped it)."""
    b = jnp.ones(3)
    for A in (jnp.diag(jnp.array([2.0, 3, 5])), jnp.triu(jnp.arange(1.0, 10).reshape(3, 3))):
        ref = jax.jacfwd(lambda M: jnp.linalg.solve(M, b))(A)
        np.testing.assert_allclose(jax.jacfwd(lambda M: solve(M, b))(A), ref, atol=1e-14)
        np.testing.assert_allclose(jax.jacrev(lambda M: solve(M, b))(A), ref, atol=1e-14)


@pytest.mark.parametrize("cond", [10.0, 1e6])
def test_solve_derivatives_to_second_order(cond):
    """The solve's own rule (``dx = A⁻¹ (db - dA x)`` from its factors) against LAPACK's
    solve differentiated by JAX: first derivatives in both modes, second derivatives (what
    ``check_grads(order=2)`` of the forces needs), and jax.grad of jit of vmap (the design
    objective's route), to rtol ``cond · 1e-13`` of the largest entry."""
    A, b = (jnp.asarray(x) for x in next(_matrices(cond, seed=3)))

    def assert_close(ours, ref):
        ours, ref = np.asarray(ours), np.asarray(ref)
        assert np.max(np.abs(ref)) > 0
        np.testing.assert_array_less(np.abs(ours - ref), cond * 1e-13 * np.max(np.abs(ref)))

    argnums = (0, 1)
    ref = jax.jit(jax.jacfwd(jnp.linalg.solve, argnums))(A, b)
    for mode in (jax.jacfwd, jax.jacrev):
        for ours_part, ref_part in zip(jax.jit(mode(solve, argnums))(A, b), ref, strict=True):
            assert_close(ours_part, ref_part)
    w = jnp.linspace(-1.0, 2.0, 6)

    def weighted(solver):
        return lambda M, r: jnp.sum(w * solver(M, r) ** 2)

    hessian = jax.jit(jax.hessian(weighted(solve), argnums))(A, b)
    ref = jax.jit(jax.hessian(weighted(jnp.linalg.solve), argnums))(A, b)
    for ours_part, ref_part in zip(jax.tree.leaves(hessian), jax.tree.leaves(ref), strict=True):
        assert_close(ours_part, ref_part)
    batch = jnp.stack([A, 2 * A, A.T]), jnp.stack([b, -b, 2 * b])

    def total(solver):
        return lambda M, r: jnp.sum(jax.vmap(solver)(M, r)[:, 2] ** 2)

    ref = jax.grad(total(jnp.linalg.solve), (0, 1))(*batch)
    for ours in (jax.jit(jax.grad(total(solve), (0, 1))), jax.grad(jax.jit(total(solve)), (0, 1))):
        for ours_part, ref_part in zip(ours(*batch), ref, strict=True):
            assert_close(ours_part, ref_part)


def test_solve_derivatives_keep_float32_and_skip_a_constant_matrix():
    """float32 in, float32 derivatives out; a constant matrix adds no term to the derivative
    in b, so a non-finite solution does not make that derivative NaN."""
    A, b = (jnp.asarray(x, jnp.float32) for x in next(_matrices(10.0, seed=4)))
    grads = jax.grad(lambda M, r: jnp.sum(solve(M, r)), (0, 1))(A, b)
    assert all(g.dtype == jnp.float32 for g in grads)
    ref = jax.grad(lambda M, r: jnp.sum(jnp.linalg.solve(M, r)), (0, 1))(A, b)
    for g, r in zip(grads, ref, strict=True):
        np.testing.assert_allclose(g, r, rtol=1e-4, atol=1e-5)
    A64 = jnp.asarray(A, jnp.float64)
    inf_b = jnp.array([jnp.inf, 0, 0, 0, 0, 0])
    d = jax.jvp(lambda r: solve(A64, r), (inf_b,), (jnp.ones(6),))[1]
    np.testing.assert_allclose(d, jnp.linalg.solve(A64, jnp.ones(6)), rtol=1e-12)


@pytest.mark.parametrize("cond", [10.0, 1e6])
def test_singular_value_derivatives(cond):
    """The custom JVP (dσ_j = u_jᵀ dA v_j) against LAPACK's SVD derivative and against
    finite differences, forward and reverse, up to cond 1e6."""
    from jax.test_util import check_grads

    A = jnp.asarray(next(_matrices(cond, seed=4))[0])
    ours = jax.jacfwd(singular_values)(A)
    ref = jax.jacfwd(lambda M: jnp.linalg.svd(M, compute_uv=False))(A)
    np.testing.assert_allclose(ours, ref, atol=1e-9 * float(jnp.max(jnp.abs(ref))))
    np.testing.assert_allclose(jax.jacrev(singular_values)(A), ours, atol=1e-12)

    def log_cond(M):
        s = singular_values(M)
        return jnp.log(s[0]) - jnp.log(s[-1])

    # Step 1e-4 of the smallest singular value: the scale on which log cond bends.
    eps = 1e-4 * float(np.linalg.svd(np.asarray(A), compute_uv=False)[-1])
    check_grads(log_cond, (A,), order=1, modes=("fwd", "rev"), eps=eps)


def test_descending_network_sorts():
    """The max/min network behind singular_values sorts every ordering of six values, ties
    included, exactly as a sort does."""
    import itertools

    from gsp_jax.internal import descending

    values = np.array([3.0, 1.0, 3.0, -2.0, 0.0, 7.5])
    perms = np.array(list(itertools.permutations(values)))
    out = np.asarray(jax.jit(jax.vmap(descending))(jnp.asarray(perms)))
    np.testing.assert_array_equal(out, np.broadcast_to(np.sort(values)[::-1], perms.shape))


def test_gradient_of_jit_of_vmap():
    """jax.grad of jit of vmap of the singular values (the design objective's route) runs and
    agrees with the unjitted gradient: a stacked result once came out of the batched custom_jvp
    with its batch axis mislabelled."""
    A = jax.random.normal(jax.random.key(0), (10, 6, 6))
    B = jax.random.normal(jax.random.key(1), (6, 6))

    def f(B):
        s = jax.vmap(lambda a: singular_values(a + B))(A)
        return jnp.sum(jnp.log(s[:, 0]) - jnp.log(s[:, -1]))

    np.testing.assert_allclose(jax.grad(jax.jit(f))(B), jax.grad(f)(B), rtol=1e-12, atol=1e-12)
