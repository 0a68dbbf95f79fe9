"""Actuator sizing: peak and RMS force, power, speed and stroke of one trajectory's force
analysis, and what a ball-screw drive's motor or a crank's servo must deliver."""

from dataclasses import dataclass
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from ..dynamics._drives import BallScrewDrive, drive_requirements
from ..dynamics._servo import Servo, servo_requirements
from ..forces._analysis import ForceAnalysis
from ..kinematics._buildability import limits_given
from ..platform._platform import Platform, actuator_limits, leg_readings


@dataclass(frozen=True)
class DriveSizing:
    """What each leg's ball-screw motor must deliver along a trajectory (arrays ``(6,)``).

    Attributes:
        peak_torque, rms_torque: N m (RMS time-weighted, trapezoidal).
        peak_speed: rad/s.
        peak_current, rms_current: A.
        peak_voltage: max |U|, V.
        peak_electrical_power: max U I, W (the largest power drawn; regeneration is negative).
    """

    peak_torque: np.ndarray
    rms_torque: np.ndarray
    peak_speed: np.ndarray
    peak_current: np.ndarray
    rms_current: np.ndarray
    peak_voltage: np.ndarray
    peak_electrical_power: np.ndarray

    @property
    def peak_rpm(self) -> np.ndarray:
        """``peak_speed`` in revolutions per minute, ``(6,)``."""
        return self.peak_speed * 60 / (2 * np.pi)

    @property
    def requirement(self) -> str:
        """The one motor and amplifier that serve all six legs (the worst leg of each)."""
        rpm = self.peak_rpm.max()
        return (
            f"Motor requirement (one type for all six legs): continuous torque >= "
            f"{self.rms_torque.max():.4g} N m (RMS), peak torque >= "
            f"{self.peak_torque.max():.4g} N m, speed >= {rpm:.4g} rpm, peak electrical "
            f"power >= {self.peak_electrical_power.max():.4g} W; amplifier >= "
            f"{self.peak_voltage.max():.4g} V, {self.peak_current.max():.4g} A peak, "
            f"{self.rms_current.max():.4g} A continuous"
        )


@dataclass(frozen=True)
class ServoSizing:
    """What each crank's servo must deliver along a trajectory, against its torque–speed line
    (arrays ``(6,)``; see [`Servo`][gsp_jax.Servo]).

    Attributes:
        peak_torque, rms_torque: the motor's, N m (RMS time-weighted, trapezoidal).
        peak_speed: the motor's, rad/s.
        peak_line_use: max of ``|τ| / (τ_stall (1 - |ω| / ω_0))``, and ``its_time``, s: the
            servo can follow where it stays <= 1.
        stall_torque, no_load_speed: the servo's rating, N m and rad/s, ``(6,)``.
    """

    peak_torque: np.ndarray
    rms_torque: np.ndarray
    peak_speed: np.ndarray
    peak_line_use: np.ndarray
    peak_line_use_time: np.ndarray
    stall_torque: np.ndarray
    no_load_speed: np.ndarray

    @property
    def ok(self) -> bool:
        """Every sample of every leg under its servo's torque–speed line."""
        return bool(np.all(self.peak_line_use <= 1))

    @property
    def requirement(self) -> str:
        """The verdict against the rating, by the worst leg."""
        worst = int(np.argmax(self.peak_line_use))
        use = self.peak_line_use[worst]
        verdict = "within" if self.ok else "BEYOND"
        return (
            f"Servo: {verdict} its torque-speed line (worst: leg {worst + 1} at "
            f"{use:.1%} of the torque available at its speed, t = "
            f"{self.peak_line_use_time[worst]:.4g} s); needs peak torque >= "
            f"{self.peak_torque.max():.4g} N m (stall {self.stall_torque.min():.4g}), RMS "
            f"{self.rms_torque.max():.4g} N m, speed >= {self.peak_speed.max():.4g} rad/s "
            f"(no-load {self.no_load_speed.min():.4g})"
        )


