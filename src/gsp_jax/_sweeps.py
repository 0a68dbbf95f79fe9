"""Sweeps: forces and singularity margins over batches of states, trajectories, platforms and
workspace grids, and the actuator sizing report.

Batches are flattened, sharded over all devices (see :mod:`gsp_jax._sharding`), solved by one
compiled kernel per shape, and reshaped back.
"""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from ._actuators import BallScrewDrive, drive_requirements
from ._dynamics import (
    STANDARD_GRAVITY,
    ForceAnalysis,
    JointFriction,
    _batch_inputs,
    _batched,
    force_analysis,
)
from ._kinematics import NEAR_SINGULAR_CONDITION
from ._legs import Legs
from ._platform import Platform
from ._trajectory import Spline, dense_times, sample_spline


def stack_platforms(platforms) -> Platform:
    """One Platform whose fields have a leading axis, from a sequence of platforms."""
    platforms = list(platforms)
    if not platforms:
        raise ValueError("stack_platforms: no platforms given")
    return jax.tree_util.tree_map(lambda *x: jnp.stack(x), *platforms)


def platform_sweep(
    platforms: Platform,
    rho,
    rho_dot,
    rho_ddot,
    *,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    threshold: float = NEAR_SINGULAR_CONDITION,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
) -> ForceAnalysis:
    """:func:`gsp_jax.force_analysis` for each platform of a batch (leading axis P, e.g. from
    :func:`stack_platforms`) on the same states ``(..., 6)``: results ``(P, ...)``."""
    if platforms.base_anchors.ndim != 3:
        raise ValueError(
            "platforms: expected fields with a leading platform axis (base_anchors (P, 6, 3)), "
            f"got base_anchors {platforms.base_anchors.shape}; see stack_platforms"
        )
    args = _batch_inputs(rho, rho_dot, rho_ddot, external_wrench, gravity, "twist", finite=False)
    threshold = jnp.asarray(threshold, args[0].dtype)
    return _batched(
        platforms,
        *args,
        threshold,
        method="twist",
        analysis=True,
        platform_axis=True,
        friction=friction,
        legs=legs,
    )


def sweep(
    platform: Platform,
    rho,
    rho_dot,
    rho_ddot,
    *,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    threshold: float = NEAR_SINGULAR_CONDITION,
    chunk_size: int = 1 << 16,
    progress: bool = False,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
) -> ForceAnalysis:
    """:func:`gsp_jax.force_analysis` in chunks of ``chunk_size`` states, with a progress bar.

    For batches too large for one call (memory) or long enough to want a progress bar. The last
    chunk is padded to full size, so the kernel compiles once. ``external_wrench`` is one
    wrench for all states; ``friction`` and ``legs`` as in :func:`gsp_jax.actuator_forces`.
    """
    rho, rho_dot, rho_ddot = (np.asarray(x) for x in (rho, rho_dot, rho_ddot))
    batch_shape = rho.shape[:-1]
    flat = [x.reshape(-1, 6) for x in (rho, rho_dot, rho_ddot)]
    size = flat[0].shape[0]
    chunk_size = min(chunk_size, size)
    results = []
    for start in tqdm(
        range(0, size, chunk_size), disable=not progress, desc="states", unit="chunk"
    ):
        chunk = [x[start : start + chunk_size] for x in flat]
        n = chunk[0].shape[0]
        if n < chunk_size:
            chunk = [np.concatenate([x, np.repeat(x[-1:], chunk_size - n, 0)]) for x in chunk]
        out = force_analysis(
            platform,
            *chunk,
            external_wrench=external_wrench,
            gravity=gravity,
            threshold=threshold,
            friction=friction,
            legs=legs,
        )
        results.append(jax.tree_util.tree_map(lambda x, n=n: np.asarray(x)[:n], out))
    joined = jax.tree_util.tree_map(lambda *x: np.concatenate(x), *results)
    return jax.tree_util.tree_map(lambda x: x.reshape(*batch_shape, *x.shape[1:]), joined)


def position_grid(orientation, x, y, z) -> jnp.ndarray:
    """Poses on a grid of positions at one orientation ``(psi, theta, phi)`` (radians):
    shape ``(len(x), len(y), len(z), 6)``, indexed ``[i, j, k]`` as ``x[i], y[j], z[k]``."""
    X, Y, Z = jnp.meshgrid(jnp.asarray(x), jnp.asarray(y), jnp.asarray(z), indexing="ij")
    angles = jnp.broadcast_to(jnp.asarray(orientation, X.dtype), (*X.shape, 3))
    return jnp.concatenate([jnp.stack([X, Y, Z], -1), angles], -1)


