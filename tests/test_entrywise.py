"""The entrywise evaluation behind vmap(actuator_forces) against the per-state program.

The reference is ``jax.lax.map`` of the single-state function: the same per-state code, one
state at a time, never vmapped, so neither the entrywise evaluation nor vmap is involved.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import gsp_jax
from gsp_jax import Loads, internal
from gsp_jax.internal import ENTRYWISE_BLOCK, map_states, state_forces

pytestmark = pytest.mark.usefixtures("entrywise_always")

FRICTION = gsp_jax.JointFriction(viscous=40.0, coulomb=8.0, spherical_viscous=1.5)
LEGS = gsp_jax.Legs()


def _states(n, seed=0, dtype=jnp.float64):
    key_rho, key_rates = jax.random.split(jax.random.key(seed))
    rho = gsp_jax.sample_poses(key_rho, n, jnp.asarray(gsp_jax.paper_poses()[1], dtype))
    rates = jax.random.normal(key_rates, (2, n, 6), dtype)
    return rho, rates[0], rates[1]


def _per_state(platform, rho, rho_dot, rho_ddot, **options):
    def one(state):
        return gsp_jax.actuator_forces(platform, *state, **options)

    return jax.jit(lambda *s: jax.lax.map(one, s))(rho, rho_dot, rho_ddot)


def _user(platform, rho, rho_dot, rho_ddot, **options):
    def one(r, rd, rdd):
        return gsp_jax.actuator_forces(platform, r, rd, rdd, **options)

    return jax.jit(jax.vmap(one))(rho, rho_dot, rho_ddot)


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"method": "paper"},
        {"friction": FRICTION},
        {"legs": LEGS},
        {"friction": FRICTION, "legs": LEGS, "external_wrench": jnp.arange(6.0) - 2.0},
    ],
    ids=["twist", "paper", "friction", "legs", "all"],
)
def test_user_route_equals_per_state(paper, options):
    states = _states(300)
    ref = _per_state(paper, *states, **options)
    out = _user(paper, *states, **options)
    scale = np.max(np.abs(np.asarray(ref)))
    # Same arithmetic up to the order of sums (measured: < 1e-14 relative).
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12 * scale)


def test_every_option_is_evaluated_entrywise(paper):
    """The twist, paper, friction and legs programs contain only primitives the evaluation
    handles (so none falls back to vmapped blocks), and so do the singular values."""
    x = jnp.zeros(6)
    for friction, legs, method in [
        (None, None, "twist"),
        (None, None, "paper"),
        (FRICTION, LEGS, "twist"),
    ]:
        closed = jax.make_jaxpr(
            lambda r, f=friction, g=legs, m=method: state_forces(
                paper, r, x, x, Loads(x, 9.8, f, g), method=m
            )
        )(x + jnp.asarray([0, 0, 2, 0.1, 0.2, 0.3]))
        assert not internal.entrywise.unsupported(closed.jaxpr), (friction, legs, method)
    closed = jax.make_jaxpr(lambda r: gsp_jax.singularity_measures(paper, r).condition_number)(
        jnp.asarray(gsp_jax.paper_poses()[1])
    )
    assert not internal.entrywise.unsupported(closed.jaxpr)


@pytest.mark.parametrize("n", [ENTRYWISE_BLOCK + 37, 2 * ENTRYWISE_BLOCK + 2, 1001])
def test_blocks_overlap_and_odd_sizes(paper, n):
    """More states than one entrywise block and not a whole number of them (the last block
    shifted back over the one before), whole blocks, and one block of odd size (padded)."""
    states = _states(n, seed=1)
    ref = _per_state(paper, *states)
    out = _user(paper, *states)
    assert out.shape == (n, 6)
    # Per state, relative to its largest force: the samples include near-singular states whose
    # rounding differences are amplified (measured: 3e-11 at forces of 2e6 N).
    scale = np.max(np.abs(np.asarray(ref)), axis=1, keepdims=True)
    assert np.max(np.abs(np.asarray(out - ref)) / scale) < 1e-9


def test_eager_vmap(paper):
    """vmap outside jit: the rule's work is compiled (not dispatched op by op), same forces."""
    states = _states(50, seed=4)
    out = jax.vmap(gsp_jax.actuator_forces, (None, 0, 0, 0))(paper, *states)
    ref = _per_state(paper, *states)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12 * np.max(np.abs(np.asarray(ref))))


