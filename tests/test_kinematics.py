"""Ψ, its Jacobians, inverse and forward kinematics, singularity measures."""

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import CENTER, random_platform, random_poses

import gsp_jax
from gsp_jax import (
    analytic_jacobian,
    euler_rate_matrix,
    forward_kinematics,
    jacobians,
    leg_lengths,
    rotation_matrix,
    so3_exp,
    twist_jacobian,
)

# Table 2 prints four decimals (mostly truncated) from anchors printed to three: 2.5e-4 m.
TABLE2_TOL = 2.5e-4
# Exact identities between two float64 evaluations of the same quantity.
IDENTITY_RTOL = 1e-12
# Central differences with h = 1e-6 on O(10) m² entries: h² truncation + eps/h round-off.
FD_STEP = 1e-6
FD_RTOL = 1e-7
# Forward kinematics round trip, float64.
FK_TOL = 1e-10

NUM_POSES = 300


@pytest.fixture(scope="module")
def poses():
    return random_poses(0, NUM_POSES, level=20, near_level=20)


def test_table2_reproduced(paper):
    q = jax.vmap(leg_lengths, (None, 0))(paper, gsp_jax.paper_poses())
    np.testing.assert_allclose(np.asarray(q).T, gsp_jax.PAPER_TABLE2, rtol=0, atol=TABLE2_TOL)


def test_point4_is_singular(paper):
    for i, rho in enumerate(gsp_jax.paper_poses()):
        q = leg_lengths(paper, rho)
        _, dpsi_drho = jacobians(paper, q, rho)
        cond_paper = np.linalg.cond(np.asarray(dpsi_drho))
        measures = gsp_jax.singularity_measures(paper, rho)
        if i == 3:
            assert cond_paper > 1e5
            assert measures.raw_condition_number > 1e5
            assert measures.condition_number > 1e5
            assert measures.near_singular
        else:
            assert cond_paper < 200
            assert measures.raw_condition_number < 200
            assert measures.condition_number < 200
            assert not measures.near_singular


def _central_differences(f, x):
    """Jacobian of f at x by central differences with step FD_STEP, columns per input."""
    return jnp.stack([(f(x + h) - f(x - h)) / (2 * FD_STEP) for h in FD_STEP * jnp.eye(x.size)], -1)


def _rel(a, b):
    """Normwise relative difference of batched matrices, worst over the batch."""
    a, b = np.asarray(a), np.asarray(b)
    err = np.abs(a - b).reshape(len(a), -1).max(1)
    return float(np.max(err / np.abs(b).reshape(len(b), -1).max(1)))


def test_jacfwd_matches_jacrev_and_finite_differences(paper, poses):
    @jax.jit
    @jax.vmap
    def all_jacobians(rho):
        q = leg_lengths(paper, rho)
        dq_fwd, drho_fwd = jacobians(paper, q, rho)
        dq_rev, drho_rev = jax.jacrev(gsp_jax.psi, argnums=(1, 2))(paper, q, rho)
        fd = _central_differences(lambda r: gsp_jax.psi(paper, q, r), rho)
        return q, dq_fwd, drho_fwd, dq_rev, drho_rev, fd

    q, dq_fwd, drho_fwd, dq_rev, drho_rev, fd = all_jacobians(poses)
    assert _rel(drho_fwd, drho_rev) < IDENTITY_RTOL
    assert _rel(dq_fwd, jax.vmap(jnp.diag)(-2 * q)) < IDENTITY_RTOL
    assert _rel(dq_rev, dq_fwd) < IDENTITY_RTOL
    assert _rel(drho_fwd, fd) < FD_RTOL


