"""Sweeps: forces and singularity margins over batches of states, trajectories, platforms and
workspace grids.

Every sweep is a force analysis through the batching layer (flattened, sharded over the
devices, one compiled kernel per shape, reshaped back; chunked with a progress bar if asked).
"""

from dataclasses import dataclass, field
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._batching._chunks import map_chunks, map_ranges
from .._batching._map import Backend
from .._checks import check_array, check_count
from ..forces._analysis import ForceAnalysis, analyse_batch, force_analysis
from ..forces._loads import STANDARD_GRAVITY, Loads
from ..forces._state_checks import as_array, batch_inputs, check_threshold
from ..kinematics._buildability import limits_given
from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION
from ..legs._friction import JointFriction
from ..legs._legs import Legs
from ..platform._platform import Platform
from ..poses._parametrisations import Parametrisation, pose_size
from ..trajectories._splines import (
    Spline,
    dense_count,
    dense_time_range,
    dense_times_at,
    sample_spline,
)
from ._workspace_goal import DEFAULT_SOFTNESS, log_good_fraction, pose_margins, reach_margins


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
    backend: Backend = "auto",
    parametrisation: Parametrisation = "zxz",
) -> ForceAnalysis:
    """[`force_analysis`][gsp_jax.force_analysis] for each platform of a batch (leading axis P, e.g.
    from [`stack_platforms`][gsp_jax.stack_platforms]) on the same states ``(..., m)`` (poses in
    ``parametrisation``): results ``(P, ...)``."""
    if platforms.base_anchors.ndim != 3:
        raise ValueError(
            "platforms: expected fields with a leading platform axis (base_anchors (P, 6, 3)), "
            f"got base_anchors {platforms.base_anchors.shape}; see stack_platforms"
        )
    rho, rho_dot, rho_ddot, wrench, gravity = batch_inputs(
        platforms,
        rho,
        rho_dot,
        rho_ddot,
        external_wrench,
        gravity,
        "twist",
        finite=False,
        parametrisation=parametrisation,
    )
    loads = Loads(wrench, gravity, friction, legs)
    check_threshold(threshold)
    threshold = as_array(threshold, rho.dtype)
    return analyse_batch(
        platforms,
        rho,
        rho_dot,
        rho_ddot,
        loads,
        threshold,
        platform_axis=True,
        backend=backend,
        parametrisation=parametrisation,
    )


#: States per chunk of the chunked sweeps: one chunk's work is what they hold beside results.
CHUNK_STATES = 1 << 16


def sweep(
    platform: Platform,
    rho,
    rho_dot,
    rho_ddot,
    *,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    threshold: float = NEAR_SINGULAR_CONDITION,
    chunk_size: int = CHUNK_STATES,
    progress: bool = False,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
    backend: Backend = "auto",
    parametrisation: Parametrisation = "zxz",
) -> ForceAnalysis:
    """[`force_analysis`][gsp_jax.force_analysis] in chunks of ``chunk_size`` states, with a
    progress bar.

    For batches too large for one call (memory) or long enough to want a progress bar. The
    chunks have equal sizes, the last one shifted back over the one before (see
    the batching layer's ``map_chunks``), so the kernel compiles once. ``external_wrench`` is
    one wrench for all states; ``friction``, ``legs``, ``backend`` and ``parametrisation``
    as in [`force_analysis`][gsp_jax.force_analysis].
    """
    rho, rho_dot, rho_ddot = (np.asarray(x) for x in (rho, rho_dot, rho_ddot))
    batch_shape = rho.shape[:-1]

    def analyse(*chunk):
        return force_analysis(
            platform,
            *chunk,
            external_wrench=external_wrench,
            gravity=gravity,
            threshold=threshold,
            friction=friction,
            legs=legs,
            backend=backend,
            parametrisation=parametrisation,
        )

    size = pose_size(parametrisation)
    flat = [x.reshape(-1, size) for x in (rho, rho_dot, rho_ddot)]
    joined = map_chunks(analyse, flat, chunk_size=chunk_size, progress=progress)
    return jax.tree_util.tree_map(lambda x: x.reshape(*batch_shape, *x.shape[1:]), joined)


def position_grid(orientation, x, y, z) -> jnp.ndarray:
    """Poses on a grid of positions (m, world frame) at one orientation, given by its
    coordinates in any parametrisation (``(psi, theta, phi)`` in radians for Z-X-Z, four for a
    quaternion, ...): shape ``(len(x), len(y), len(z), 3 + len(orientation))``, indexed
    ``[i, j, k]`` as ``x[i], y[j], z[k]``."""
    X, Y, Z = jnp.meshgrid(jnp.asarray(x), jnp.asarray(y), jnp.asarray(z), indexing="ij")
    orientation = jnp.asarray(orientation, X.dtype)
    if orientation.ndim != 1:
        raise ValueError(f"orientation: expected one coordinate vector, got {orientation.shape}")
    angles = jnp.broadcast_to(orientation, (*X.shape, orientation.shape[0]))
    return jnp.concatenate([jnp.stack([X, Y, Z], -1), angles], -1)


