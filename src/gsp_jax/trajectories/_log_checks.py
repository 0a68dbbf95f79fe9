"""What a trajectory log's own numbers say about its units and orders: angles declared degrees
that look like radians, rate columns that contradict the poses' derivatives, and quaternion
columns whose names and contents disagree (a scalar-last log under a scalar-first header).
Judged on the numbers as printed in the file, before any conversion."""

import warnings
from pathlib import Path

import numpy as np

from ._smoothing import printed_resolution

#: The orders a log's four quaternion columns may be declared in, read in the order the
#: columns appear in the file: ``"wxyz"`` scalar first, ``"xyzw"`` scalar last (ROS).
QUATERNION_ORDERS = ("wxyz", "xyzw")

#: Beyond this mean ``|qw|`` a log's scalar column is taken for what its name says: a mean
#: below 0.5 puts the platform more than 120° from its home orientation on average, a turn no
#: hexapod makes, while the vector part of a real log's quaternion stays small.
_SCALAR_LEAST = 0.5
#: A column whose mean magnitude exceeds this behaves like a quaternion's scalar part.
_SCALAR_LIKE = 0.8
#: Windows over which a rate column's integral is compared with its pose column's change.
_WINDOWS = 20
#: Disagreement allowed beyond the printed precision's noise, as a fraction of the motion.
RATE_TOLERANCE = 0.05
#: Degrees in a radian: the factor between rates in deg/s and rad/s.
_DEGREE = float(np.degrees(1.0))


def order_columns(header: list[str], order: str | None) -> list[str]:
    """The header with the quaternion columns (and their rate columns) renamed by their
    position in the file when ``order`` is given: for ``"xyzw"`` the first of the four in the
    file is ``qx``, the last ``qw``, whatever they were called."""
    if order is None:
        return header
    if order not in QUATERNION_ORDERS:
        raise ValueError(
            f"quaternion_order: expected one of {', '.join(QUATERNION_ORDERS)}, got {order!r}"
        )
    header = list(header)
    for suffix in ("", "_dot", "_ddot"):
        cols = [f"q{c}{suffix}" for c in "wxyz"]
        at = sorted(header.index(c) for c in cols if c in header)
        if len(at) == 4:
            for position, component in zip(at, order, strict=True):
                header[position] = f"q{component}{suffix}"
    return header


def check_quaternion_order(path: Path, quaternions: np.ndarray, order: str | None) -> None:
    """``ValueError`` when the column named ``qw`` behaves like a vector part and another like
    the scalar (a scalar-last log under ``qw, qx, qy, qz``), unless the order was given."""
    if order is not None:
        return
    means = np.mean(np.abs(quaternions), axis=0)
    scalar = int(np.argmax(means[1:])) + 1
    if means[0] >= _SCALAR_LEAST or means[scalar] <= _SCALAR_LIKE:
        return
    turn = np.rad2deg(2 * np.arccos(min(means[0], 1.0)))
    name = "qw qx qy qz".split()[scalar]
    raise ValueError(
        f"{path}: column qw behaves like a vector part (mean |qw| {means[0]:.3g}: the platform "
        f"would be turned {turn:.0f} deg from its home orientation on average) and {name} like "
        f"the scalar (mean |{name}| {means[scalar]:.3g}): was it written scalar-last (x, y, z, "
        "w, as ROS writes it)? Say the order of the four columns as they stand in the file: "
        "quaternion_order='xyzw' (--quaternion-order xyzw), or 'wxyz' to read them by name"
    )


def suspect_radians(path: Path, angles: np.ndarray, names, limit: float) -> None:
    """Warn when angles declared degrees look like radians: every one within ``limit``
    (`MAX_PLAUSIBLE_TILT`) in value, a motion of under 1.6° if degrees, a real one if
    radians."""
    peaks = np.abs(angles).max(axis=0)
    if not 0 < peaks.max() <= limit:
        return
    j = int(np.argmax(peaks))
    warnings.warn(
        f"{path}: angles read as degrees, and the largest, {names[j]}, reaches only "
        f"{peaks[j]:.3g} deg; as radians it would be {np.rad2deg(peaks[j]):.0f} deg: were they "
        "radians? leave out --degrees / degrees=True (if they are degrees, the motion stays "
        f"within {limit:g} deg)",
        UserWarning,
        stacklevel=4,
    )


def _windows(n: int) -> np.ndarray:
    """Row indices bounding about `_WINDOWS` windows of a log of ``n`` rows."""
    return np.unique(np.linspace(0, n - 1, min(_WINDOWS, n - 1) + 1).round().astype(int))


