"""Square pose grids for workspace maps: tilt maps at one position, position maps in one
horizontal plane. Positions in m (world frame), orientations in any parametrisation
([`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]), radians."""

import jax
import jax.numpy as jnp
import numpy as np

from ..poses._parametrisations import Parametrisation, check_parametrisation, convert_pose
from ._sweeps import orientation_grid, position_grid


def tilt_grid(
    position, max_tilt: float, n: int, *, parametrisation: Parametrisation = "zxz"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orientations at one ``position`` (m) that tilt the platform by θ in ``[0, max_tilt]``
    (radians) towards an azimuth ψ in ``[-π, π]``: ``Rz(ψ) Rx(θ) Rz(-ψ)``, so that no tilt
    carries a net twist about z (at θ = 0 it is the identity).

    In Z-X-Z these are the angles ``(ψ, θ, -ψ)``; in another ``parametrisation`` the same
    rotations' coordinates (principal branch,
    [`coordinates_from_rotation`][gsp_jax.coordinates_from_rotation]).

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


#: Azimuths of the tilted orientations of [`workspace_box`][gsp_jax.workspace_box].
BOX_AZIMUTHS = 6


def workspace_box(
    x_range,
    y_range,
    z_range,
    max_tilt: float = 0.0,
    n: int = 5,
    *,
    parametrisation: Parametrisation = "zxz",
) -> np.ndarray:
    """A box of positions × tilts as a pose set, for the design objective's workspace term and
    [`workspace_map`][gsp_jax.workspace_map]: positions on an ``n`` per axis grid over ``x_range`` ×
    ``y_range`` × ``z_range`` (each ``(min, max)``, m, world frame, ends included; an axis with
    ``min == max`` has one point), each held level and, where ``max_tilt > 0`` (rad), tilted by
    ``max_tilt`` towards `BOX_AZIMUTHS` azimuths evenly spaced from 0 (no twist about z,
    as in [`tilt_grid`][gsp_jax.tilt_grid]).

    Returns ``(n_x n_y n_z (1 + 6), m)`` poses in ``parametrisation``, the positions in the
    outer loop.
    """
    check_parametrisation(parametrisation)
    if n < 1:
        raise ValueError(f"n: points per axis, at least 1, got {n}")
    if not 0 <= max_tilt < np.pi / 2:
        raise ValueError(f"max_tilt: a tilt in [0, pi/2) rad, got {max_tilt}")
    axes = []
    for name, bounds in [("x_range", x_range), ("y_range", y_range), ("z_range", z_range)]:
        low, high = (float(v) for v in bounds)
        if not (np.isfinite(low) and np.isfinite(high) and low <= high):
            raise ValueError(f"{name}: expected (min, max) with min <= max, m; got {bounds}")
        axes.append(np.linspace(low, high, n) if high > low else np.array([low]))
    positions = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    angles = [(0.0, 0.0, 0.0)]
    if max_tilt > 0:
        azimuths = 2 * np.pi * np.arange(BOX_AZIMUTHS) / BOX_AZIMUTHS
        angles += [(a, float(max_tilt), -a) for a in azimuths]
    angles = np.asarray(angles)
    poses = np.concatenate(
        [np.repeat(positions, len(angles), 0), np.tile(angles, (len(positions), 1))], -1
    )
    if parametrisation == "zxz":
        return poses
    converted = jax.vmap(lambda pose: convert_pose(pose, "zxz", parametrisation))
    return np.asarray(converted(jnp.asarray(poses)))