def test_twist_jacobian_identities(poses):
    platform = random_platform(1)

    @jax.jit
    @jax.vmap
    def all_forms(rho):
        J = twist_jacobian(platform, rho)
        q = leg_lengths(platform, rho)
        R = rotation_matrix(rho[3:])
        K1 = jax.scipy.linalg.block_diag(jnp.eye(3), euler_rate_matrix(rho[3:]))
        _, dpsi_drho = jacobians(platform, q, rho)
        hand = 2 * q[:, None] * analytic_jacobian(platform, rho)
        hand = hand @ jax.scipy.linalg.block_diag(jnp.eye(3), R)

        def psi_twist(dx):
            # Ψ at the pose moved by a world translation and a body rotation, written anew.
            p = rho[:3] + dx[:3]
            legs = p[None, :] + platform.platform_anchors @ (R @ so3_exp(dx[3:])).T
            return jnp.sum((legs - platform.base_anchors) ** 2, axis=1) - q**2

        return J, J @ K1, dpsi_drho, hand, _central_differences(psi_twist, jnp.zeros(6))

    J, JK1, dpsi_drho, hand, fd = all_forms(poses)
    assert _rel(JK1, dpsi_drho) < IDENTITY_RTOL
    assert _rel(J, hand) < IDENTITY_RTOL
    assert _rel(J, fd) < FD_RTOL


def test_singularity_measures_are_the_singular_values_of_both_matrices(paper):
    """All four measures against LAPACK's SVD of the twist Jacobian and of its homogenised
    form (rows over 2q, rotational columns over L), at the paper's six points and at six poses
    of a desktop hexapod, jitted under vmap (one program for both matrices)."""

    @jax.jit
    @partial(jax.vmap, in_axes=(None, 0))
    def measured(platform, rho):
        measures = gsp_jax.singularity_measures(platform, rho)
        return measures, twist_jacobian(platform, rho), leg_lengths(platform, rho)

    desktop = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.4, mass=1.5)
    offsets = np.random.default_rng(5).uniform(-1, 1, (6, 6)) * [0.01, 0.01, 0.01, 0.1, 0.1, 0.1]
    for platform, rho in [
        (paper, gsp_jax.paper_poses()),
        (desktop, jnp.asarray(np.array([0, 0, 0.18, 0, 0, 0]) + offsets)),
    ]:
        measures, J, q = measured(platform, rho)
        L = float(gsp_jax.characteristic_length(platform))
        scale = np.r_[1, 1, 1, 1 / L, 1 / L, 1 / L]
        for k in range(rho.shape[0]):
            s_raw = np.linalg.svd(np.asarray(J[k]), compute_uv=False)
            homogenised = np.asarray(J[k]) / (2 * np.asarray(q[k]))[:, None] * scale
            s_hom = np.linalg.svd(homogenised, compute_uv=False)
            got = [
                measures.condition_number[k],
                measures.min_singular_value[k],
                measures.raw_condition_number[k],
                measures.raw_min_singular_value[k],
            ]
            want = [s_hom[0] / s_hom[-1], s_hom[-1], s_raw[0] / s_raw[-1], s_raw[-1]]
            # Each to about its own matrix's condition number times eps.
            rtol = [max(1e-12, c * 1e-14) for c in (want[0], want[0], want[2], want[2])]
            np.testing.assert_array_less(np.abs(np.subtract(got, want)), np.multiply(rtol, want))


def test_twist_jacobian_regular_at_level_pose(paper):
    level = jnp.array([0.1, -0.1, 2.5, 0.2, 0.0, -0.3])
    _, dpsi_drho = jacobians(paper, leg_lengths(paper, level), level)
    assert np.linalg.cond(np.asarray(dpsi_drho)) > 1e15
    assert gsp_jax.singularity_measures(paper, level).condition_number < 100