def orientation_grid(position, psi, theta, phi) -> jnp.ndarray:
    """Poses on a grid of three orientation coordinates at one position (m): ``(len(psi),
    len(theta), len(phi), 6)``. The names are the Z-X-Z angles' (radians); the grid is the
    same for any three-coordinate parametrisation (roll, pitch, yaw; a rotation vector)."""
    A, B, C = jnp.meshgrid(jnp.asarray(psi), jnp.asarray(theta), jnp.asarray(phi), indexing="ij")
    p = jnp.broadcast_to(jnp.asarray(position, A.dtype), (*A.shape, 3))
    return jnp.concatenate([p, jnp.stack([A, B, C], -1)], -1)


@dataclass(frozen=True)
class WorkspaceMap:
    """Static singularity and force map over a grid of poses ``(...)``.

    Attributes:
        poses: ``(..., m)``, in ``parametrisation``.
        condition_number: homogenised, ``(...)``.
        max_abs_force: largest |Q_i| holding the platform still under gravity and the wrench, in
            ``force_unit``.
        within_stroke, near_singular: flags, ``(...)``.
        base_joint_angles, platform_joint_angles, leg_clearance, joints_ok, legs_clear: as in
            [`ForceAnalysis`][gsp_jax.ForceAnalysis], ``(..., 6)`` for the angles, ``(...)``
            otherwise.
        condition_limit: the bound of the condition number of a good pose (`good`).
        smooth_good_fraction: the design objective's smooth measure of the good fraction
            of the grid (the workspace goal's ``log_good_fraction``), which tends to
            ``good.mean()`` as its softness goes to 0; NaN: not computed.
        parametrisation: that of the poses ([`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]).
        limits_given: which of ``base_joint_limit``, ``platform_joint_limit`` and
            ``leg_diameter`` the platform sets (a limit it does not set passes everywhere,
            and the summary says it was not judged); None: not known, as if all were set.
        force_unit: the actuation's unit of Q (``"N"``; ``"N m"`` for cranks).
    """

    poses: np.ndarray
    condition_number: np.ndarray
    max_abs_force: np.ndarray
    within_stroke: np.ndarray
    near_singular: np.ndarray
    base_joint_angles: np.ndarray
    platform_joint_angles: np.ndarray
    leg_clearance: np.ndarray
    joints_ok: np.ndarray
    legs_clear: np.ndarray
    condition_limit: float = NEAR_SINGULAR_CONDITION
    smooth_good_fraction: float = float("nan")
    parametrisation: Parametrisation = "zxz"
    limits_given: dict | None = None
    force_unit: str = "N"

    @property
    def reachable(self) -> np.ndarray:
        """Within stroke, joints within their limits and legs clear, ``(...)``."""
        return self.within_stroke & self.joints_ok & self.legs_clear

    @property
    def good(self) -> np.ndarray:
        """Reachable with the condition number at most ``condition_limit``, ``(...)``: the
        workspace that the design objective's workspace term enlarges."""
        return self.reachable & (self.condition_number <= self.condition_limit)

    @property
    def summary(self) -> str:
        """How much of the grid is reachable (stroke, joints, clearance) and near-singular,
        and the ranges there."""
        reachable = self.reachable
        given = self.limits_given or {}
        judged = [
            what
            for what, names in [
                ("within the joint limits", ("base_joint_limit", "platform_joint_limit")),
                ("with the legs clear", ("leg_diameter",)),
            ]
            if self.limits_given is None or any(given.get(n) for n in names)
        ]
        also = (
            f"{reachable.mean():.1%} also {' and '.join(judged)}"
            if judged
            else "joint limits and leg_diameter not given (not judged)"
        )
        lines = [
            f"Workspace map: {reachable.size} poses, {self.within_stroke.mean():.1%} within "
            f"stroke, {also}; {(self.near_singular & reachable).mean():.1%} near-singular and "
            "reachable"
        ]
        if reachable.any():
            cond = self.condition_number[reachable]
            lines.append(
                f"  condition number where reachable: {cond.min():.3g} to {cond.max():.3g}; "
                f"max |Q| up to {self.max_abs_force[reachable].max():.3g} {self.force_unit}"
            )
        smooth = self.smooth_good_fraction
        lines.append(
            f"  good (reachable, condition number <= {self.condition_limit:.4g}): "
            f"{self.good.mean():.1%} of the grid"
            + (f" (smooth measure {smooth:.1%})" if np.isfinite(smooth) else "")
        )
        return "\n".join(lines)