def orientation_grid(position, psi, theta, phi) -> jnp.ndarray:
    """Poses on a grid of Euler angles (radians) at one position: ``(len(psi), len(theta),
    len(phi), 6)``."""
    A, B, C = jnp.meshgrid(jnp.asarray(psi), jnp.asarray(theta), jnp.asarray(phi), indexing="ij")
    p = jnp.broadcast_to(jnp.asarray(position, A.dtype), (*A.shape, 3))
    return jnp.concatenate([p, jnp.stack([A, B, C], -1)], -1)


@dataclass(frozen=True)
class WorkspaceMap:
    """Static singularity and force map over a grid of poses ``(...)``.

    Attributes:
        poses: ``(..., 6)``.
        condition_number: homogenised, ``(...)``.
        max_abs_force: largest |Q_i| holding the platform still under gravity and the wrench, N.
        within_stroke, near_singular: flags, ``(...)``.
    """

    poses: np.ndarray
    condition_number: np.ndarray
    max_abs_force: np.ndarray
    within_stroke: np.ndarray
    near_singular: np.ndarray


def workspace_map(
    platform: Platform,
    poses,
    *,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    threshold: float = NEAR_SINGULAR_CONDITION,
    progress: bool = False,
    legs: Legs | None = None,
) -> WorkspaceMap:
    """Condition number and max |Q| of the platform held at rest at each pose of a grid (with
    ``legs``, their weight too; friction does not act at rest)."""
    poses = np.asarray(poses)
    zeros = np.zeros_like(poses)
    result = sweep(
        platform,
        poses,
        zeros,
        zeros,
        external_wrench=external_wrench,
        gravity=gravity,
        threshold=threshold,
        progress=progress,
        legs=legs,
    )
    return WorkspaceMap(
        poses=poses,
        condition_number=result.condition_number,
        max_abs_force=np.max(np.abs(result.forces), axis=-1),
        within_stroke=result.within_stroke,
        near_singular=result.near_singular,
    )


@dataclass(frozen=True)
class TrajectoryCheck:
    """A trajectory sampled densely between its knots.

    Attributes:
        times: the dense times, s, ``(M,)``.
        analysis: :class:`gsp_jax.ForceAnalysis` at those times.
        near_singular_intervals: ``[t_start, t_end]`` of each near-singular stretch, s.
        out_of_stroke_intervals: the same for stretches outside the stroke limits.
    """

    times: np.ndarray
    analysis: ForceAnalysis
    near_singular_intervals: list
    out_of_stroke_intervals: list

    @property
    def ok(self) -> bool:
        return not self.near_singular_intervals and not self.out_of_stroke_intervals


def runs(mask) -> list[tuple[int, int]]:
    """``(first, last)`` indices of each run of True in a 1-D mask."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], np.asarray(mask, int), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def intervals(x, mask) -> list[list[float]]:
    """``[x_first, x_last]`` of each run of True in mask."""
    return [[float(x[a]), float(x[b])] for a, b in runs(mask)]


def check_trajectory(
    platform: Platform,
    trajectory: Spline,
    *,
    samples_per_interval: int = 50,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    threshold: float = NEAR_SINGULAR_CONDITION,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
) -> TrajectoryCheck:
    """Forces and flags along a spline trajectory, sampled ``samples_per_interval`` times per
    knot interval, so that a singularity crossed between samples is found. ``friction`` and
    ``legs`` as in :func:`gsp_jax.actuator_forces`."""
    times = dense_times(trajectory, samples_per_interval)
    rho, rho_dot, rho_ddot = sample_spline(trajectory, times)
    analysis = force_analysis(
        platform,
        rho,
        rho_dot,
        rho_ddot,
        external_wrench=external_wrench,
        gravity=gravity,
        threshold=threshold,
        friction=friction,
        legs=legs,
    )
    times = np.asarray(times)
    return TrajectoryCheck(
        times=times,
        analysis=analysis,
        near_singular_intervals=intervals(times, np.asarray(analysis.near_singular)),
        out_of_stroke_intervals=intervals(times, ~np.asarray(analysis.within_stroke)),
    )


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
class SizingReport:
    """Per-leg requirements of one trajectory (arrays of shape ``(6,)``).

    Attributes:
        peak_force: max |Q_i|, N; ``peak_force_time``: when, s.
        rms_force: time-weighted RMS of Q_i (trapezoidal), N.
        peak_power: max |Q_i q̇_i|, W; ``peak_power_time``: when, s.
        peak_speed: max |q̇_i|, m/s.
        stroke_min, stroke_max: shortest and longest leg length reached, m.
        stroke_used: ``(stroke_max - stroke_min) / (leg_max - leg_min)``.
        within_stroke: the whole trajectory within ``[leg_min, leg_max]`` (bool).
        max_condition_number: the worst homogenised condition number, and ``its_time``.
        near_singular_time: total time near-singular, s.
        drive: :class:`DriveSizing` where a drive was given, else None.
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
    drive: DriveSizing | None = None

    def __str__(self) -> str:
        rows = [
            ("peak |Q| [N]", self.peak_force, "{:>11.4g}"),
            ("  at t [s]", self.peak_force_time, "{:>11.4g}"),
            ("RMS Q [N]", self.rms_force, "{:>11.4g}"),
            ("peak |P| [W]", self.peak_power, "{:>11.4g}"),
            ("  at t [s]", self.peak_power_time, "{:>11.4g}"),
            ("peak |q'| [m/s]", self.peak_speed, "{:>11.4g}"),
            ("min q [m]", self.stroke_min, "{:>11.4f}"),
            ("max q [m]", self.stroke_max, "{:>11.4f}"),
            ("stroke used", self.stroke_used, "{:>11.1%}"),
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
            " " * 17 + "".join(f"{'leg ' + str(i + 1):>11}" for i in range(6)),
        ]
        lines += [
            f"  {label:<15}" + "".join(fmt.format(v) for v in values) for label, values, fmt in rows
        ]
        lines.append(
            f"  worst condition number {self.max_condition_number:.3g} at t = "
            f"{self.max_condition_time:.4g} s; near-singular for {self.near_singular_time:.4g} s; "
            f"{'within' if self.within_stroke else 'OUTSIDE'} the stroke limits"
        )
        if self.drive is not None:
            lines.append("  " + self.drive.requirement)
        if self.near_singular_time > 0:
            lines.append(
                "  WARNING: the trajectory passes near a singularity; the peaks above come from "
                "there, are set by the condition number rather than the load, and no actuator "
                "meets them: change the trajectory or the layout (gsp-jax optimise)"
            )
        return "\n".join(lines)