def _rate_mismatch(times, values, rates, q_values, q_rates):
    """Per column: the logged rates' factor over the values' own derivative (least squares over
    windows), and whether their disagreement exceeds the printed precision's noise and
    `RATE_TOLERANCE` of the motion. ``None`` for a column that does not move beyond its
    precision."""
    dt = np.diff(times)[:, None]
    pieces = np.cumsum(dt * (rates[1:] + rates[:-1]) / 2, axis=0)
    steps = np.concatenate([np.zeros((1, rates.shape[1])), pieces])
    edges = _windows(len(times))
    change = np.diff(values[edges], axis=0)  # (K, m) the values' change per window
    integral = np.diff(steps[edges], axis=0)  # the rates' integral over it
    span = np.diff(times[edges])[:, None]
    # Trapezoid error over a window: span dt^2 max|v''| / 12, with max|v''| ~ max|Δ²v| / dt^2.
    curvature = np.abs(np.diff(rates, 2, axis=0)).max(axis=0, initial=0.0)
    noise = q_values + span * q_rates / 2 + span * curvature / 12
    moved = np.linalg.norm(change, axis=0)
    floor = 3 * np.linalg.norm(noise, axis=0)
    error = np.linalg.norm(change - integral, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.sum(integral * change, axis=0) / np.sum(change**2, axis=0)
    # Judged where either side shows a motion beyond the noise: a pose that stays put beside
    # a rate that integrates to a motion disagrees as much as the converse.
    judged = np.maximum(moved, np.linalg.norm(integral, axis=0)) > floor
    factor = np.where(moved > floor, factor, np.inf)
    return factor, judged & (error > floor + RATE_TOLERANCE * moved)


def check_rates(path: Path, times, poses, velocities, accelerations, names) -> None:
    """Warn when logged rate columns contradict what the poses say their derivatives are:
    velocities against the poses' change, accelerations against the velocities' (logged, or
    the poses' central differences). Named by column, with the factor (57.3: deg/s beside
    radians; 0: a column left at zero while the pose moves)."""
    if velocities is None and accelerations is None:
        return
    given = [b for b in (poses, velocities, accelerations) if b is not None]
    quanta = [np.atleast_1d(printed_resolution(b)) for b in given]
    # A constant column (zeros, say) does not show its decimals (printed_resolution gives the
    # coarsest step its one value fits): take the coarsest of the moving columns' steps.
    shown = [
        (np.ptp(b, axis=0) > 0) & (q > 0) & (q < 1) for b, q in zip(given, quanta, strict=True)
    ]
    steps = np.concatenate([q[m] for q, m in zip(quanta, shown, strict=True)])
    if steps.size:
        quanta = [np.where(m, q, steps.max()) for q, m in zip(quanta, shown, strict=True)]
    q_poses = quanta[0]
    pairs = []
    if velocities is not None:
        pairs.append(("_dot", poses, velocities, q_poses, quanta[1]))
    if accelerations is not None:
        if velocities is None:
            own = np.gradient(poses, times, axis=0)
            q_own = q_poses / float(np.min(np.diff(times)))
        else:
            own, q_own = velocities, quanta[1]
        pairs.append(("_ddot", own, accelerations, q_own, quanta[-1]))
    for suffix, values, rates, q_values, q_rates in pairs:
        factor, off = _rate_mismatch(times, values, rates, q_values, q_rates)
        if not off.any():
            continue
        parts = []
        for j in np.flatnonzero(off):
            col = f"{names[j]}{suffix}"
            if np.isinf(factor[j]):
                parts.append(f"{col} integrates to a motion while {names[j]} stays put")
            elif abs(factor[j]) < 1e-3:
                parts.append(f"{col} stays near zero while {names[j]} moves")
            else:
                hint = " (degrees beside radians?)" if abs(factor[j] / _DEGREE - 1) < 0.05 else ""
                hint = " (radians beside degrees?)" if abs(factor[j] * _DEGREE - 1) < 0.05 else hint
                parts.append(f"{col} is {factor[j]:.3g} times the poses' own rate{hint}")
        kind = "velocity" if suffix == "_dot" else "acceleration"
        warnings.warn(
            f"{path}: the logged {kind} columns disagree with the poses' own derivatives beyond "
            f"the printed precision: {'; '.join(parts)}. They are used as given; check their "
            "units, or leave them out for the spline's derivatives",
            UserWarning,
            stacklevel=4,
        )
