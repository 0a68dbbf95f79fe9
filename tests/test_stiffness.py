"""Cartesian stiffness from leg stiffness: the cubic configuration's closed form, and the
restoring wrench of displaced spring legs computed directly from the geometry."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import random_platform, random_poses

import gsp_jax


def _cubic(edge, height=1.0, center=(0.0, 0.0, 0.0)):
    layout = gsp_jax.CubicLayout(jnp.asarray(edge), jnp.asarray(center), jnp.asarray(height))
    template = gsp_jax.paper_platform().replace(leg_min=1e-3, leg_max=1e3)
    return gsp_jax.layout_platform(layout, template, home_z=height)


@pytest.mark.parametrize("edge", [0.8, 1.6])
@pytest.mark.parametrize("height", [0.7, 1.3])
def test_cubic_configuration_closed_form(edge, height):
    """Cube centre at P, home pose: the six legs lie on cube edges in three orthogonal
    directions, so Σ u uᵀ = 2 I; each edge line passes a/√2 from the centre and
    Σ (b × u)(b × u)ᵀ = a² diag(1/2, 1/2, 2) (about the vertical diagonal: 2a², across: a²/2);
    the couplings vanish. None of it depends on the leg length."""
    k = 2.5e6
    platform = _cubic(edge, height)
    K = gsp_jax.cartesian_stiffness(platform, jnp.array([0, 0, height, 0, 0, 0.0]), k)
    expected = k * np.diag([2, 2, 2, edge**2 / 2, edge**2 / 2, 2 * edge**2])
    np.testing.assert_allclose(K, expected, atol=1e-10 * k)


def test_offset_cube_centre_couples_translation_and_rotation():
    platform = _cubic(1.0, center=(0.0, 0.0, 0.3))
    K = gsp_jax.cartesian_stiffness(platform, jnp.array([0, 0, 1.0, 0, 0, 0.0]), 1.0)
    np.testing.assert_allclose(K[:3, :3], 2 * np.eye(3), atol=1e-12)
    assert np.max(np.abs(K[:3, 3:])) > 0.1


def _restoring_wrench(platform, rho, dx, k):
    """NumPy, from the geometry: move the platform by dx = (dp_world, dθ_body) with the legs'
    rest lengths those at rho; each leg pulls back with k (q - q0) along u."""
    R = np.asarray(gsp_jax.rotation_matrix(rho[3:]))
    A, B = np.asarray(platform.base_anchors), np.asarray(platform.platform_anchors)
    q0 = np.linalg.norm(rho[:3] + B @ R.T - A, axis=1)
    R1 = R @ np.asarray(gsp_jax.so3_exp(jnp.asarray(dx[3:])))
    arms = B @ R1.T
    legs = rho[:3] + dx[:3] + arms - A
    q = np.linalg.norm(legs, axis=1)
    forces = -(k * (q - q0))[:, None] * legs / q[:, None]
    return np.concatenate([forces.sum(0), np.cross(arms, forces).sum(0)])  # moment about P, world


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_stiffness_is_the_derivative_of_the_restoring_wrench(seed):
    platform = random_platform(seed)
    rho = np.asarray(random_poses(seed, 1)[0])
    k = np.random.default_rng(seed).uniform(1e5, 1e6, 6)
    h = 1e-6
    for frame in ("body", "world"):
        K = np.asarray(gsp_jax.cartesian_stiffness(platform, rho, k, frame=frame))
        R = np.asarray(gsp_jax.rotation_matrix(rho[3:]))
        for j in range(6):
            e = np.zeros(6)
            e[j] = h
            if frame == "world":  # a world-frame rotation is R ᵀ of it in the body frame
                e = np.concatenate([e[:3], R.T @ e[3:]])
            w = (
                _restoring_wrench(platform, rho, e, k) - _restoring_wrench(platform, rho, -e, k)
            ) / (2 * h)
            if frame == "body":
                w = np.concatenate([w[:3], R.T @ w[3:]])
            np.testing.assert_allclose(-w, K[:, j], atol=1e-6 * np.abs(K).max())
        np.testing.assert_allclose(K, K.T, atol=1e-9 * np.abs(K).max())
        assert np.linalg.eigvalsh(K).min() > 0


def test_compliance_and_bad_input(paper):
    rho = gsp_jax.paper_poses()[0]
    K = gsp_jax.cartesian_stiffness(paper, rho, 1e6)
    C = gsp_jax.cartesian_compliance(paper, rho, 1e6)
    np.testing.assert_allclose(K @ C, np.eye(6), atol=1e-9)
    np.testing.assert_allclose(gsp_jax.cartesian_stiffness(paper, rho, jnp.full(6, 1e6)), K)
    assert jax.jit(gsp_jax.cartesian_stiffness, static_argnames="frame")(paper, rho, 1e6).shape == (
        6,
        6,
    )
    with pytest.raises(ValueError, match="leg_stiffness"):
        gsp_jax.cartesian_stiffness(paper, rho, -1.0)
    with pytest.raises(ValueError, match="leg_stiffness"):
        gsp_jax.cartesian_stiffness(paper, rho, jnp.ones(5))
    with pytest.raises(ValueError, match="frame"):
        gsp_jax.cartesian_stiffness(paper, rho, 1.0, frame="tool")