@dataclass(frozen=True)
class SizingReport:
    """Per-leg requirements of one trajectory (arrays of shape ``(6,)``).

    Attributes:
        peak_force: max |Q_i|, N; ``peak_force_time``: when, s.
        rms_force: time-weighted RMS of Q_i (trapezoidal), N.
        peak_power: max |Q_i q̇_i|, W; ``peak_power_time``: when, s.
        peak_speed: max |q̇_i|, m/s.
        stroke_min, stroke_max: shortest and longest leg reading reached (length plus
            ``Platform.leg_offsets``, what the stroke limits bound), m.
        stroke_used: ``(stroke_max - stroke_min) / (leg_max - leg_min)``.
        within_stroke: the whole trajectory within ``[leg_min, leg_max]`` (bool).
        max_condition_number: the worst homogenised condition number, and ``its_time``.
        near_singular_time: total time near-singular, s.
        max_base_joint_angle, max_platform_joint_angle: largest angle each leg's base
            (platform) joint turns from its mounting axis, rad.
        joints_ok: every joint within its limit at every sample (bool).
        min_leg_clearance: least distance between two leg axes, m; ``legs_clear``: never
            below ``Platform.leg_diameter`` (bool).
        limits_given: which of ``base_joint_limit``, ``platform_joint_limit`` and
            ``leg_diameter`` the platform sets (a check it does not set passes by default,
            and the report says so).
        drive: [`DriveSizing`][gsp_jax.DriveSizing] where a drive was given, else None.
        calibrated: the platform has leg offsets: the stroke columns are readings.
        force_unit, coordinate_unit: the actuation's units of Q and q (``"N"`` and ``"m"``
            for prismatic legs, ``"N m"`` and ``"rad"`` for cranks): the peak and RMS
            "force" of a crank is its torque, its speed rad/s.
        min_actuator_authority: the least [`ForceAnalysis`][gsp_jax.ForceAnalysis]
            ``actuator_authority`` along the trajectory (1 for prismatic legs).
        reachable: every leg closes its loop at every sample (bool).
        servo: [`ServoSizing`][gsp_jax.ServoSizing] where a servo was given, else None.
    """

    peak_force: np.ndarray
    peak_force_time: np.ndarray
    rms_force: np.ndarray
    peak_power: np.ndarray
    peak_power_time: np.ndarray
    peak_speed: np.ndarray
    stroke_min: np.ndarray
    stroke_max: np.ndarray
    stroke_used: np.ndarray
    within_stroke: bool
    max_condition_number: float
    max_condition_time: float
    near_singular_time: float
    max_base_joint_angle: np.ndarray
    max_platform_joint_angle: np.ndarray
    joints_ok: bool
    min_leg_clearance: float
    legs_clear: bool
    limits_given: dict
    drive: DriveSizing | None = None
    calibrated: bool = False
    force_unit: str = "N"
    coordinate_unit: str = "m"
    min_actuator_authority: float = 1.0
    reachable: bool = True
    servo: ServoSizing | None = None

    def __str__(self) -> str:
        length = "reading" if self.calibrated else "q"  # readings: lengths plus the offsets
        f, c = self.force_unit, self.coordinate_unit
        rows = [
            (f"peak |Q| [{f}]", self.peak_force, "{:>11.4g}"),
            ("  at t [s]", self.peak_force_time, "{:>11.4g}"),
            (f"RMS Q [{f}]", self.rms_force, "{:>11.4g}"),
            ("peak |P| [W]", self.peak_power, "{:>11.4g}"),
            ("  at t [s]", self.peak_power_time, "{:>11.4g}"),
            (f"peak |q'| [{c}/s]", self.peak_speed, "{:>11.4g}"),
            (f"min {length} [{c}]", self.stroke_min, "{:>11.4f}"),
            (f"max {length} [{c}]", self.stroke_max, "{:>11.4f}"),
            ("stroke used", self.stroke_used, "{:>11.1%}"),
            ("base joint [deg]", np.rad2deg(self.max_base_joint_angle), "{:>11.1f}"),
            ("top joint [deg]", np.rad2deg(self.max_platform_joint_angle), "{:>11.1f}"),
        ]
        if self.drive is not None:
            d = self.drive
            rows += [
                ("peak |tau| [Nm]", d.peak_torque, "{:>11.4g}"),
                ("RMS tau [Nm]", d.rms_torque, "{:>11.4g}"),
                ("peak speed [rpm]", d.peak_rpm, "{:>11.4g}"),
                ("peak |I| [A]", d.peak_current, "{:>11.4g}"),
                ("RMS I [A]", d.rms_current, "{:>11.4g}"),
                ("peak |U| [V]", d.peak_voltage, "{:>11.4g}"),
                ("peak UI [W]", d.peak_electrical_power, "{:>11.4g}"),
            ]
        lines = [
            "Actuator sizing",
            " " * 19 + "".join(f"{'leg ' + str(i + 1):>11}" for i in range(6)),
        ]
        lines += [
            f"  {label:<17}" + "".join(fmt.format(v) for v in values) for label, values, fmt in rows
        ]
        lines.append(
            f"  worst condition number {self.max_condition_number:.3g} at t = "
            f"{self.max_condition_time:.4g} s; near-singular for {self.near_singular_time:.4g} s; "
            f"{'within' if self.within_stroke else 'OUTSIDE'} the stroke limits"
        )
        lines.append("  " + self._build_line())
        if c == "rad":  # a crank: how near its dead centre, and whether every rod reaches
            lines.append(
                f"  least actuator authority {self.min_actuator_authority:.3g} (1: rod along "
                "the crank's motion, 0: in line with the crank)"
                + ("" if self.reachable else "; SOME POSES OUT OF THE RODS' REACH")
            )
        if self.drive is not None:
            lines.append("  " + self.drive.requirement)
        if self.servo is not None:
            lines.append("  " + self.servo.requirement)
        if self.near_singular_time > 0:
            lines.append(
                "  WARNING: the trajectory passes near a singularity; the peaks above come from "
                "there, are set by the condition number rather than the load, and no actuator "
                "meets them: change the trajectory or the layout (gsp-jax optimise)"
            )
        return "\n".join(lines)

    def _build_line(self) -> str:
        given = self.limits_given
        if given["base_joint_limit"] or given["platform_joint_limit"]:
            joints = "joints " + ("within" if self.joints_ok else "BEYOND") + " their limits"
        else:
            joints = "no joint limits given (joint angles not judged)"
        if given["leg_diameter"]:
            legs = "legs " + ("clear" if self.legs_clear else "CLASH: closer than leg_diameter")
        else:
            legs = "no leg_diameter given (clearance not judged)"
        return f"{joints}; least leg clearance {self.min_leg_clearance:.4g} m, {legs}"


