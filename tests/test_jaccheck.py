"""check_jacobian finds a deliberately wrong entry in a hand-derived Jacobian."""

import jax
import numpy as np
import pytest
from reference import random_poses
from scipy.spatial.transform import Rotation

import gsp_jax

#: Float64 rounding of sums of a few unit-size products.
EXACT = 1e-14


def _hand_twist_jacobian(platform, rho, *, slip=False):
    """Twist Jacobian by hand in NumPy: row i = 2 (l_i, b_i × R^T l_i)."""
    rho = np.asarray(rho)
    R = np.asarray(gsp_jax.rotation_matrix(rho[3:]))
    b = np.asarray(platform.platform_anchors)
    legs = rho[:3] + b @ R.T - np.asarray(platform.base_anchors)
    v = legs @ R  # R^T l_i, platform frame
    arm = np.cross(b, v)
    if slip:  # the y-component written b_x v_z - b_z v_x: the sign slips
        arm[:, 1] = b[:, 0] * v[:, 2] - b[:, 2] * v[:, 0]
    return 2 * np.concatenate([legs, arm], axis=1)


@pytest.fixture(scope="module")
def platform():
    # Non-planar anchors, so that b_z != 0 and the slip shows in every row.
    p = gsp_jax.paper_platform()
    anchors = np.asarray(p.platform_anchors).copy()
    anchors[:, 2] = [0.1, -0.1, 0.05, -0.05, 0.2, -0.2]
    return p.replace(platform_anchors=anchors)


def test_correct_hand_jacobian_passes(platform):
    poses = random_poses(7, 100, level=5)
    report = gsp_jax.check_jacobian(
        lambda r: _hand_twist_jacobian(platform, r),
        jax.jit(lambda r: gsp_jax.twist_jacobian(platform, r)),
        poses,
        rtol=1e-12,
    )
    assert report.passed
    assert report.max_rel_error < 1e-13
    assert report.failing_entries == []
    assert "PASSED over 100 samples" in str(report)


def test_wrong_entry_is_found(platform):
    poses = random_poses(8, 50)
    report = gsp_jax.check_jacobian(
        lambda r: _hand_twist_jacobian(platform, r, slip=True),
        jax.jit(lambda r: gsp_jax.twist_jacobian(platform, r)),
        poses,
    )
    assert not report.passed
    assert report.failing_entries == [(i, 4) for i in range(6)]
    assert report.worst_entry[1] == 4
    np.testing.assert_array_equal(report.worst_sample, np.asarray(poses[report.worst_index]))
    text = str(report)
    assert "FAILED" in text and "*" in text


def test_shape_mismatch_raises(platform):
    with pytest.raises(ValueError, match="hand_fn gave shape"):
        gsp_jax.check_jacobian(
            lambda r: np.zeros((6, 5)), lambda r: np.zeros((6, 6)), np.zeros((2, 6))
        )
    with pytest.raises(ValueError, match="non-empty batch"):
        gsp_jax.check_jacobian(lambda r: r, lambda r: r, np.zeros((0, 6)))


# --- The platform form: conventions by autodiff, slips named -------------------------------


def _classic(platform, rho, slip=None):
    """The classic inverse Jacobian an engineer writes, q̇ = J (v, ω_world): rows
    (u_i, (R b_i) × u_i), in NumPy, with one of the usual slips if asked."""
    rho = np.asarray(rho)
    R = Rotation.from_euler("ZXZ", rho[3:]).as_matrix()
    b = np.asarray(platform.platform_anchors)
    legs = rho[:3] + b @ R.T - np.asarray(platform.base_anchors)
    q = np.linalg.norm(legs, axis=1)
    u = legs / q[:, None]
    arms = b if slip == "b for Rb" else b @ R.T
    J = np.concatenate([u, np.cross(arms, u)], axis=1)
    if slip == "entry sign":
        J[2, 4] = -J[2, 4]
    elif slip == "column sign":
        J[:, 1] = -J[:, 1]
    elif slip == "transposed":
        J = J.T
    elif slip == "swapped":
        J = np.concatenate([J[:, 3:], J[:, :3]], axis=1)
    elif slip == "1/(2q)":
        J = J / (2 * q[:, None])
    elif slip == "body":  # ω in the platform frame: (b_i × Rᵀ u_i)
        J = np.concatenate([u, np.cross(b, u @ R)], axis=1)
    return J


