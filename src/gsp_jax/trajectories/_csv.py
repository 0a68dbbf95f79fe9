"""Trajectory logs read from CSV: the header's columns (``t``, the position, the orientation
in one parametrisation, optional rate columns), the units checked against the data (degrees,
quaternion norms, implausible tilts), rows read in blocks so a long log runs in bounded
memory, and the log's spline ([`trajectory_from_csv`][gsp_jax.trajectory_from_csv])."""

import csv
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..poses._parametrisations import check_parametrisation
from ._log_checks import (
    check_quaternion_order,
    check_rates,
    order_columns,
    suspect_radians,
)
from ._splines import Spline, fit_spline

#: The orientation columns of a trajectory CSV, by parametrisation (see
#: [`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]); a file names exactly one set.
ORIENTATION_COLUMNS = {
    "zxz": ("psi", "theta", "phi"),
    "xyz": ("roll", "pitch", "yaw"),
    "quaternion": ("qw", "qx", "qy", "qz"),
    "rotvec": ("rx", "ry", "rz"),
}


#: Column names for the parametrisations a CSV file is not read in: Z-Y-X as yaw, pitch, roll
#: (read back as roll-pitch-yaw, the same rotation), a matrix's entries row by row.
_WRITTEN_COLUMNS = {
    "zyx": ("yaw", "pitch", "roll"),
    "matrix": tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)),
}


def pose_columns(parametrisation: str) -> tuple[str, ...]:
    """``x, y, z`` and the orientation columns of a CSV in ``parametrisation``: the ones
    [`read_trajectory`][gsp_jax.read_trajectory] reads (`ORIENTATION_COLUMNS`), or for Z-Y-X ``yaw,
    pitch, roll`` (which it reads back as roll-pitch-yaw: the same rotation) and for a matrix ``r11,
    r12, ..., r33`` (row by row; written, not read)."""
    check_parametrisation(parametrisation)
    names = ORIENTATION_COLUMNS.get(parametrisation) or _WRITTEN_COLUMNS[parametrisation]
    return ("x", "y", "z", *names)


#: The optional rate columns of a trajectory CSV: each pose column's name with this suffix,
#: for its velocity and its acceleration.
RATE_SUFFIXES = {"velocities": "_dot", "accelerations": "_ddot"}
#: Largest ``|‖q‖ - 1|`` of a logged quaternion: a unit quaternion printed to 3 decimals is
#: within 2e-3; a column that is not a quaternion at all is far outside.
QUATERNION_NORM_TOLERANCE = 0.02
#: Orientation coordinates that tilt the plate (the others turn it about z).
TILT_COORDINATES = ("theta", "roll", "pitch", "rx", "ry")
#: Largest |theta| (rad) not suspected of being degrees read as radians. A Gough–Stewart
#: platform tilts its plate by at most ~60° (1.05 rad) before legs hit their stroke or
#: joint limits or the platform nears singularity; past 90° the plate would face sideways.
#: 1.6 rad (92°) is therefore beyond any real tilt, while a tilt logged in degrees exceeds it
#: as soon as it reaches 1.6°. psi and phi (turns about z) legitimately reach ±π, so they are
#: judged only against 2π (roll and pitch are tilts, yaw a turn about z; likewise the
#: rotation vector's rx, ry and rz).
MAX_PLAUSIBLE_TILT = 1.6


class TrajectoryLog(NamedTuple):
    """A trajectory CSV as read by [`read_trajectory`][gsp_jax.read_trajectory].

    Attributes:
        times: ``(n,)`` s.
        poses: ``(n, m)``: ``x, y, z`` (m) and the orientation coordinates in the file's
            ``parametrisation`` (radians, converted from degrees if asked).
        velocities, accelerations: the logged rates of those coordinates ``(n, m)``, or None
            where the file has no such columns.
        parametrisation: ``"zxz"``, ``"xyz"``, ``"quaternion"`` or ``"rotvec"``, from the
            header.
        columns: the pose's column names in the order of ``poses``.
    """

    times: np.ndarray
    poses: np.ndarray
    velocities: np.ndarray | None
    accelerations: np.ndarray | None
    parametrisation: str
    columns: tuple[str, ...]