#: Rows per block of the sizing's reductions: a long log's report holds one block's
#: temporaries beside the analysis, not copies of it.
BLOCK_ROWS = 1 << 16


class _ColumnStats(NamedTuple):
    """Per column ``(6,)`` of one quantity along a trajectory: its largest and least value and
    the rows where they first occur, and its time-weighted RMS (trapezoidal; |x| at a single
    sample); `peak` and `peak_at` of |x|."""

    high: np.ndarray
    high_at: np.ndarray
    low: np.ndarray
    low_at: np.ndarray
    rms: np.ndarray

    @property
    def peak(self) -> np.ndarray:
        return np.maximum(self.high, -self.low)  # NaN propagates

    @property
    def peak_at(self) -> np.ndarray:
        """The first row of the largest |x| (on a tie of the two ends, the earlier row, as
        ``np.argmax(np.abs(x))``)."""
        tie = self.high == -self.low
        high = (self.high > -self.low) | (tie & (self.high_at < self.low_at))
        return np.where(high, self.high_at, self.low_at)


def _row_blocks(n: int):
    """Slices of at most `BLOCK_ROWS` rows covering ``range(n)``, each starting on the row the
    one before ends on, so that the trapezoid rule's pieces add up to the whole."""
    start = 0
    while True:
        stop = min(start + BLOCK_ROWS, n)
        yield slice(start, stop)
        if stop >= n:
            return
        start = stop - 1


def _first_extreme(value, at, new, new_at, better):
    """The running extreme and its row: the new block's where ``better`` (NaN wins, as in
    ``np.max``), the earlier row on a tie (as ``np.argmax``)."""
    take = better(new, value) | (np.isnan(new) & ~np.isnan(value))
    return np.where(take, new, value), np.where(take, new_at, at)


def _column_stats(t: np.ndarray, quantities) -> dict[str, _ColumnStats]:
    """`_ColumnStats` of each quantity that ``quantities(rows)`` gives for a slice of rows (a
    dict of ``(rows, 6)`` arrays), computed block by block (`_row_blocks`)."""
    duration = t[-1] - t[0]
    running = {}
    for rows in _row_blocks(len(t)):
        for name, x in quantities(rows).items():
            x = np.asarray(x, float)
            high, low = x.max(0), x.min(0)
            high_at, low_at = rows.start + x.argmax(0), rows.start + x.argmin(0)
            if duration > 0:
                square = np.trapezoid(x**2, t[rows], axis=0)
            else:  # a single sample: the RMS is |x| there
                square = x[0] ** 2 if rows.start == 0 else np.zeros_like(x[0])
            if name not in running:
                running[name] = [high, high_at, low, low_at, square]
                continue
            r = running[name]
            r[0], r[1] = _first_extreme(r[0], r[1], high, high_at, np.greater)
            r[2], r[3] = _first_extreme(r[2], r[3], low, low_at, np.less)
            r[4] = r[4] + square
    return {
        name: _ColumnStats(
            high, high_at, low, low_at, np.sqrt(square / duration if duration > 0 else square)
        )
        for name, (high, high_at, low, low_at, square) in running.items()
    }


