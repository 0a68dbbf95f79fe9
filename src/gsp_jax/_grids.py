"""Square pose grids for workspace maps: tilt maps at one position, position maps in one
horizontal plane. Positions in m (world frame), orientations in any parametrisation
(:mod:`gsp_jax._parametrisations`), radians."""

import jax
import jax.numpy as jnp
import numpy as np

from ._parametrisations import Parametrisation, check_parametrisation, convert_pose
from ._sweeps import orientation_grid, position_grid


def tilt_grid(
    position, max_tilt: float, n: int, *, parametrisation: Parametrisation = "zxz"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orientations at one ``position`` (m) that tilt the platform by θ in ``[0, max_tilt]``
    (radians) towards an azimuth ψ in ``[-π, π]``: ``Rz(ψ) Rx(θ) Rz(-ψ)``, so that no tilt
    carries a net twist about z (at θ = 0 it is the identity).

    In Z-X-Z these are the angles ``(ψ, θ, -ψ)``; in another ``parametrisation`` the same
    rotations' coordinates (principal branch, :func:`gsp_jax.coordinates_from_rotation`).

    Returns ``(poses, psi, theta)``: poses ``(n, n, m)`` indexed ``[i, j]`` as ``psi[i],
    theta[j]``, and the two axes, radians.
    """
    check_parametrisation(parametrisation)
    psi = np.linspace(-np.pi, np.pi, n)
    theta = np.linspace(0.0, float(max_tilt), n)
    poses = np.array(orientation_grid(position, psi, theta, [0.0]))[:, :, 0]
    poses[..., 5] = -poses[..., 3]
    if parametrisation == "zxz":
        return poses, psi, theta
    converted = jax.vmap(lambda pose: convert_pose(pose, "zxz", parametrisation))
    return np.asarray(converted(jnp.asarray(poses.reshape(-1, 6)))).reshape(n, n, -1), psi, theta


def plane_grid(
    orientation, x_range, y_range, z: float, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions on an ``n`` x ``n`` grid over ``x_range`` x ``y_range`` (each ``(min, max)``,
    m, ends included) at height ``z`` (m), all at one ``orientation``: its coordinates in any
    parametrisation (``(psi, theta, phi)`` for Z-X-Z, radians; four for a quaternion, ...).

    Returns ``(poses, x, y)``: poses ``(n, n, 3 + len(orientation))`` indexed ``[i, j]`` as
    ``x[i], y[j]``, and the two axes, m.
    """
    x, y = np.linspace(*x_range, n), np.linspace(*y_range, n)
    poses = np.asarray(position_grid(orientation, x, y, [z]))[:, :, 0]
    return poses, x, y