def _read_table(
    path, *, degrees: bool, rates: bool, quaternion_order: str | None = None
) -> TrajectoryLog:
    """The one reader behind the trajectory readers. Rows are numbered as lines of the file
    (the header is row 1)."""
    path = Path(path)
    try:
        # utf-8-sig: Excel's "CSV UTF-8" export starts with a byte-order mark, which would
        # otherwise become part of the first column's name.
        with path.open(newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            header = [h.strip() for h in next(reader, [])]
            parametrisation, names, groups = _columns(path, header, rates)
            if degrees and parametrisation == "quaternion":
                raise ValueError(f"{path}: degrees: a quaternion log has no angles to convert")
            if quaternion_order is not None and parametrisation != "quaternion":
                raise ValueError(
                    f"{path}: quaternion_order: the log's orientation is {parametrisation!r} "
                    "(no quaternion columns)"
                )
            header = order_columns(header, quaternion_order)
            data, lines = read_rows(path, reader, header, names)
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ValueError(f"{path}: cannot read ({err})") from None
    if len(data) < 2:
        raise ValueError(f"{path}: need at least two rows of data, got {len(data)}")
    bad = np.argwhere(~np.isfinite(data))
    if len(bad):
        r, j = bad[0]
        raise ValueError(f"{path}: row {lines[r]}, column {names[j]}: NaN or inf")
    steps = np.diff(data[:, 0])
    if np.any(steps <= 0):
        r = int(np.flatnonzero(steps <= 0)[0]) + 1
        kind = "repeated" if steps[r - 1] == 0 else "decreasing"
        raise ValueError(
            f"{path}: row {lines[r]}: time {data[r, 0]} is {kind} (times must increase strictly)"
        )
    size = 3 + len(ORIENTATION_COLUMNS[parametrisation])
    poses = data[:, 1 : 1 + size]
    angle_names = names[4 : 1 + size]
    if parametrisation == "quaternion":
        check_unit(path, poses[:, 3:], lines)
        check_quaternion_order(path, poses[:, 3:], quaternion_order)
    elif degrees:
        suspect_radians(path, poses[:, 3:], angle_names, MAX_PLAUSIBLE_TILT)
    else:
        suspect_degrees(path, poses[:, 3:], angle_names)
    blocks = [poses] + [data[:, groups[g]] if g in groups else None for g in RATE_SUFFIXES]
    check_rates(path, data[:, 0], *blocks, names[1 : 1 + size])
    if degrees:  # angles, angular rates and accelerations: degrees to radians
        blocks = [
            b if b is None else np.column_stack([b[:, :3], np.deg2rad(b[:, 3:])]) for b in blocks
        ]
    return TrajectoryLog(data[:, 0], *blocks, parametrisation, tuple(names[1 : 1 + size]))


def _columns(path: Path, header: list[str], rates: bool) -> tuple[str, list[str], dict]:
    """The file's parametrisation, the columns to read in order (the pose's, then the rate
    groups present), and the slice of each rate group among them; ``ValueError`` for a
    repeated, missing or partial column, or orientation columns of two parametrisations."""
    repeated = sorted({h for h in header if h and header.count(h) > 1})
    if repeated:
        raise ValueError(
            f"{path}: column(s) {', '.join(repeated)} appear more than once in the header; "
            "which one holds the data is ambiguous"
        )
    named = [k for k, cols in ORIENTATION_COLUMNS.items() if any(c in header for c in cols)]
    if len(named) > 1:
        found = [c for k in named for c in ORIENTATION_COLUMNS[k] if c in header]
        raise ValueError(
            f"{path}: orientation columns of {len(named)} parametrisations ({', '.join(found)}): "
            "a mixture is ambiguous; keep one set of "
            + " | ".join(", ".join(c) for c in ORIENTATION_COLUMNS.values())
        )
    parametrisation = named[0] if named else "zxz"
    pose = ("t", "x", "y", "z", *ORIENTATION_COLUMNS[parametrisation])
    missing = [c for c in pose if c not in header]
    if missing:
        options = (
            ""
            if named
            else (
                "; the orientation is one of "
                + " | ".join(", ".join(c) for c in ORIENTATION_COLUMNS.values())
            )
        )
        raise ValueError(
            f"{path}: missing column(s) {', '.join(missing)}; header is {header}{options}"
        )
    names = list(pose)
    groups = {}
    for group, suffix in RATE_SUFFIXES.items() if rates else ():
        columns = [f"{c}{suffix}" for c in pose[1:]]
        present = [c for c in columns if c in header]
        if present and len(present) < len(columns):
            absent = [c for c in columns if c not in header]
            raise ValueError(
                f"{path}: the {group} columns come all {len(columns)} or none: "
                f"{', '.join(present)} given, missing column(s) {', '.join(absent)}"
            )
        if present:
            groups[group] = slice(len(names), len(names) + len(columns))
            names += columns
    return parametrisation, names, groups


def check_unit(path: Path, quaternions: np.ndarray, lines: np.ndarray) -> None:
    """``ValueError`` naming the first row whose quaternion is not of unit norm."""
    error = np.abs(np.linalg.norm(quaternions, axis=1) - 1)
    if np.any(error > QUATERNION_NORM_TOLERANCE):
        r = int(np.argmax(error > QUATERNION_NORM_TOLERANCE))
        raise ValueError(
            f"{path}: row {lines[r]}: quaternion (qw, qx, qy, qz) of norm "
            f"{np.linalg.norm(quaternions[r]):.4g}, not a unit quaternion (tolerance "
            f"{QUATERNION_NORM_TOLERANCE:g})"
        )


#: Rows converted per block while reading: the cells of a block are the only strings held.
READ_BLOCK = 1 << 16


def read_rows(path: Path, reader, header, names) -> tuple[np.ndarray, np.ndarray]:
    """The numbers of the named columns in every non-blank row, ``(rows, len(names))``, and
    each row's line in the file; converted block by block, so that memory holds floats rather
    than a million rows of strings. ``ValueError`` naming the row and column otherwise."""
    index = [header.index(c) for c in names]
    blocks, line_blocks = [], []
    block, block_lines = np.empty((READ_BLOCK, len(names))), np.empty(READ_BLOCK, np.int64)
    filled = 0
    for row in reader:
        if not any(c.strip() for c in row):
            continue
        line = reader.line_num
        if any(cell.strip() for cell in row[len(header) :]):
            raise ValueError(
                f"{path}: row {line}: {len(row)} cells but the header names {len(header)} "
                "columns (cells without a column name: a comma too many, or one missing in "
                "the header?)"
            )
        for j, col in enumerate(index):
            try:
                block[filled, j] = float(row[col])
            except (ValueError, IndexError):
                cell = row[col] if col < len(row) else "(missing)"
                raise ValueError(
                    f"{path}: row {line}, column {names[j]}: not a number: {cell!r}"
                ) from None
        block_lines[filled] = line
        filled += 1
        if filled == READ_BLOCK:
            blocks.append(block)
            line_blocks.append(block_lines)
            block, block_lines = np.empty_like(block), np.empty_like(block_lines)
            filled = 0
    blocks.append(block[:filled])
    line_blocks.append(block_lines[:filled])
    return np.concatenate(blocks), np.concatenate(line_blocks)


def suspect_degrees(path: Path, angles: np.ndarray, names) -> None:
    """Warn when angles declared radians look like degrees: a tilt (theta, roll, pitch, rx,
    ry) beyond any real tilt ([`MAX_PLAUSIBLE_TILT`][gsp_jax.MAX_PLAUSIBLE_TILT]) or a turn about z
    beyond a full turn."""
    peaks = np.abs(angles).max(axis=0)
    tilts = TILT_COORDINATES
    limits = np.array([MAX_PLAUSIBLE_TILT if n in tilts else 2 * np.pi for n in names])
    if not np.any(peaks > limits):
        return
    j = int(np.argmax(peaks / limits))
    name, peak = names[j], float(peaks[j])
    why = "a full turn" if names[j] not in tilts else f"any real tilt ({MAX_PLAUSIBLE_TILT:g} rad)"
    if peaks.max() <= 360:
        advice = "were they degrees? use --degrees / degrees=True"
    else:
        advice = "beyond +-360 they are not degrees either: check the angle columns' units"
    warnings.warn(
        f"{path}: angles read as radians, and {name} reaches {peak:.3g} rad "
        f"({np.rad2deg(peak):.0f} deg), beyond {why}: {advice}",
        UserWarning,
        stacklevel=4,
    )


def read_trajectory(
    path, *, degrees: bool = False, quaternion_order: str | None = None
) -> TrajectoryLog:
    """Read a trajectory CSV with a header row: ``t, x, y, z`` and the orientation in one
    parametrisation, read from the header: ``psi, theta, phi`` (the paper's Z-X-Z, "zxz"),
    ``roll, pitch, yaw`` (about the fixed X, Y, Z axes, "xyz"), ``qw, qx, qy, qz`` (a unit
    quaternion) or ``rx, ry, rz`` (a rotation vector). A header naming two sets is refused.

    Optional rate columns, each group all or none: the velocities ``x_dot, ..., <c>_dot`` and
    accelerations ``x_ddot, ..., <c>_ddot`` of the same coordinates (their time derivatives,
    not the angular velocity), logged ones to use instead of a spline's derivatives.

    Angles (and their rates) in radians, or degrees with ``degrees=True`` (converted to
    radians; refused for quaternions). Columns may come in any order; extra columns are
    ignored; a UTF-8 byte-order mark (Excel) is accepted. Raises ``ValueError`` naming the
    file, the row (its line in the file) or the column for a missing or repeated column, a
    non-number, NaN, a row with more cells than the header names, times that do not increase
    strictly or a quaternion whose norm is not 1 (within
    [`QUATERNION_NORM_TOLERANCE`][gsp_jax.QUATERNION_NORM_TOLERANCE]). Warns when radians were
    declared but the angles look like degrees (a tilt beyond
    [`MAX_PLAUSIBLE_TILT`][gsp_jax.MAX_PLAUSIBLE_TILT] or a turn beyond 2π), when degrees were
    declared but every angle is within that value (radians?), and when logged rate columns
    contradict the poses' own derivatives beyond the printed precision (naming the columns and
    the factor: 57.3 for deg/s beside radians, 0 for a column left at zero).

    A quaternion log is read by its column names, unless ``quaternion_order`` (``"wxyz"`` or
    ``"xyzw"``) says what the four columns hold in the order they stand in the file; a log
    whose ``qw`` column behaves like a vector part and another like the scalar (written
    scalar-last under a scalar-first header) is refused without one.

    Returns:
        a [`TrajectoryLog`][gsp_jax.TrajectoryLog]; pass its ``parametrisation`` on to
        [`trajectory_forces`][gsp_jax.trajectory_forces] or
        [`force_analysis`][gsp_jax.force_analysis].
    """
    return _read_table(path, degrees=degrees, rates=True, quaternion_order=quaternion_order)


def _zxz_only(log: TrajectoryLog, path, reader: str) -> TrajectoryLog:
    if log.parametrisation != "zxz":
        raise ValueError(
            f"{path}: its orientation columns ({', '.join(log.columns[3:])}) are not the "
            f"paper's psi, theta, phi, which {reader} returns; read it with "
            "gsp_jax.read_trajectory, whose result names its parametrisation"
        )
    return log


def read_trajectory_csv(path, *, degrees: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Read ``t, x, y, z, psi, theta, phi`` from a CSV file with a header row.

    Angles are in radians, or degrees with ``degrees=True`` (converted to radians). Columns may
    come in any order; extra columns are ignored (the rate columns too: see
    [`read_trajectory_rates`][gsp_jax.read_trajectory_rates]); a UTF-8 byte-order mark (Excel) is
    accepted. Raises ``ValueError`` naming the file, the row (its line in the file) or the column
    for a missing or repeated column, a non-number, NaN, a row with more cells than the header
    names, or times that do not increase strictly. Warns when radians were declared but the angles
    look like degrees: theta beyond 1.6 rad (no platform tilts that far; see
    [`MAX_PLAUSIBLE_TILT`][gsp_jax.MAX_PLAUSIBLE_TILT]) or psi/phi beyond 2π.

    Files in another parametrisation (``roll, pitch, yaw``, ...) raise ``ValueError``: read
    them with [`read_trajectory`][gsp_jax.read_trajectory].

    Returns:
        ``(t, poses)``: shapes ``(n,)`` and ``(n, 6)``, seconds, metres and radians.
    """
    log = _read_table(path, degrees=degrees, rates=False)
    return _zxz_only(log, path, "read_trajectory_csv")[:2]


def read_trajectory_rates(path, *, degrees: bool = False):
    """[`read_trajectory_csv`][gsp_jax.read_trajectory_csv] with the optional rate columns:
    velocities ``x_dot, y_dot, z_dot, psi_dot, theta_dot, phi_dot`` and accelerations ``x_ddot, ...,
    phi_ddot``.

    Each group comes all six or none (a partial group raises ``ValueError`` naming the missing
    columns); they are the rates of the pose coordinates (Euler-angle rates, not the angular
    velocity), m/s and rad/s (m/s², rad/s²), or degrees/s and degrees/s² with ``degrees=True``
    (converted to radians like the angles). Given rates are measured ones, to be used instead
    of a spline's derivatives of the poses.

    Returns:
        ``(t, poses, velocities, accelerations)``: ``(n,)``, ``(n, 6)`` and ``(n, 6)`` or None
        where the file has no such columns; seconds, metres and radians. Z-X-Z files only,
        like [`read_trajectory_csv`][gsp_jax.read_trajectory_csv].
    """
    return _zxz_only(_read_table(path, degrees=degrees, rates=True), path, "read_trajectory_rates")[
        :4
    ]


def trajectory_from_csv(path, *, degrees: bool = False) -> Spline:
    """A natural C² spline through the samples of a trajectory CSV.

    See [`read_trajectory_csv`][gsp_jax.read_trajectory_csv] for the format and the checks (Z-X-Z
    files; another parametrisation: ``fit_spline`` of [`read_trajectory`][gsp_jax.read_trajectory]'s
    poses, in its
        coordinates).
    """
    t, poses = read_trajectory_csv(path, degrees=degrees)
    return fit_spline(t, poses, boundary="natural")