def test_batched_platforms_and_shared_states(paper):
    """vmap over platforms with one shared state: the platform's leaves are the batched ones."""
    platforms = jax.tree_util.tree_map(
        lambda x: jnp.stack([x * s for s in (1.0, 1.01, 0.99)]), paper
    )
    state = [s[0] for s in _states(1)]
    out = jax.jit(jax.vmap(lambda pl: gsp_jax.actuator_forces(pl, *state)))(platforms)
    for i in range(3):
        one = jax.tree_util.tree_map(lambda x, i=i: x[i], platforms)
        np.testing.assert_allclose(out[i], gsp_jax.actuator_forces(one, *state), rtol=1e-12)


def test_float32_stays_float32(paper):
    """Float32 in, float32 out, as accurate as the conditioning allows (against float64)."""
    states = _states(200, dtype=jnp.float32)
    out = _user(jax.tree_util.tree_map(lambda x: x.astype(jnp.float32), paper), *states)
    assert out.dtype == jnp.float32
    states = [s.astype(jnp.float64) for s in states]
    ref = np.asarray(_per_state(paper, *states))
    cond = jax.vmap(lambda r: gsp_jax.singularity_measures(paper, r).condition_number)(states[0])
    error = np.max(np.abs(np.asarray(out, np.float64) - ref), axis=1) / np.max(np.abs(ref), axis=1)
    assert np.all(error < 100 * np.asarray(cond) * np.finfo(np.float32).eps)


def test_nan_stays_in_its_state(paper):
    """Constant folding (0 · x = 0) must not hide a NaN: a NaN in any input of one state gives
    NaN forces wherever the per-state program gives them (every input but the linear velocity,
    which a rigid platform's forces do not depend on), and no other state is touched. All 18
    cases (input k, component j) in one batch of 18 groups of 20 states, the NaN in state 7 of
    its group, so the two programs compile once."""
    states = [jnp.tile(s, (18, 1)) for s in _states(20)]
    cases = [(k, j) for k in range(3) for j in range(6)]
    bad = list(states)
    for case, (k, j) in enumerate(cases):
        bad[k] = bad[k].at[20 * case + 7, j].set(jnp.nan)
    out, ref = np.asarray(_user(paper, *bad)), np.asarray(_per_state(paper, *bad))
    np.testing.assert_array_equal(np.isnan(out), np.isnan(ref))
    for case, (k, j) in enumerate(cases):
        group = out[20 * case : 20 * (case + 1)]
        assert np.isnan(group[7]).all() == (k != 1 or j >= 3), (k, j)
        assert np.isfinite(np.delete(group, 7, axis=0)).all(), (k, j)


def test_derivatives_under_vmap_are_the_per_state_ones(paper):
    rho, rho_dot, rho_ddot = _states(20, seed=2)

    def forces(r, rd, rdd):
        return gsp_jax.actuator_forces(paper, r, rd, rdd, friction=FRICTION)

    def total(r):
        return jnp.sum(jax.vmap(forces)(r, rho_dot, rho_ddot) ** 2)

    grad = jax.jit(jax.grad(total))(rho)
    ref = jax.lax.map(
        lambda s: jax.grad(lambda r: jnp.sum(forces(r, *s[1:]) ** 2))(s[0]),
        (rho, rho_dot, rho_ddot),
    )
    np.testing.assert_allclose(grad, ref, rtol=1e-10, atol=1e-10)
    tangent = jax.jvp(lambda r: jax.vmap(forces)(r, rho_dot, rho_ddot), (rho,), (rho_dot,))[1]
    ref_t = jax.vmap(lambda r, rd, rdd: jax.jvp(lambda x: forces(x, rd, rdd), (r,), (rd,))[1])(
        rho, rho_dot, rho_ddot
    )
    np.testing.assert_allclose(tangent, ref_t, rtol=1e-10, atol=1e-10)


