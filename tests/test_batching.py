"""The batching module: its padding policy, its evaluators against each other, the programs
it evaluates entrywise, its loud fallback, and the routes that reach it (the twist form and
the Lagrangian under vmap)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import gsp_jax
from gsp_jax import Loads, internal
from gsp_jax.internal import analysis_row_program as analysis_row
from gsp_jax.internal import forces_row_program as forces_row
from gsp_jax.internal import twist_state_forces

pytestmark = pytest.mark.usefixtures("entrywise_always")

FRICTION = gsp_jax.JointFriction(viscous=40.0, coulomb=8.0, spherical_viscous=1.5)
LEGS = gsp_jax.ILLUSTRATIVE_LEGS


def _states(n, seed=0):
    key_rho, key_rates = jax.random.split(jax.random.key(seed))
    rho = gsp_jax.sample_poses(key_rho, n, jnp.asarray(gsp_jax.paper_poses()[1]))
    rates = 0.2 * jax.random.normal(key_rates, (3, n, 6))
    return rho, rates[0], rates[1], 10 * rates[2]


@pytest.mark.parametrize("n", [1, 2, 5, 7, 8, 37, 100, 8193])
@pytest.mark.parametrize("most", [2, 3, 8, 64])
def test_pieces_cover_every_state_once(n, most):
    """Equal pieces of at most ``most`` states (even if asked: then at most most + 1), each a
    run of consecutive states; every state keeps the result of a position that holds it."""
    for even in (False, True):
        count, size = internal.piece_layout(n, most, even=even)
        assert size <= most + (1 if even else 0) and count * size >= n
        assert not even or size % 2 == 0
        rows = internal.piece_rows(n, count, size).reshape(count, size)
        assert np.all(np.diff(rows, axis=1) >= 0) and rows.max() == n - 1
        kept = internal.kept_positions(n, count, size)
        np.testing.assert_array_equal(rows.reshape(-1)[kept], np.arange(n))
        if size <= n:  # no copies: every piece is a run of distinct states
            assert np.all(np.diff(rows, axis=1) == 1)


def test_chunks_have_one_shape_and_join_to_the_whole():
    shapes = []

    def call(x):
        shapes.append(x.shape)
        return {"double": 2 * x, "sum": x.sum(axis=1)}

    x = np.arange(30.0).reshape(10, 3)
    out = internal.map_chunks(call, [x], chunk_size=4)
    assert shapes == [(4, 3)] * 3
    np.testing.assert_array_equal(out["double"], 2 * x)
    np.testing.assert_array_equal(out["sum"], x.sum(axis=1))


@pytest.mark.parametrize(
    "options",
    [
        {"friction": FRICTION, "legs": LEGS, "method": "twist"},
        {"method": "paper"},
    ],
    ids=["twist-all-loads", "paper"],
)
@pytest.mark.filterwarnings("ignore:near-singular states")  # random samples include some
def test_backends_give_the_same_forces(paper, options):
    """vmap against entrywise (auto is entrywise here: see the next test), with a per-state
    wrench."""
    rho, rho_dot, rho_ddot, wrench = _states(301)
    out = {
        b: np.asarray(
            gsp_jax.actuator_forces_batch(
                paper, rho, rho_dot, rho_ddot, external_wrench=wrench, **options, backend=b
            )
        )
        for b in ("vmap", "entrywise")
    }
    scale = np.max(np.abs(out["vmap"]), axis=1, keepdims=True)
    # Same arithmetic up to the order of sums, amplified at the near-singular samples.
    assert np.max(np.abs(out["entrywise"] - out["vmap"]) / scale) < 1e-10


def test_every_shipped_force_program_is_entrywise(paper):
    """Under backend='auto' the force programs behind actuator_forces_batch (every method and
    load, wrench absent, shared or per state), the twist form and the analysis (singular values
    by Jacobi sweeps in a fixed loop, flags by jnp.all) take the entrywise evaluation."""
    rho, rho_dot, rho_ddot, wrench = (x[:4] for x in _states(4))
    g = jnp.asarray(9.8)
    for method in ("twist", "paper"):
        for loads in [
            Loads(None, g),
            Loads(wrench[0], g, FRICTION, LEGS),
            Loads(None, g, FRICTION, LEGS),
        ]:
            states = (rho, rho_dot, rho_ddot)
            flags = (jax.tree_util.tree_map(lambda _: False, paper), (True,) * 3, False)
            flags = flags[:2] + (jax.tree_util.tree_map(lambda _: False, loads),)
            args = (paper, states, loads)
            kind, missing = internal.evaluator(forces_row(method), flags, args)
            assert kind == "entrywise" and not missing, (method, loads)
        per_state = (rho, rho_dot, rho_ddot, wrench)
        loads = Loads(None, g, FRICTION, LEGS)
        flags = (jax.tree_util.tree_map(lambda _: False, paper), (True,) * 4)
        flags += (jax.tree_util.tree_map(lambda _: False, loads),)
        kind, _ = internal.evaluator(forces_row(method), flags, (paper, per_state, loads))
        assert kind == "entrywise", method
    motion = jax.vmap(gsp_jax.motion_from_euler)(rho, rho_dot, rho_ddot)
    loads = Loads(None, g, FRICTION, LEGS)
    flags = (
        jax.tree_util.tree_map(lambda _: False, paper),
        jax.tree_util.tree_map(lambda _: True, motion),
        jax.tree_util.tree_map(lambda _: False, loads),
    )
    assert internal.evaluator(twist_state_forces, flags, (paper, motion, loads))[0] == "entrywise"
    shared = (loads, jnp.asarray(1e3))
    flags = (
        jax.tree_util.tree_map(lambda _: False, paper),
        (True,) * 3,
        jax.tree_util.tree_map(lambda _: False, shared),
    )
    kind, missing = internal.evaluator(
        analysis_row("twist"), flags, (paper, (rho, rho_dot, rho_ddot), shared)
    )
    assert kind == "entrywise" and not missing


def test_entrywise_asked_for_falls_back_loudly(paper):
    """backend='entrywise' on a program outside the subset warns naming the primitives and
    gives vmap's values; strict=True refuses."""
    rho, rho_dot, rho_ddot, _ = _states(40)

    def fn(x):
        return jnp.sort(x) * x[0]

    x = jax.random.normal(jax.random.key(2), (40, 5))
    with pytest.warns(gsp_jax.EntrywiseFallbackWarning, match="sort"):
        loud = jax.jit(lambda x: internal.map_states(fn, (True,), (x,), backend="entrywise"))(x)
    np.testing.assert_array_equal(loud, jax.vmap(fn)(x))

    with pytest.raises(ValueError, match="sort"):
        jax.jit(lambda x: internal.map_states(fn, (True,), (x,), backend="entrywise", strict=True))(
            jnp.ones((4, 3))
        )
    with pytest.raises(ValueError, match="backend"):
        gsp_jax.actuator_forces_batch(paper, rho, rho_dot, rho_ddot, backend="numpy")


