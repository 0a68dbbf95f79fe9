"""check_jacobian finds a deliberately wrong entry in a hand-derived Jacobian."""

import jax
import numpy as np
import pytest
from _reference import random_poses

import gsp_jax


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