def test_primitives_against_vmap():
    """The structural primitives (dot_general with batch dimensions, the reductions sum, max,
    min, all and any, concatenate, split, iota, select_n, integer_pow, casts, transpose,
    nested jit) and integer bitwise and/or/not against plain vmap."""

    @jax.jit
    def inner(a):
        return jnp.einsum("bij,bj->bi", a, a[:, 0]) + jnp.sum(a, axis=(0, 2))[None, :]

    def fn(x, w):
        a = x.reshape(2, 3, 3)
        b = inner(a)
        left, right = jnp.split(x, [9])
        picked = jnp.where(jnp.arange(18) > 4, x, x**3)
        mixed = jnp.concatenate([left * right, jnp.transpose(a, (2, 0, 1)).ravel()])
        count = jnp.sum((x > 0).astype(x.dtype))
        bits = ((x > 0).astype(jnp.int32) * 6 & 3) | (~(x > 1)).astype(jnp.int32)
        reduced = jnp.stack([a.max(axis=(0, 2)), a.min(axis=1)[0], a.sum(axis=2)[1]])
        flags = jnp.stack([jnp.all(a > -1, axis=2).ravel(), jnp.any(a > 1, axis=1).ravel()])
        total = b.ravel() @ w[:6] + mixed.sum() + picked @ w + count
        return total, jnp.tanh(picked), bits, reduced, flags

    x = jax.random.normal(jax.random.key(0), (100, 18))
    w = jnp.linspace(-1.0, 1.0, 18)
    out = jax.jit(
        lambda x, w: map_states(fn, (True, False), (x, w), backend="entrywise", strict=True)
    )(x, w)
    ref = jax.vmap(fn, (0, None))(x, w)
    for o, r in zip(out, ref, strict=True):
        assert o.dtype == r.dtype
        np.testing.assert_allclose(o, r, rtol=1e-13, atol=1e-13)


def _ulps(got, want):
    got, want = np.asarray(got), np.asarray(want)
    return np.abs(got - want) / np.spacing(np.abs(want))


def test_sine_and_cosine_within_one_ulp():
    """The evaluation's own float64 sine and cosine against NumPy's (glibc): within 1 ulp over
    angles of every size up to the reduction's limit and next to multiples of π/2; -0 and
    subnormals kept; NaN and ±inf give NaN."""
    rng = np.random.default_rng(0)
    multiples = np.arange(-5000, 5000) * np.pi / 2
    x = np.concatenate(
        [rng.uniform(-s, s, 200_000) for s in (1.0, 10.0, 1e3, internal.entrywise.SIN_COS_LIMIT)]
        + [multiples, np.nextafter(multiples, np.inf), np.nextafter(multiples, -np.inf)]
    )
    sin, cos = jax.jit(internal.entrywise.sin_cos)(x)
    assert _ulps(sin, np.sin(x)).max() <= 1
    assert _ulps(cos, np.cos(x)).max() <= 1
    special = np.array([0.0, -0.0, 5e-324, -1e-310, 1e-9, np.nan, np.inf, -np.inf])
    sin, cos = (np.asarray(y) for y in jax.jit(internal.entrywise.sin_cos)(special))
    np.testing.assert_array_equal(sin[:5], special[:5])
    assert np.signbit(sin[1]) and not np.signbit(sin[0])
    np.testing.assert_array_equal(cos[:4], 1.0)
    assert np.isnan(sin[5:]).all() and np.isnan(cos[5:]).all()