def workspace_map(
    platform: Platform,
    poses,
    *,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    threshold: float = NEAR_SINGULAR_CONDITION,
    progress: bool = False,
    legs: Legs | None = None,
    parametrisation: Parametrisation = "zxz",
    condition_limit: float | None = None,
    softness: float = DEFAULT_SOFTNESS,
) -> WorkspaceMap:
    """Condition number and max |Q| of the platform held at rest at each pose of a grid
    ``(..., m)`` in ``parametrisation`` (with ``legs``, their weight too; friction does not act
    at rest), and which poses are good: reachable with the condition number at most
    ``condition_limit`` (default ``threshold``), with the smooth measure of their fraction
    that the design objective's workspace term uses (``softness`` as
    ``DesignObjective.workspace_softness``)."""
    limit = threshold if condition_limit is None else condition_limit
    check_array("condition_limit", limit, (), positive=True)  # before the sweep's work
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
        parametrisation=parametrisation,
    )
    margins = pose_margins(
        platform,
        result.leg_lengths,
        result.condition_number,
        np.cos(result.base_joint_angles),
        np.cos(result.platform_joint_angles),
        result.leg_clearance,
        limit,
        reach=reach_margins(platform, poses, parametrisation),
    )
    return WorkspaceMap(
        poses=poses,
        condition_number=result.condition_number,
        max_abs_force=np.max(np.abs(result.forces), axis=-1),
        within_stroke=result.within_stroke,
        near_singular=result.near_singular,
        base_joint_angles=result.base_joint_angles,
        platform_joint_angles=result.platform_joint_angles,
        leg_clearance=result.leg_clearance,
        joints_ok=result.joints_ok,
        legs_clear=result.legs_clear,
        condition_limit=float(limit),
        smooth_good_fraction=float(
            np.exp(log_good_fraction(margins.reshape(-1, margins.shape[-1]), softness))
        ),
        parametrisation=parametrisation,
        limits_given=limits_given(platform),
        force_unit=platform.actuation.force_unit,
    )


@dataclass(frozen=True)
class TrajectoryCheck:
    """A trajectory sampled densely between its knots.

    Attributes:
        knots: the trajectory's knots, s, ``(T,)``, and ``samples_per_interval``, the check's
            density: they give the dense times, `times` ``(M,)``, computed when asked for (a
            long log's are as large as its condition numbers, and rarely needed whole).
        condition_number: the condition number at the dense times (of the twist Jacobian,
            homogenised), ``(M,)``.
        analysis: [`ForceAnalysis`][gsp_jax.ForceAnalysis] at those times, or None where it was not
            kept (``check_trajectory(keep_analysis=False)``: flags only, for long logs).
        near_singular_intervals: ``[t_start, t_end]`` of each near-singular stretch, s.
        out_of_stroke_intervals: the same for stretches outside the stroke limits.
        joint_limit_intervals: the same for stretches where a passive joint is beyond its
            limit (``Platform.base_joint_limit``, ``platform_joint_limit``).
        leg_clash_intervals: the same for stretches where two legs come closer than
            ``Platform.leg_diameter``.
        max_base_joint_angle, max_platform_joint_angle: largest angle of a base (platform)
            joint along the dense samples, rad.
        min_leg_clearance: least distance between two leg axes along them, m.
    """

    knots: np.ndarray
    samples_per_interval: int
    condition_number: np.ndarray
    analysis: ForceAnalysis | None
    near_singular_intervals: list
    out_of_stroke_intervals: list
    joint_limit_intervals: list = field(default_factory=list)
    leg_clash_intervals: list = field(default_factory=list)
    max_base_joint_angle: float = float("nan")
    max_platform_joint_angle: float = float("nan")
    min_leg_clearance: float = float("nan")

    @property
    def times(self) -> np.ndarray:
        """The dense times, s, ``(M,)``: every knot interval in ``samples_per_interval`` steps,
        knots included ([`dense_times`][gsp_jax.dense_times])."""
        return self.times_at(np.arange(dense_count(len(self.knots), self.samples_per_interval)))

    def times_at(self, indices) -> np.ndarray:
        """The dense times at ``indices`` (integers into the dense states, negative from the
        end), s: ``times[indices]`` without the whole array; ``IndexError`` beyond it."""
        count = dense_count(len(self.knots), self.samples_per_interval)
        indices = np.asarray(indices)
        if indices.size and not np.issubdtype(indices.dtype, np.integer):
            raise TypeError(f"indices: expected integers, got {indices.dtype}")
        if np.any((indices < -count) | (indices >= count)):
            raise IndexError(f"indices: the check has {count} dense states, got {indices}")
        knots = jnp.asarray(self.knots)
        return dense_times_at(knots, self.samples_per_interval, indices % count)

    @property
    def ok(self) -> bool:
        return not (
            self.near_singular_intervals
            or self.out_of_stroke_intervals
            or self.joint_limit_intervals
            or self.leg_clash_intervals
        )