@pytest.fixture(scope="module")
def poses():
    return np.asarray(random_poses(9, 40))


SLIPS = {
    # slip: (convention, slip named, diagnosis)
    None: ("world", None, "matches 'world'"),
    "entry sign": ("world", None, "matches 'world' except entry (2, 4): sign"),
    "column sign": ("world", None, "matches 'world' except column 1: sign"),
    "transposed": ("world", "transposed", "matches 'world' with a slip: transposed"),
    "swapped": ("world", "v and ω blocks swapped", "with a slip: v and ω blocks swapped"),
    "1/(2q)": ("world", "rows scaled by 1/(2q)", "with a slip: rows scaled by 1/(2q)"),
    "b for Rb": ("world", "R b_i written as b_i", "with a slip: R b_i written as b_i"),
    "body": ("body", None, "matches 'body'"),
}


@pytest.mark.parametrize("slip", SLIPS)
def test_classic_jacobian_and_its_slips_are_named(platform, poses, slip):
    convention, named, diagnosis = SLIPS[slip]
    report = gsp_jax.check_jacobian(lambda r: _classic(platform, r, slip), platform, poses)
    assert report.convention == convention
    assert report.slip == named
    assert diagnosis in report.diagnosis
    assert report.passed == (slip in (None, "body"))
    assert report.evaluation == "looped"  # NumPy code
    if slip == "entry sign":
        assert report.failing_entries == [(2, 4)]
    if slip == "column sign":
        assert report.failing_entries == [(i, 1) for i in range(6)]


def test_named_convention_reports_the_frame_slip(platform, poses):
    report = gsp_jax.check_jacobian(
        lambda r: _classic(platform, r, "body"), platform, poses, "world"
    )
    assert report.convention == "world" and not report.passed
    assert report.diagnosis == "matches 'world' with a slip: ω in the platform frame ('body')"


def test_jax_hand_function_is_vmapped_and_one_pose_accepted(platform, poses):
    def hand(rho):  # jnp: traceable, so evaluated in one vmapped call
        return gsp_jax.analytic_jacobian(platform, rho)

    report = gsp_jax.check_jacobian(hand, platform, poses, rtol=1e-12)
    assert report.passed and report.evaluation == "vmapped" and report.convention == "world"
    single = gsp_jax.check_jacobian(hand, platform, poses[0])
    assert single.num_samples == 1 and single.passed


def test_pose_conventions_in_another_parametrisation(platform):
    """∂q/∂ρ in roll-pitch-yaw against central differences of the leg lengths."""
    rho = np.array([0.2, -0.1, 2.3, 0.1, -0.2, 0.3])
    J = np.asarray(gsp_jax.reference_jacobian(platform, rho, "pose", parametrisation="xyz"))
    h = 1e-6
    fd = np.stack(
        [
            (
                gsp_jax.leg_lengths(platform, rho + h * e, parametrisation="xyz")
                - gsp_jax.leg_lengths(platform, rho - h * e, parametrisation="xyz")
            )
            / (2 * h)
            for e in np.eye(6)
        ],
        axis=1,
    )
    np.testing.assert_allclose(J, fd, atol=1e-8)  # central differences, h = 1e-6
    report = gsp_jax.check_jacobian(lambda r: fd, platform, rho, parametrisation="xyz", rtol=1e-7)
    assert report.convention == "pose" and report.passed


def test_reference_jacobians_relate_as_documented(platform, poses):
    rho = poses[0]
    q = np.asarray(gsp_jax.leg_lengths(platform, rho))
    R = np.asarray(gsp_jax.rotation_matrix(rho[3:]))
    world, body, body_psi, forward = (
        np.asarray(gsp_jax.reference_jacobian(platform, rho, c))
        for c in ("world", "body", "body-psi", "forward-world")
    )
    np.testing.assert_allclose(body, world @ np.block([[np.eye(3), 0 * R], [0 * R, R]]), atol=EXACT)
    np.testing.assert_allclose(
        body_psi, np.asarray(gsp_jax.twist_jacobian(platform, rho)), atol=1e-13
    )
    np.testing.assert_allclose(body_psi, 2 * q[:, None] * body, atol=1e-13)
    np.testing.assert_allclose(forward @ world, np.eye(6), atol=1e-12)
    pose_psi = gsp_jax.reference_jacobian(platform, rho, "pose-psi")
    np.testing.assert_allclose(pose_psi, gsp_jax.jacobians(platform, q, rho)[1], atol=1e-13)
    # v of another point c: v_P = v_c - ω × (R c).
    c = np.array([0.1, 0.2, -0.3])
    at_c = np.asarray(gsp_jax.reference_jacobian(platform, rho, "world", point=c))
    v, w = np.array([0.1, -0.2, 0.3]), np.array([0.3, 0.1, -0.2])
    np.testing.assert_allclose(
        at_c @ np.r_[v + np.cross(w, R @ c), w], world @ np.r_[v, w], atol=1e-13
    )