def test_twist_form_under_vmap_equals_per_state(paper):
    """jax.vmap(actuator_forces_twist) takes the blocked rule; one state at a time (lax.map,
    never vmapped) is the reference."""
    rho, rho_dot, rho_ddot, wrench = _states(64, seed=3)

    def one(r, rd, rdd, w):
        m = gsp_jax.motion_from_euler(r, rd, rdd)
        return gsp_jax.actuator_forces_twist(
            paper,
            m.position,
            m.rotation,
            m.acceleration,
            m.omega_body,
            m.epsilon_body,
            velocity=m.velocity,
            external_wrench=w,
            friction=FRICTION,
            legs=LEGS,
        )

    out = jax.jit(jax.vmap(one))(rho, rho_dot, rho_ddot, wrench)
    ref = jax.jit(lambda *s: jax.lax.map(lambda s: one(*s), s))(rho, rho_dot, rho_ddot, wrench)
    scale = np.max(np.abs(np.asarray(ref)), axis=1, keepdims=True)
    assert np.max(np.abs(np.asarray(out - ref)) / scale) < 1e-10


def test_lagrange_under_vmap_equals_per_state(paper):
    rho, rho_dot, rho_ddot, wrench = _states(16, seed=5)

    def one(r, rd, rdd, w):
        return gsp_jax.actuator_forces_lagrange(paper, r, rd, rdd, external_wrench=w, legs=LEGS)

    out = jax.jit(jax.vmap(one))(rho, rho_dot, rho_ddot, wrench)
    ref = jax.jit(lambda *s: jax.lax.map(lambda s: one(*s), s))(rho, rho_dot, rho_ddot, wrench)
    scale = np.max(np.abs(np.asarray(ref)), axis=1, keepdims=True)
    assert np.max(np.abs(np.asarray(out - ref)) / scale) < 1e-10