def test_euler_rate_matrix_gives_body_angular_velocity(poses):
    for angles in poses[:50, 3:]:
        rates = jnp.array([0.3, -0.7, 1.1])
        R, R_dot = jax.jvp(rotation_matrix, (angles,), (rates,))
        omega_hat = R.T @ R_dot
        omega_body = jnp.array([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
        np.testing.assert_allclose(euler_rate_matrix(angles) @ rates, omega_body, atol=1e-14)


def test_rotation_round_trip(poses):
    angles = poses[:, 3:]
    R = jax.vmap(rotation_matrix)(angles)
    np.testing.assert_allclose(
        R @ jnp.swapaxes(R, 1, 2), jnp.broadcast_to(jnp.eye(3), R.shape), atol=1e-14
    )
    # From a reference off by up to 0.5 rad, and across the θ -> -θ branch.
    reference = angles + jax.random.uniform(
        jax.random.key(5), angles.shape, angles.dtype, -0.5, 0.5
    )
    back = jax.vmap(gsp_jax.euler_angles)(R, reference)
    np.testing.assert_allclose(jax.vmap(rotation_matrix)(back), R, atol=1e-14)
    well_defined = np.abs(np.asarray(angles[:, 1])) > 1e-3
    np.testing.assert_allclose(back[well_defined], angles[well_defined], atol=1e-12)
    other = jnp.stack([angles[:, 0] + jnp.pi, -angles[:, 1], angles[:, 2] - jnp.pi], axis=1)
    flipped = jax.vmap(gsp_jax.euler_angles)(R, other)
    np.testing.assert_allclose(flipped[well_defined], other[well_defined], atol=1e-12)


def test_forward_kinematics_round_trip(paper, poses):
    offsets = jax.random.uniform(jax.random.key(3), poses.shape, poses.dtype, -0.05, 0.05)

    @jax.jit
    @jax.vmap
    def round_trip(rho, offset):
        cond = gsp_jax.singularity_measures(paper, rho).condition_number
        return cond, forward_kinematics(paper, leg_lengths(paper, rho), rho + offset)

    cond, result = round_trip(poses, offsets)
    # Every converged result is a solution; near a singularity (cond ~ 400 and up here) another
    # assembly mode lies within the 0.05 offset and Newton may land there, so the pose itself
    # is compared only where the layout is well conditioned.
    assert np.all(np.asarray(result.residual)[np.asarray(result.converged)] < FK_TOL)
    regular = np.asarray(cond) < 200
    assert regular.sum() > 0.85 * len(poses)
    assert np.all(np.asarray(result.converged)[regular])
    R = jax.vmap(rotation_matrix)(poses[:, 3:])
    np.testing.assert_allclose(result.position[regular], poses[regular, :3], atol=FK_TOL)
    np.testing.assert_allclose(result.rotation[regular], R[regular], atol=FK_TOL)
    well_defined = regular & (np.abs(np.asarray(poses[:, 4])) > 1e-3)
    np.testing.assert_allclose(result.rho[well_defined], poses[well_defined], atol=FK_TOL)


def test_forward_kinematics_level_pose_exact():
    """θ = 0: the pose comes back exactly; only the ψ/φ split needs the guess."""
    platform = random_platform(2)
    rho = jnp.array([0.05, -0.02, 2.0, 0.25, 0.0, -0.4])
    guess = rho + jnp.array([0.02, 0.03, -0.05, 0.04, 0.0, 0.04])
    result = forward_kinematics(platform, leg_lengths(platform, rho), guess)
    assert result.converged
    np.testing.assert_allclose(result.rho, rho, atol=FK_TOL)


def test_forward_kinematics_derivative():
    platform = random_platform(4)
    rho = jnp.asarray(CENTER) - jnp.array([0.3, -0.3, 0.5, 0, 0, 0])
    q = leg_lengths(platform, rho)

    def fk_rho(q):
        return forward_kinematics(platform, q, rho + 0.01).rho

    jac = jax.jacfwd(fk_rho)(q)
    assert _rel(jac[None], _central_differences(fk_rho, q)[None]) < 1e-6
    # Implicit differentiation inverts the inverse kinematics' Jacobian.
    np.testing.assert_allclose(
        jax.jacfwd(leg_lengths, 1)(platform, rho) @ jac, jnp.eye(6), atol=1e-9
    )
    np.testing.assert_allclose(jax.jacrev(fk_rho)(q), jac, rtol=1e-10, atol=1e-12)

    def fk_position(anchors):
        moved = platform.replace(base_anchors=anchors)
        return forward_kinematics(moved, q, rho + 0.01).position

    anchors = platform.base_anchors
    grad = jax.jacfwd(fk_position)(anchors)
    h = FD_STEP
    e = jnp.zeros_like(anchors).at[2, 1].set(h)
    fd = (fk_position(anchors + e) - fk_position(anchors - e)) / (2 * h)
    np.testing.assert_allclose(grad[:, 2, 1], fd, rtol=1e-6, atol=1e-9)


def test_forward_kinematics_derivative_regular_at_level_pose(paper):
    rho = jnp.array([0.1, -0.1, 2.5, 0.2, 0.0, -0.3])
    q = leg_lengths(paper, rho)
    jac = jax.jacfwd(lambda q: forward_kinematics(paper, q, rho).rotation)(q)
    assert np.all(np.isfinite(np.asarray(jac)))


def test_unreachable_legs_do_not_converge(paper):
    rho = jnp.asarray(CENTER)
    q = leg_lengths(paper, rho).at[0].set(20.0)
    result = forward_kinematics(paper, q, rho)
    assert not result.converged
    assert result.residual > 1e-3


def test_vmap_jit_and_loop_agree(paper, poses):
    batched = jax.jit(jax.vmap(twist_jacobian, (None, 0)))(paper, poses[:20])
    for rho, J in zip(poses[:20], batched, strict=True):
        np.testing.assert_allclose(J, twist_jacobian(paper, rho), rtol=1e-13, atol=1e-13)
    q = jax.vmap(leg_lengths, (None, 0))(paper, poses[:20])
    fk = jax.jit(jax.vmap(forward_kinematics, (None, 0, 0)))(paper, q, poses[:20] + 0.01)
    for i in range(20):
        one = forward_kinematics(paper, q[i], poses[i] + 0.01)
        np.testing.assert_allclose(fk.rho[i], one.rho, atol=1e-12)


def test_float32_in_float32_out():
    platform = gsp_jax.paper_platform(dtype=jnp.float32)
    rho = jnp.asarray(CENTER, jnp.float32)
    q = leg_lengths(platform, rho)
    assert q.dtype == jnp.float32
    assert twist_jacobian(platform, rho).dtype == jnp.float32
    assert jax.jit(twist_jacobian)(platform, rho).dtype == jnp.float32
    assert all(j.dtype == jnp.float32 for j in jacobians(platform, q, rho))
    result = forward_kinematics(platform, q, rho + 0.01)
    assert result.rho.dtype == jnp.float32
    assert result.converged
    assert gsp_jax.singularity_measures(platform, rho).condition_number.dtype == jnp.float32


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda p: leg_lengths(p, jnp.zeros(5)), "rho: expected shape"),
        (lambda p: leg_lengths(p, jnp.array([0, 0, jnp.nan, 0, 0, 0.0])), "rho: contains NaN"),
        (lambda p: twist_jacobian(p, jnp.array([0, 0, jnp.inf, 0, 0, 0.0])), "NaN or inf"),
        (lambda p: forward_kinematics(p, -jnp.ones(6), jnp.asarray(CENTER)), "q: must be > 0"),
        (lambda p: forward_kinematics(p, jnp.zeros(6), jnp.asarray(CENTER)), "q: must be > 0"),
        (lambda p: forward_kinematics(p, jnp.ones(3), jnp.asarray(CENTER)), "q: expected shape"),
        (lambda p: gsp_jax.psi(p, jnp.ones((6, 1)), jnp.asarray(CENTER)), "q: expected shape"),
    ],
)
def test_bad_input_raises(paper, call, message):
    with pytest.raises(ValueError, match=message):
        call(paper)
