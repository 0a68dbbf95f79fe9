"""Square pose grids for workspace maps: tilt maps at one position, position maps in one
horizontal plane. Poses ``(x, y, z, psi, theta, phi)`` in m and radians, world frame."""

import numpy as np

from ._sweeps import orientation_grid, position_grid


def tilt_grid(position, max_tilt: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orientations at one ``position`` (m) that tilt the platform by θ in ``[0, max_tilt]``
    (radians) towards an azimuth ψ in ``[-π, π]``, with φ = -ψ so that no tilt carries a net
    twist about z (Rz(ψ) Rx(θ) Rz(-ψ) at θ = 0 is the identity).

    Returns ``(poses, psi, theta)``: poses ``(n, n, 6)`` indexed ``[i, j]`` as ``psi[i],
    theta[j]``, and the two axes, radians.
    """
    psi = np.linspace(-np.pi, np.pi, n)
    theta = np.linspace(0.0, float(max_tilt), n)
    poses = np.array(orientation_grid(position, psi, theta, [0.0]))[:, :, 0]
    poses[..., 5] = -poses[..., 3]
    return poses, psi, theta


def plane_grid(
    orientation, x_range, y_range, z: float, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions on an ``n`` x ``n`` grid over ``x_range`` x ``y_range`` (each ``(min, max)``,
    m, ends included) at height ``z`` (m), all at one ``orientation`` ``(psi, theta, phi)``
    (radians).

    Returns ``(poses, x, y)``: poses ``(n, n, 6)`` indexed ``[i, j]`` as ``x[i], y[j]``, and
    the two axes, m.
    """
    x, y = np.linspace(*x_range, n), np.linspace(*y_range, n)
    poses = np.asarray(position_grid(orientation, x, y, [z]))[:, :, 0]
    return poses, x, y
