"""Calibration measurement files: measured poses (or positions) with the six leg readings.

A measurement CSV has a header row naming ``x, y, z`` (m), optionally the orientation in one
parametrisation (``psi, theta, phi`` for Z-X-Z, ``roll, pitch, yaw``, ``qw, qx, qy, qz`` or
``rx, ry, rz``: the trajectory files' columns, radians unless ``degrees``) and ``q1 .. q6``,
the leg encoders' readings (m). Without orientation columns the instrument measured
positions only (of the calibration target). Other columns are ignored; blank rows skipped.
"""

import csv
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..io._atomic import replacing
from ..trajectories._csv import (
    ORIENTATION_COLUMNS,
    check_unit,
    pose_columns,
    read_rows,
    suspect_degrees,
)

READING_COLUMNS = tuple(f"q{i + 1}" for i in range(6))


class Measurements(NamedTuple):
    """A measurement CSV as read by [`read_measurements`][gsp_jax.read_measurements].

    Attributes:
        poses: ``(K, m)``: ``x, y, z`` (m) and the orientation in ``parametrisation``
            (radians), or ``(K, 3)`` positions alone.
        readings: ``(K, 6)`` leg readings, m.
        parametrisation: of the orientation columns (``"zxz"`` where there are none).
        positions_only: no orientation columns.
        lines: each row's line in the file.
    """

    poses: np.ndarray
    readings: np.ndarray
    parametrisation: str
    positions_only: bool
    lines: np.ndarray


def read_measurements(path, *, degrees: bool = False) -> Measurements:
    """Read a measurement CSV (see the module); ``ValueError`` naming the file, and the row
    and column where it applies, for a missing column, a cell that is not a number, a NaN, a
    quaternion of other than unit norm; warns where radians look like degrees."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            header = [h.strip() for h in next(reader, [])]
            named = [k for k, cols in ORIENTATION_COLUMNS.items() if any(c in header for c in cols)]
            if len(named) > 1:
                raise ValueError(
                    f"{path}: orientation columns of {len(named)} parametrisations "
                    f"({', '.join(named)}): keep one set"
                )
            parametrisation = named[0] if named else "zxz"
            orientation = ORIENTATION_COLUMNS[parametrisation] if named else ()
            names = ["x", "y", "z", *orientation, *READING_COLUMNS]
            missing = [c for c in names if c not in header]
            if missing:
                raise ValueError(
                    f"{path}: missing column(s) {', '.join(missing)}; header is {header} "
                    "(expected x, y, z, optionally the orientation, and q1 .. q6)"
                )
            repeated = sorted({h for h in names if header.count(h) > 1})
            if repeated:
                raise ValueError(f"{path}: column(s) {', '.join(repeated)} appear more than once")
            data, lines = read_rows(path, reader, header, names)
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ValueError(f"{path}: cannot read ({err})") from None
    if len(data) == 0:
        raise ValueError(f"{path}: no rows of data")
    bad = np.argwhere(~np.isfinite(data))
    if len(bad):
        r, j = bad[0]
        raise ValueError(f"{path}: row {lines[r]}, column {names[j]}: NaN or inf")
    size = 3 + len(orientation)
    poses, readings = data[:, :size], data[:, size:]
    if parametrisation == "quaternion" and named:
        if degrees:
            raise ValueError(f"{path}: degrees: a quaternion has no angles to convert")
        check_unit(path, poses[:, 3:], lines)
    elif named and degrees:
        poses = np.column_stack([poses[:, :3], np.deg2rad(poses[:, 3:])])
    elif named:
        suspect_degrees(path, poses[:, 3:], orientation)
    return Measurements(poses, readings, parametrisation, not named, lines)


def write_poses_csv(path, poses, parametrisation: str = "zxz") -> Path:
    """Write poses ``(K, m)`` under their columns ([`pose_columns`][gsp_jax.pose_columns]), m and
    rad, shortest round-trip floats, atomically: the file a measurement campaign fills in (add the
    measured pose and ``q1 .. q6``)."""
    names = pose_columns(parametrisation)
    poses = np.asarray(poses, float)
    if poses.ndim != 2 or poses.shape[1] != len(names):
        raise ValueError(f"poses: expected (K, {len(names)}), got {poses.shape}")
    path = Path(path)
    with replacing(path, newline="") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        for row in poses:
            writer.writerow([repr(float(v)) for v in row])
    return path