def _drive_sizing(drive: BallScrewDrive, t, analysis: ForceAnalysis) -> DriveSizing:
    def quantities(rows):
        req = drive_requirements(
            drive,
            analysis.forces[rows],
            analysis.leg_velocities[rows],
            analysis.leg_accelerations[rows],
        )
        return {
            "torque": req.torque,
            "speed": req.speed,
            "current": req.current,
            "voltage": req.voltage,
            "power": req.electrical_power,
        }

    stats = _column_stats(t, quantities)
    return DriveSizing(
        peak_torque=stats["torque"].peak,
        rms_torque=stats["torque"].rms,
        peak_speed=stats["speed"].peak,
        peak_current=stats["current"].peak,
        rms_current=stats["current"].rms,
        peak_voltage=stats["voltage"].peak,
        peak_electrical_power=stats["power"].high,
    )


def _servo_sizing(servo: Servo, t, analysis: ForceAnalysis) -> ServoSizing:
    def quantities(rows):
        req = servo_requirements(
            servo,
            analysis.forces[rows],
            analysis.leg_velocities[rows],
            analysis.leg_accelerations[rows],
        )
        return {"torque": req.torque, "speed": req.speed, "use": req.line_use}

    stats = _column_stats(t, quantities)
    torque, speed, use = stats["torque"], stats["speed"], stats["use"]
    return ServoSizing(
        peak_torque=torque.peak,
        rms_torque=torque.rms,
        peak_speed=speed.peak,
        peak_line_use=use.high,
        peak_line_use_time=t[use.high_at],
        stall_torque=np.broadcast_to(np.asarray(servo.stall_torque, float), (6,)),
        no_load_speed=np.broadcast_to(np.asarray(servo.no_load_speed, float), (6,)),
    )


def sizing_report(
    platform: Platform,
    times,
    analysis: ForceAnalysis,
    drive: BallScrewDrive | None = None,
    servo: Servo | None = None,
) -> SizingReport:
    """Peak and RMS force, peak power and speed, stroke used and when the worst case happens,
    from a [`ForceAnalysis`][gsp_jax.ForceAnalysis] of one trajectory sampled at ``times`` ``(T,)``;
    with a ``drive``, also what its motors must deliver ([`DriveSizing`][gsp_jax.DriveSizing]),
    with a crank's ``servo``, what it must deliver against its torque–speed line
    ([`ServoSizing`][gsp_jax.ServoSizing]); exact at the samples (q̈ from the analysis, not
    differenced). Forces, speeds and strokes in the actuation's units."""
    t = np.asarray(times)
    Q = np.asarray(analysis.forces)
    if Q.ndim != 2 or Q.shape[0] != t.shape[0]:
        raise ValueError(
            f"analysis: expected one trajectory of shape ({t.shape[0]}, 6), got {Q.shape}"
        )
    lengths, speed = np.asarray(analysis.leg_lengths), np.asarray(analysis.leg_velocities)
    power = np.asarray(analysis.power)

    def quantities(rows):  # block by block: a long log's arrays are large
        readings = leg_readings(platform, jnp.asarray(lengths[rows]))
        return {"Q": Q[rows], "power": power[rows], "speed": speed[rows], "q": readings}

    stats = _column_stats(t, quantities)
    force, q = stats["Q"], stats["q"]
    cond = np.asarray(analysis.condition_number)
    dt = np.gradient(t) if len(t) > 1 else np.zeros(1)
    lo, hi = q.low, q.high
    low, high = (np.asarray(x) for x in actuator_limits(platform))
    span = high - low
    return SizingReport(
        peak_force=force.peak,
        peak_force_time=t[force.peak_at],
        rms_force=force.rms,
        peak_power=stats["power"].peak,
        peak_power_time=t[stats["power"].peak_at],
        peak_speed=stats["speed"].peak,
        stroke_min=lo,
        stroke_max=hi,
        stroke_used=(hi - lo) / span,
        within_stroke=bool(np.all(np.asarray(analysis.within_stroke))),
        max_condition_number=float(cond.max()),
        max_condition_time=float(t[cond.argmax()]),
        near_singular_time=float(np.sum(dt[np.asarray(analysis.near_singular)])),
        max_base_joint_angle=np.asarray(analysis.base_joint_angles).max(0),
        max_platform_joint_angle=np.asarray(analysis.platform_joint_angles).max(0),
        joints_ok=bool(np.all(np.asarray(analysis.joints_ok))),
        min_leg_clearance=float(np.min(np.asarray(analysis.leg_clearance))),
        legs_clear=bool(np.all(np.asarray(analysis.legs_clear))),
        limits_given=limits_given(platform),
        drive=None if drive is None else _drive_sizing(drive, t, analysis),
        calibrated=bool(np.any(np.asarray(platform.leg_offsets) != 0)),
        force_unit=platform.actuation.force_unit,
        coordinate_unit=platform.actuation.coordinate_unit,
        min_actuator_authority=float(np.min(np.asarray(analysis.actuator_authority))),
        reachable=bool(np.all(np.asarray(analysis.reachable))),
        servo=None if servo is None else _servo_sizing(servo, t, analysis),
    )