class _DenseFlags(NamedTuple):
    condition_number: jax.Array
    flags: jax.Array  # uint8: near_singular, within_stroke, joints_ok, legs_clear as bits 0..3


#: The dense flags' bits, in `_DenseFlags.flags`.
_FLAG_BITS = ("near_singular", "within_stroke", "joints_ok", "legs_clear")


def _dense_flags(analysis: ForceAnalysis) -> _DenseFlags:
    """What a long check keeps of each state: its condition number and its four flags packed
    in one byte (9 bytes)."""
    bits = [
        jnp.asarray(getattr(analysis, name), jnp.uint8) << k for k, name in enumerate(_FLAG_BITS)
    ]
    return _DenseFlags(analysis.condition_number, bits[0] | bits[1] | bits[2] | bits[3])


def _flag(dense: _DenseFlags, name: str) -> np.ndarray:
    """One flag of every dense state, bool."""
    return (np.asarray(dense.flags) >> _FLAG_BITS.index(name)) & 1 == 1


def _extremes(analysis: ForceAnalysis) -> np.ndarray:
    """The largest base and platform joint angles and the least leg clearance of a batch, as
    ``[max, max, -min]`` (so that batches combine by ``max``; NaN propagates)."""
    return np.array(
        [
            np.max(np.asarray(analysis.base_joint_angles)),
            np.max(np.asarray(analysis.platform_joint_angles)),
            -np.min(np.asarray(analysis.leg_clearance)),
        ]
    )


def runs(mask) -> list[tuple[int, int]]:
    """``(first, last)`` indices of each run of True in a 1-D mask."""
    # int8: a dense check's mask has tens of millions of entries
    edge = np.zeros(1, np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate([edge, np.asarray(mask, np.int8), edge])))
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
    keep_analysis: bool = True,
    chunk_size: int = CHUNK_STATES,
    progress: bool = False,
    parametrisation: Parametrisation = "zxz",
) -> TrajectoryCheck:
    """Forces and flags along a spline trajectory, sampled ``samples_per_interval`` times per
    knot interval, so that a singularity crossed between samples is found. ``friction``,
    ``legs`` and ``parametrisation`` (what the spline's coordinates are) as in
    [`actuator_forces`][gsp_jax.actuator_forces].

    The dense states are sampled and analysed in chunks of ``chunk_size`` (with a progress bar
    if asked), so memory is bounded by what is kept: with ``keep_analysis=False`` only the
    condition number and the flags of each dense state (9 bytes each, against 360 for the
    whole [`ForceAnalysis`][gsp_jax.ForceAnalysis]; the joint angles' and the clearance's
    extremes are kept by chunk), for logs of millions of rows."""
    n = check_count("samples_per_interval", samples_per_interval)
    knots = jnp.asarray(trajectory.knots)

    def analyse(start, size):  # the chunk's times from the knots: the whole is never held
        t = dense_time_range(knots, n, start, size)
        rho, rho_dot, rho_ddot = sample_spline(trajectory, t)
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
            parametrisation=parametrisation,
        )
        if keep_analysis:
            return analysis
        # The extremes by chunk (chunks may overlap: max and min do not mind), not by state.
        extremes.append(_extremes(analysis))
        return _dense_flags(analysis)

    extremes = []
    count = dense_count(knots.shape[0], n)
    mapped = map_ranges(analyse, count, chunk_size=chunk_size, progress=progress)
    analysis = mapped if keep_analysis else None
    dense = _dense_flags(mapped) if keep_analysis else mapped
    base_angle, platform_angle, clearance = np.max(
        [_extremes(mapped)] if keep_analysis else extremes, axis=0
    )
    spans = {
        "near_singular": runs(_flag(dense, "near_singular")),
        "out_of_stroke": runs(~_flag(dense, "within_stroke")),
        "joint_limit": runs(~_flag(dense, "joints_ok")),
        "leg_clash": runs(~_flag(dense, "legs_clear")),
    }
    flat = [i for found in spans.values() for run in found for i in run]
    ends = iter(dense_times_at(knots, n, flat).tolist())
    named = {
        f"{name}_intervals": [[next(ends), next(ends)] for _ in found]
        for name, found in spans.items()
    }
    return TrajectoryCheck(
        knots=np.asarray(knots),
        samples_per_interval=n,
        condition_number=dense.condition_number,
        analysis=analysis,
        max_base_joint_angle=float(base_angle),
        max_platform_joint_angle=float(platform_angle),
        min_leg_clearance=float(-clearance),
        **named,
    )
