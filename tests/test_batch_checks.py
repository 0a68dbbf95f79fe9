"""Concrete batches are checked as one eager state is: actuator_forces_batch and an eager
jax.vmap of actuator_forces (or of its twist form) raise for states outside the stroke limits
and warn for near-singular ones, naming the states; the flag is force_analysis's exactly."""

import re
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import gsp_jax
from gsp_jax.internal import describe_states, frobenius_condition

N = 40


def _desktop():
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3)
    return platform.replace(mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25)


MACHINES = {
    # name: (platform factory, a pose well inside the stroke, the offending height)
    "paper": (gsp_jax.paper_platform, [0.1, -0.1, 2.3, 0.2, 0.3, -0.1], 8.0),
    "desktop": (_desktop, [0.005, -0.005, 0.2, 0.1, 0.05, -0.1], 0.5),
}


def _poses(machine):
    make, pose, _ = MACHINES[machine]
    rng = np.random.default_rng(1)
    rho = np.tile(np.asarray(pose), (N, 1))
    rho[:, 3:] += rng.normal(0, 0.01, (N, 3))
    return make(), rho, np.zeros_like(rho)


def _raised(call) -> str:
    with pytest.raises(ValueError) as info:
        call()
    return str(info.value)


@pytest.mark.parametrize("machine", MACHINES)
def test_states_outside_the_stroke_raise_naming_them(machine):
    platform, rho, zeros = _poses(machine)
    rho[[3, 17, 30], 2] = MACHINES[machine][2]
    one = zeros[0]
    routes = {
        "batch": lambda: gsp_jax.actuator_forces_batch(platform, rho, zeros, zeros),
        "vmap": lambda: jax.vmap(lambda r: gsp_jax.actuator_forces(platform, r, one, one))(rho),
    }
    for route, call in routes.items():
        message = _raised(call)
        assert "outside the stroke limits: 3 of 40 states (indices 3, 17, 30)" in message, route
    # Under jit the values are unknown: no check, and force_analysis flags the same states.
    jitted = jax.jit(jax.vmap(lambda r: gsp_jax.actuator_forces(platform, r, one, one)))
    assert jitted(rho).shape == (N, 6)
    flags = gsp_jax.force_analysis(platform, rho, zeros, zeros).within_stroke
    assert np.flatnonzero(~np.asarray(flags)).tolist() == [3, 17, 30]


def test_the_twist_form_under_vmap_is_checked(paper):
    _, rho, zeros = _poses("paper")
    position = rho[:, :3].copy()
    position[5, 2] = 8.0
    rotation = np.broadcast_to(np.eye(3), (N, 3, 3))
    z3 = np.zeros(3)

    def forces(p, R):
        return gsp_jax.actuator_forces_twist(paper, p, R, z3, z3, z3)

    assert "1 of 40 states (indices 5)" in _raised(lambda: jax.vmap(forces)(position, rotation))
    # one rotation shared by every state (not batched) is broadcast, not misread
    shared = jax.vmap(forces, in_axes=(0, None))
    assert "(indices 5)" in _raised(lambda: shared(position, np.eye(3)))


@pytest.mark.parametrize("method", ["twist", "paper"])
def test_near_singular_states_warn_with_force_analysis_flags(paper, method):
    """The warning names exactly the states force_analysis flags, for the matrix the method
    solves with: θ = 0 is singular for the paper method only; a pose pushed towards a
    singularity (cond ~ 1e3 .. 1e4) for both."""
    rho = np.array(gsp_jax.sample_poses(jax.random.key(3), 400, jnp.asarray(MACHINES["paper"][1])))
    rho[[2, 9], 4] = 0.0  # θ = 0
    zeros = np.zeros_like(rho)
    analysis = gsp_jax.force_analysis(paper, rho, zeros, zeros, method=method)
    flagged = np.flatnonzero(np.asarray(analysis.near_singular))
    if method == "paper":
        assert {2, 9} <= set(flagged.tolist())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        forces = gsp_jax.actuator_forces_batch(paper, rho, zeros, zeros, method=method)
    near = [w for w in caught if issubclass(w.category, gsp_jax.NearSingularWarning)]
    trusted = ~np.asarray(analysis.near_singular)  # flagged forces are garbage, and differ
    assert np.allclose(forces[trusted], analysis.forces[trusted], rtol=1e-9, atol=1e-6)
    if flagged.size == 0:
        assert near == []
        return
    assert len(near) == 1 and near[0].filename == __file__
    assert describe_states(np.asarray(analysis.near_singular)) in str(near[0].message)
    worst = float(np.max(np.asarray(analysis.condition_number)))
    reported = float(re.search(r"condition numbers up to (\S+) ", str(near[0].message))[1])
    if worst < 1e12:
        assert reported == pytest.approx(worst, rel=1e-2)  # printed to 3 digits
    else:  # exactly singular (θ = 0): both are rounding noise above 1e12
        assert reported > 1e12


def test_a_clean_batch_is_quiet(paper):
    platform, rho, zeros = _poses("desktop")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gsp_jax.actuator_forces_batch(platform, rho, zeros, zeros)
        gsp_jax.actuator_forces_batch(paper, _poses("paper")[1], zeros, zeros)


def test_a_nan_state_is_named(paper):
    _, rho, zeros = _poses("paper")
    rho[7, 1] = np.nan
    message = _raised(lambda: gsp_jax.actuator_forces_batch(paper, rho, zeros, zeros))
    assert message == "rho: NaN or inf in 1 of 40 states (indices 7)"
    grid = np.zeros((2, 3, 6))
    grid[1, 2, 0] = np.inf
    assert describe_states(~np.isfinite(grid).all(-1)) == "1 of 6 states (indices (1, 2))"
    many = describe_states(np.ones(9, bool))
    assert many == "9 of 9 states (indices 0, 1, 2, 3, 4, …)"


@pytest.mark.parametrize("condition", [1.0, 1e3, 1e8, 1e13])
def test_frobenius_condition_brackets_the_condition_number(condition):
    """cond ≤ ‖A‖_F ‖A⁻¹‖_F ≤ n cond, against LAPACK's SVD (the screen's guarantee)."""
    rng = np.random.default_rng(int(np.log10(condition)))
    U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    A = U @ np.diag(np.geomspace(1, 1 / condition, 6)) @ V.T
    exact = np.linalg.cond(A)
    bound = float(frobenius_condition(jnp.asarray(A)))
    rtol = 1e-12 + 100 * np.finfo(float).eps * condition  # an inverse's rounding, cond · eps
    assert exact * (1 - rtol) <= bound <= 6 * exact * (1 + rtol)
    assert not np.isfinite(float(frobenius_condition(jnp.zeros((6, 6)))))


def test_the_vmapped_warning_points_at_the_caller(paper):
    """Under an eager ``jax.vmap(actuator_forces)`` the warning names the user's line, not a
    file of the library's (its subpackages included)."""
    rho = np.asarray(gsp_jax.paper_poses())[[2, 3]]  # the paper's point 4 is singular
    zeros = np.zeros_like(rho)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        jax.vmap(gsp_jax.actuator_forces, in_axes=(None, 0, 0, 0))(paper, rho, zeros, zeros)
    near = [w for w in caught if issubclass(w.category, gsp_jax.NearSingularWarning)]
    assert len(near) == 1 and near[0].filename == __file__
