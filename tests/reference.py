"""Shared test data: the paper's printed tables and random test poses."""

import jax
import jax.numpy as jnp
import numpy as np

import gsp_jax

#: A pose of the paper's platform well inside its workspace (metres, radians).
CENTER = np.array([0.3, -0.3, 2.5, -0.3, 0.4, 0.3])


def random_poses(seed: int, num: int, *, level: int = 0, near_level: int = 0) -> jnp.ndarray:
    """Random poses around CENTER; the first ``level`` have θ = 0 exactly and the next
    ``near_level`` have |θ| <= 1e-7."""
    key_box, key_theta = jax.random.split(jax.random.key(seed))
    poses = gsp_jax.sample_poses(key_box, num, jnp.asarray(CENTER), translation=0.3, rotation=0.4)
    theta = poses[:, 4]
    theta = theta.at[:level].set(0.0)
    tiny = jax.random.uniform(key_theta, (near_level,), poses.dtype, -1e-7, 1e-7)
    theta = theta.at[level : level + near_level].set(tiny)
    return poses.at[:, 4].set(theta)


def random_platform(seed: int) -> gsp_jax.Platform:
    """A random, irregular platform with an offset centre of mass and a full inertia tensor."""
    rng = np.random.default_rng(seed)
    base = gsp_jax.semi_regular_platform(
        rng.uniform(1.5, 2.5), rng.uniform(0.8, 1.4), rng.uniform(0.1, 0.5), rng.uniform(0.1, 0.5)
    )
    principal = np.sort(rng.uniform(0.2, 1.0, 3))
    principal[2] = min(principal[2], principal[0] + principal[1] - 0.05)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return gsp_jax.Platform(
        np.asarray(base.base_anchors) + rng.normal(scale=0.05, size=(6, 3)),
        np.asarray(base.platform_anchors) + rng.normal(scale=0.05, size=(6, 3)),
        mass=rng.uniform(5.0, 50.0),
        inertia=Q @ np.diag(principal) @ Q.T,
        com=rng.normal(scale=0.1, size=3),
        leg_min=0.5,
        leg_max=6.0,
    )


def world_rates(R, t, h=1e-4):
    """ω and ε in the world frame of the rotation ``R(t)`` (a NumPy ``(3, 3)`` function of
    time) at ``t``, by central differences: ``hat(ω) = Ṙ Rᵀ``. Error ~h² (ω) and ~h² + eps/h²
    (ε): about 1e-7 relative with h = 1e-4."""

    def omega(s):
        W = (R(s + h) - R(s - h)) @ R(s).T / (2 * h)
        return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])

    return omega(t), (omega(t + h) - omega(t - h)) / (2 * h)


def build_fields(shape, *, joints_ok=None, legs_clear=None) -> dict:
    """Buildability fields of a hand-made analysis or workspace map of ``shape``: joint
    angles of 0.1 to 0.6 rad, a clearance of 0.05 m, flags as given (default all True)."""
    angles = np.broadcast_to(np.linspace(0.1, 0.6, 6), (*shape, 6))
    return dict(
        base_joint_angles=angles,
        platform_joint_angles=angles / 2,
        leg_clearance=np.full(shape, 0.05),
        joints_ok=np.ones(shape, bool) if joints_ok is None else np.asarray(joints_ok),
        legs_clear=np.ones(shape, bool) if legs_clear is None else np.asarray(legs_clear),
    )