def test_jacobian_rate_matches_finite_differences(platform, poses):
    rho, rho_dot = poses[1], np.array([0.1, 0.2, -0.1, 0.3, 0.2, -0.1])
    rate = gsp_jax.jacobian_rate(platform, rho, rho_dot, "world")
    h = 1e-6

    def J(r):
        return np.asarray(gsp_jax.reference_jacobian(platform, r, "world"))

    # Central differences: error ~ h² |J'''| + eps/h ~ 1e-10.
    np.testing.assert_allclose(
        rate, (J(rho + h * rho_dot) - J(rho - h * rho_dot)) / (2 * h), atol=1e-9
    )


def test_platform_form_bad_inputs(platform, poses):
    with pytest.raises(ValueError, match=r"poses: expected one pose \(6,\) or a batch"):
        gsp_jax.check_jacobian(lambda r: np.eye(6), platform, np.zeros((3, 5)))
    with pytest.raises(ValueError, match="convention: expected one of world"):
        gsp_jax.check_jacobian(lambda r: np.eye(6), platform, poses, "spatial")
    with pytest.raises(ValueError, match=r"fits no convention"):
        gsp_jax.check_jacobian(lambda r: np.eye(6)[:, :5], platform, poses)
    with pytest.raises(ValueError, match="only with a platform as the reference"):
        gsp_jax.check_jacobian(lambda r: np.eye(6), lambda r: np.eye(6), poses, "world")


# --- Samples that cannot judge: one orientation, NaN -----------------------------------------


def test_poses_that_cannot_tell_the_frames_apart_are_ambiguous(platform, poses):
    """A body-frame Jacobian at poses of the home orientation (R = I: ω is the same in both
    frames) matches 'world' too: the check names both and does not pass; the default samples
    (tilted, around home) tell them apart."""
    unturned = np.asarray(poses).copy()
    unturned[:, 3:] = 0.0
    report = gsp_jax.check_jacobian(lambda r: _classic(platform, r, "body"), platform, unturned)
    assert report.ambiguous == ("world", "body") and report.convention is None
    assert not report.passed
    assert report.diagnosis.startswith("ambiguous between 'world' and 'body'; these poses")
    named = gsp_jax.check_jacobian(
        lambda r: _classic(platform, r, "body"), platform, unturned, "body"
    )
    assert named.ambiguous == ("body", "world") and not named.passed
    drawn = gsp_jax.check_jacobian(lambda r: _classic(platform, r, "body"), platform)
    assert drawn.convention == "body" and drawn.passed and drawn.ambiguous == ()
    assert drawn.num_samples == 32


def test_nonfinite_samples_fail_by_index(platform, poses):
    """A hand Jacobian NaN at one pose, and a pose with NaN, fail those samples by index; the
    convention is judged on the rest (no NumPy 'All-NaN slice' error)."""

    def hand(rho):
        J = _classic(platform, rho)
        return J * np.nan if np.allclose(rho, poses[3]) else J

    report = gsp_jax.check_jacobian(hand, platform, poses)
    assert report.nonfinite == (3,) and not report.passed
    assert report.convention == "world" and report.worst_index == 3
    assert "sample(s) 3 not finite" in report.diagnosis
    with_nan = np.asarray(poses).copy()
    with_nan[[5, 7], 2] = np.nan
    report = gsp_jax.check_jacobian(lambda r: _classic(platform, r), platform, with_nan)
    assert report.nonfinite == (5, 7) and not report.passed and report.convention == "world"
    assert np.isinf(report.max_abs_error)
    every = gsp_jax.check_jacobian(lambda r: np.full((6, 6), np.nan), platform, poses[:2])
    assert every.nonfinite == (0, 1) and "no sample is finite" in every.diagnosis
    assert every.convention is None and not every.passed  # no convention judged, none named
