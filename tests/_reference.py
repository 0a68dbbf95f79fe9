"""Shared test data: the paper's printed tables and random test poses."""

import jax
import jax.numpy as jnp
import numpy as np

import gsp_jax

#: Table 2 of the paper, leg lengths in metres: rows are legs q1..q6, columns track points 1..6.
TABLE2 = np.array(
    [
        [2.2664, 2.5530, 3.2884, 3.6198, 4.1003, 4.6117],
        [2.6035, 3.0504, 3.9605, 4.2101, 4.7743, 5.2914],
        [2.5986, 2.9654, 3.7631, 3.9677, 4.3756, 4.7763],
        [2.5846, 2.9322, 3.5634, 3.7983, 4.1697, 4.5303],
        [2.2393, 2.3956, 2.6738, 3.1315, 3.3431, 3.6687],
        [2.0335, 2.0585, 2.1544, 2.6063, 2.7686, 3.0855],
    ]
)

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
