"""Tolerance analysis: the first-order sensitivity against finite differences of forward
kinematics and of the forces, the worst case attained by a corner of the tolerance box, and
the linear RMS and worst case against Monte Carlo on the full nonlinear model."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_calibration import desktop

import gsp_jax

#: Anchor and encoder tolerances of a precision desktop stage: ±0.05 mm and ±1 µm.
ANCHOR_TOL, LEG_TOL = 5e-5, 1e-6
#: Finite-difference step on a parameter, m: small against the 0.1 m arms, large against
#: Newton's 1e-14 m tolerance; central differences then agree to ~1e-7 relative.
STEP = 1e-6


def _perturbed(platform, delta):
    return platform.replace(
        base_anchors=platform.base_anchors + delta[:18].reshape(6, 3),
        platform_anchors=platform.platform_anchors + delta[18:36].reshape(6, 3),
        leg_offsets=platform.leg_offsets + delta[36:],
    )


def _reached(nominal, delta, rho):
    """The pose twist ``(dp_world, dtheta_body)`` the as-built machine reaches from the
    readings the nominal controller commands for ``rho``: the full nonlinear model."""
    readings = np.asarray(gsp_jax.leg_lengths(nominal, rho)) + np.asarray(nominal.leg_offsets)
    built = _perturbed(nominal, delta)
    fk = gsp_jax.forward_kinematics(built, readings - np.asarray(built.leg_offsets), rho)
    assert bool(fk.converged)
    R_nominal = np.asarray(gsp_jax.rotation_matrix(rho[3:]))
    turn = gsp_jax.coordinates_from_rotation(R_nominal.T @ np.asarray(fk.rotation), "rotvec")
    return np.concatenate([np.asarray(fk.position) - np.asarray(rho[:3]), np.asarray(turn)])


@pytest.fixture(scope="module")
def grid():
    nominal = desktop()
    z = float(gsp_jax.mid_stroke_pose(nominal)[2])
    poses, _, _ = gsp_jax.plane_grid(np.array([0.0, 0.1, 0.0]), (-0.02, 0.02), (-0.02, 0.02), z, 3)
    return nominal, np.asarray(poses)


def test_sensitivity_matches_finite_differences_of_forward_kinematics(grid):
    nominal, poses = grid
    rho = poses[0, 2]
    S = np.asarray(gsp_jax.pose_sensitivity(nominal, rho))
    for j in [0, 7, 20, 35, 36, 41]:  # base and platform anchors, offsets
        e = np.zeros(42)
        e[j] = STEP
        fd = (_reached(nominal, e, rho) - _reached(nominal, -e, rho)) / (2 * STEP)
        np.testing.assert_allclose(S[:, j], fd, rtol=1e-5, atol=1e-7 * np.abs(S).max())


def test_linear_analysis_matches_monte_carlo_on_the_nonlinear_model(grid):
    nominal, poses = grid
    result = gsp_jax.tolerance_map(nominal, poses, anchor_tol=ANCHOR_TOL, leg_tol=LEG_TOL)
    assert result.rms_position_error.shape == (3, 3) and not np.any(result.near_singular)
    mc = gsp_jax.tolerance_monte_carlo(
        nominal, poses, anchor_tol=ANCHOR_TOL, leg_tol=LEG_TOL, num_samples=2000
    )
    assert np.all(mc.converged)
    # 2000 samples: an RMS to ~1.6 % (its relative spread is ~1/sqrt(2N) of a near-normal
    # error); 0.05 mm on 0.1 m arms leaves the nonlinearity below that.
    for linear, sampled in [
        (result.rms_position_error, mc.position_error),
        (result.rms_rotation_error, mc.rotation_error),
    ]:
        np.testing.assert_allclose(np.sqrt(np.mean(sampled**2, axis=0)), linear, rtol=0.05)
    # No sample beyond the worst case (up to the nonlinearity, 0.1 %), and the worst case no
    # looser than the coordinate-wise bound allows.
    assert np.all(mc.position_error.max(axis=0) <= 1.001 * result.worst_position_error)
    assert np.all(mc.rotation_error.max(axis=0) <= 1.001 * result.worst_rotation_error)
    bound = np.linalg.norm(result.worst_position, axis=-1)
    assert np.all(result.worst_position_error <= bound * (1 + 1e-12))
    assert np.all(result.worst_position_error >= result.worst_position.max(axis=-1))


def test_worst_case_of_a_coordinate_is_attained_by_a_corner(grid):
    nominal, poses = grid
    rho = poses[2, 1]
    result = gsp_jax.tolerance_map(nominal, rho[None], anchor_tol=ANCHOR_TOL, leg_tol=LEG_TOL)
    tol = np.concatenate([np.full(36, ANCHOR_TOL), np.full(6, LEG_TOL)])
    S = result.sensitivity[0]
    worst = np.concatenate([result.worst_position[0], result.worst_rotation[0]])
    for k in range(6):
        corner = tol * np.sign(S[k])
        # The nonlinear model at that corner reaches the linear worst case to 1 %.
        assert _reached(nominal, corner, rho)[k] == pytest.approx(worst[k], rel=0.01)


def test_force_change_matches_finite_differences(grid):
    nominal, poses = grid
    rho = poses[1, 1]
    zeros = jnp.zeros(6)
    j = 22  # B2.y
    tol = np.zeros((12, 3))
    tol.flat[j] = ANCHOR_TOL
    result = gsp_jax.tolerance_map(nominal, rho[None], anchor_tol=tol, leg_tol=0.0)
    e = np.zeros(42)
    e[j] = STEP

    def forces(delta):
        return np.asarray(gsp_jax.actuator_forces(_perturbed(nominal, delta), rho, zeros, zeros))

    fd = (forces(e) - forces(-e)) / (2 * STEP)
    np.testing.assert_allclose(result.force_sensitivity[0][:, j], fd, rtol=1e-5)
    assert result.worst_force_change[0] == pytest.approx(np.max(np.abs(fd)) * ANCHOR_TOL, rel=1e-5)


def test_near_singular_poses_are_flagged_and_left_out_of_the_summary(paper):
    result = gsp_jax.tolerance_map(paper, gsp_jax.paper_poses(), anchor_tol=5e-4, leg_tol=1e-5)
    # Table 1's fourth point is singular (condition ~6e8): its errors are no errors to trust.
    np.testing.assert_array_equal(result.near_singular, [False, False, False, True, False, False])
    assert "1 near-singular pose(s) left out" in result.summary
    regular = ~result.near_singular
    assert f"{result.worst_position_error[regular].max() * 1e6:.4g} µm" in result.summary
    with pytest.raises(ValueError, match="anchor_tol"):
        gsp_jax.tolerance_map(paper, gsp_jax.paper_poses(), anchor_tol=-1e-4, leg_tol=0.0)
    with pytest.raises(ValueError, match="anchor_tol"):
        gsp_jax.tolerance_map(paper, gsp_jax.paper_poses(), anchor_tol=np.ones(5), leg_tol=0.0)


def test_batch_shapes_follow_the_poses(grid):
    nominal, poses = grid
    result = gsp_jax.tolerance_map(nominal, poses[:1], anchor_tol=ANCHOR_TOL, leg_tol=LEG_TOL)
    assert result.worst_position.shape == (1, 3, 3)
    assert result.sensitivity.shape == (1, 3, 6, 42)
    one = jax.vmap(lambda r: gsp_jax.pose_sensitivity(nominal, r))(jnp.asarray(poses[0]))
    np.testing.assert_allclose(result.sensitivity[0], np.asarray(one), rtol=1e-12)