def _rms(x, t):
    """Time-weighted RMS over axis 0 (trapezoidal); |x| at a single sample."""
    duration = t[-1] - t[0]
    return np.sqrt(np.trapezoid(x**2, t, axis=0) / duration) if duration > 0 else np.abs(x[0])


def _drive_sizing(drive: BallScrewDrive, t, analysis: ForceAnalysis) -> DriveSizing:
    req = jax.tree_util.tree_map(
        np.asarray,
        drive_requirements(
            drive, analysis.forces, analysis.leg_velocities, analysis.leg_accelerations
        ),
    )
    return DriveSizing(
        peak_torque=np.abs(req.torque).max(0),
        rms_torque=_rms(req.torque, t),
        peak_speed=np.abs(req.speed).max(0),
        peak_current=np.abs(req.current).max(0),
        rms_current=_rms(req.current, t),
        peak_voltage=np.abs(req.voltage).max(0),
        peak_electrical_power=req.electrical_power.max(0),
    )


def sizing_report(
    platform: Platform, times, analysis: ForceAnalysis, drive: BallScrewDrive | None = None
) -> SizingReport:
    """Peak and RMS force, peak power and speed, stroke used and when the worst case happens,
    from a :class:`gsp_jax.ForceAnalysis` of one trajectory sampled at ``times`` ``(T,)``;
    with a ``drive``, also what its motors must deliver (:class:`DriveSizing`), exact at the
    samples (q̈ from the analysis, not differenced)."""
    t = np.asarray(times)
    Q, q = np.asarray(analysis.forces), np.asarray(analysis.leg_lengths)
    if Q.ndim != 2 or Q.shape[0] != t.shape[0]:
        raise ValueError(
            f"analysis: expected one trajectory of shape ({t.shape[0]}, 6), got {Q.shape}"
        )
    power, speed = np.abs(np.asarray(analysis.power)), np.abs(np.asarray(analysis.leg_velocities))
    cond = np.asarray(analysis.condition_number)
    dt = np.gradient(t) if len(t) > 1 else np.zeros(1)
    lo, hi = q.min(0), q.max(0)
    span = np.asarray(platform.leg_max) - np.asarray(platform.leg_min)
    return SizingReport(
        peak_force=np.abs(Q).max(0),
        peak_force_time=t[np.abs(Q).argmax(0)],
        rms_force=_rms(Q, t),
        peak_power=power.max(0),
        peak_power_time=t[power.argmax(0)],
        peak_speed=speed.max(0),
        stroke_min=lo,
        stroke_max=hi,
        stroke_used=(hi - lo) / span,
        within_stroke=bool(np.all(np.asarray(analysis.within_stroke))),
        max_condition_number=float(cond.max()),
        max_condition_time=float(t[cond.argmax()]),
        near_singular_time=float(np.sum(dt[np.asarray(analysis.near_singular)])),
        drive=None if drive is None else _drive_sizing(drive, t, analysis),
    )