def test_sine_and_cosine_beyond_the_limit_are_jnps():
    """A block with an angle past the limit takes jnp's sine and cosine, all of it."""
    x = jnp.asarray([0.5, 2 * internal.entrywise.SIN_COS_LIMIT, -3e300])
    sin, cos = jax.jit(internal.entrywise.sin_cos)(x)
    np.testing.assert_array_equal(sin, jax.jit(jnp.sin)(x))
    np.testing.assert_array_equal(cos, jax.jit(jnp.cos)(x))


@pytest.mark.parametrize("scale", [1.0, 1e7])
def test_sine_and_cosine_in_the_evaluation(scale):
    """sin and cos of one batched entry are computed once, together; against vmap."""

    def fn(x):
        return jnp.sin(x) * jnp.cos(x) + jnp.sin(x[::-1]), jnp.cos(x)

    x = scale * jax.random.normal(jax.random.key(1), (64, 3))
    out = jax.jit(lambda x: map_states(fn, (True,), (x,)))(x)
    ref = jax.vmap(fn)(x)
    for o, r in zip(out, ref, strict=True):
        np.testing.assert_allclose(o, r, rtol=1e-15, atol=4e-16)


def test_fixed_loops_against_vmap():
    """A ``fori_loop`` with static bounds (carry partly constant, a batched and a shared value
    closed over) is evaluated entrywise and agrees with vmap; a ``scan`` over inputs is
    reported, not evaluated."""

    def fn(x, w):
        def body(i, carry):
            a, b, k = carry
            return a * w[0] + jnp.sin(b) * x[1], a - b * w[1] + i, k + 1

        return jax.lax.fori_loop(0, 5, body, (x[0], jnp.zeros((), x.dtype), jnp.int32(0)))

    x = jax.random.normal(jax.random.key(1), (50, 2))
    w = jnp.array([0.5, -0.25])
    out = jax.jit(
        lambda x, w: map_states(fn, (True, False), (x, w), backend="entrywise", strict=True)
    )(x, w)
    ref = jax.vmap(fn, (0, None))(x, w)
    for o, r in zip(out, ref, strict=True):
        assert o.dtype == r.dtype and o.shape == r.shape
        np.testing.assert_allclose(o, r, rtol=1e-14, atol=1e-14)

    def scanned(x):
        return jax.lax.scan(lambda c, xi: (c + xi, c * xi), 0.0, x)[1]

    jaxpr = jax.make_jaxpr(scanned)(jnp.zeros(3)).jaxpr
    assert internal.entrywise.unsupported(jaxpr) == {
        "scan (with scanned inputs or stacked outputs)"
    }


def test_singular_values_entrywise():
    """The Jacobi singular values evaluated entrywise against LAPACK, to cond 1e8, with equal
    singular values (orthogonal matrices) and an exactly singular matrix among them."""
    from gsp_jax.internal import singular_values

    rng = np.random.default_rng(3)
    mats = []
    for cond in np.logspace(0, 8, 60):
        U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
        mats.append(U @ np.diag(np.logspace(0, -np.log10(cond), 6)) @ V.T)
    mats += [np.linalg.qr(rng.normal(size=(6, 6)))[0], np.diag([3.0, 1, 2, 0, 5, 4])]
    A = jnp.asarray(np.stack(mats))
    out = jax.jit(
        lambda A: map_states(singular_values, (True,), (A,), backend="entrywise", strict=True)
    )(A)
    ref = np.linalg.svd(np.asarray(A), compute_uv=False)
    eps = np.finfo(float).eps
    # Backward stable: every σ within a few eps of σ_max, so cond · eps relative to itself.
    err = np.max(np.abs(np.asarray(out) - ref) / ref[:, :1], axis=1)
    assert np.max(err) < 20 * eps
    # the diagonal matrix: its values to rounding (its QR reflects each column), the zero exact
    np.testing.assert_allclose(np.asarray(out)[-1], [5.0, 4, 3, 2, 1, 0], rtol=4 * eps, atol=0)
