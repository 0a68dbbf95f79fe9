"""The CSV files of results: forces along a trajectory, workspace maps, tolerance maps, one
row per state with the units in each column's name."""

import csv
from pathlib import Path

import numpy as np

from ..dynamics._drives import BallScrewDrive, drive_requirements
from ..trajectories._csv import pose_columns
from ._atomic import replacing

BUILD_COLUMNS = (
    "joints_ok",
    "legs_clear",
    "max_base_joint_angle",
    "max_platform_joint_angle",
    "leg_clearance",
)


def _build_values(analysis) -> list[np.ndarray]:
    """The `BUILD_COLUMNS` of a [`ForceAnalysis`][gsp_jax.ForceAnalysis] or a workspace map."""
    return [
        np.asarray(analysis.joints_ok).ravel().astype(int),
        np.asarray(analysis.legs_clear).ravel().astype(int),
        np.max(np.asarray(analysis.base_joint_angles), axis=-1).ravel(),
        np.max(np.asarray(analysis.platform_joint_angles), axis=-1).ravel(),
        np.asarray(analysis.leg_clearance).ravel(),
    ]


def _write_columns(path: Path, header: list[str], columns: list[np.ndarray]) -> Path:
    """Rows of the 1-D ``columns`` under ``header``, atomically: integer columns (flags) as
    integers, the others as shortest round-trip floats."""

    def as_int(v):
        return str(int(v))

    def as_float(v):
        return repr(float(v))

    formats = [as_int if np.issubdtype(c.dtype, np.integer) else as_float for c in columns]
    with replacing(path, newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        # Row by row: a log of millions of rows is never held as text.
        for row in zip(*columns, strict=True):
            writer.writerow([fmt(v) for fmt, v in zip(formats, row, strict=True)])
    return path


def write_forces_csv(path, times, analysis, drive: BallScrewDrive | None = None) -> Path:
    """Write ``t, Q1..Q6, condition_number, near_singular, within_stroke`` and the
    `BUILD_COLUMNS` (flags 0/1), one row per time; with a ``drive``, also each motor's
    torque ``tau1..tau6`` (N m), speed ``omega1..omega6`` (rad/s) and current ``I1..I6`` (A).
    ``within_stroke`` is every leg within its stroke limits, ``joints_ok`` every passive joint
    within its limit, ``legs_clear`` no two legs closer than ``leg_diameter``: a force at a
    pose the machine cannot reach is no sizing case. Atomic: an existing file is replaced only
    by a complete one."""
    forces = np.asarray(analysis.forces)
    header = ["t", *[f"Q{i + 1}" for i in range(6)], "condition_number", "near_singular"]
    header += ["within_stroke", *BUILD_COLUMNS]
    columns = [np.asarray(times, dtype=float), *forces.T]
    columns.append(np.asarray(analysis.condition_number))
    columns += [np.asarray(analysis.near_singular).astype(int)]
    columns += [np.asarray(analysis.within_stroke).astype(int), *_build_values(analysis)]
    if drive is not None:
        req = drive_requirements(
            drive, analysis.forces, analysis.leg_velocities, analysis.leg_accelerations
        )
        for name, values in [("tau", req.torque), ("omega", req.speed), ("I", req.current)]:
            header += [f"{name}{i + 1}" for i in range(6)]
            columns += list(np.asarray(values).T)
    return _write_columns(Path(path), header, columns)


#: The columns of a workspace CSV after the pose's ([`pose_columns`][gsp_jax.pose_columns]).
WORKSPACE_COLUMNS = (
    "condition_number",
    "max_abs_force",
    "within_stroke",
    "near_singular",
    *BUILD_COLUMNS,
)


def write_workspace_csv(path, poses, result) -> Path:
    """Write a workspace map ([`workspace_map`][gsp_jax.workspace_map] at ``poses``, ``(..., m)``)
    as the pose columns of its parametrisation (``x, y, z`` in m, then ``psi, theta, phi`` in rad
    for Z-X-Z, ``qw, qx, qy, qz`` for a quaternion, ...: [`pose_columns`][gsp_jax.pose_columns]),
    then ``condition_number``, ``max_abs_force`` (N), ``within_stroke`` and ``near_singular`` (0/1)
    and the `BUILD_COLUMNS`, one row per pose in C order. Atomic: an existing file is replaced only
    by a complete one."""
    names = pose_columns(result.parametrisation)
    poses = np.asarray(poses)
    if poses.shape[-1] != len(names):
        raise ValueError(
            f"poses: expected (..., {len(names)}) for {result.parametrisation!r} poses, "
            f"got {poses.shape}"
        )
    columns = [*poses.reshape(-1, len(names)).T]
    columns += [np.asarray(result.condition_number).ravel()]
    columns += [np.asarray(result.max_abs_force).ravel()]
    columns += [np.asarray(result.within_stroke).ravel().astype(int)]
    columns += [np.asarray(result.near_singular).ravel().astype(int), *_build_values(result)]
    return _write_columns(Path(path), [*names, *WORKSPACE_COLUMNS], columns)


#: The columns of a tolerance CSV after the pose's: the worst case of each coordinate of the
#: pose error (m, rad), of its position and rotation (m, rad) and their RMS, the worst leg
#: force change at rest (N), then the pose's condition number and flags (0/1).
TOLERANCE_COLUMNS = (
    *(f"worst_{c}" for c in ("x", "y", "z", "rx", "ry", "rz")),
    "worst_position_error",
    "rms_position_error",
    "worst_rotation_error",
    "rms_rotation_error",
    "worst_force_change",
    "condition_number",
    "near_singular",
    "within_stroke",
)


def write_tolerance_csv(path, poses, result, parametrisation: str = "zxz") -> Path:
    """Write a tolerance map ([`tolerance_map`][gsp_jax.tolerance_map] at ``poses`` ``(..., m)``) as
    the pose columns of ``parametrisation`` and the `TOLERANCE_COLUMNS`, one row per pose in C
    order, atomically."""
    names = pose_columns(parametrisation)
    poses = np.asarray(poses)
    if poses.shape[-1] != len(names):
        raise ValueError(f"poses: expected (..., {len(names)}), got {poses.shape}")
    worst = np.concatenate([result.worst_position, result.worst_rotation], axis=-1)
    columns = [*poses.reshape(-1, len(names)).T, *worst.reshape(-1, 6).T]
    for name in TOLERANCE_COLUMNS[6:11] + ("condition_number",):
        columns.append(np.asarray(getattr(result, name), float).ravel())
    for name in ("near_singular", "within_stroke"):
        columns.append(np.asarray(getattr(result, name)).ravel().astype(int))
    return _write_columns(Path(path), [*names, *TOLERANCE_COLUMNS], columns)
