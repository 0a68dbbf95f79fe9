"""Forces along a logged trajectory: the rows of a pose log, joined by a spline, solved at
every row and checked densely between rows (where a singularity may hide between samples)."""

from dataclasses import dataclass

import numpy as np

from .._batching._memory import release_freed_memory
from ..forces._analysis import ForceAnalysis
from ..forces._loads import STANDARD_GRAVITY
from ..legs._friction import JointFriction
from ..legs._legs import Legs
from ..platform._platform import Platform
from ..platform._plausible import reach_beyond
from ..poses._parametrisations import Parametrisation
from ..trajectories._csv import pose_columns
from ..trajectories._derivative_noise import derivative_noise
from ..trajectories._smoothing import continuous_orientation, printed_resolution, rates_from_samples
from ..trajectories._splines import Spline, fit_spline
from ._sweeps import CHUNK_STATES, TrajectoryCheck, check_trajectory, sweep

#: Rows above which the solve at the rows shows a progress bar when asked for one.
PROGRESS_ROWS = 20_000


#: Stretches of trouble named in a warning; the count says how many more there are.
NAMED_SPANS = 5


@dataclass(frozen=True)
class TrajectoryForces:
    """Forces at a log's rows and the dense check between them.

    Attributes:
        times: the rows' times, s, ``(T,)``.
        spline: the natural cubic spline through the rows' poses.
        analysis: [`ForceAnalysis`][gsp_jax.ForceAnalysis] at the rows (rates from the spline).
        check: [`TrajectoryCheck`][gsp_jax.TrajectoryCheck], sampled ``samples_per_interval`` times
            per interval between rows (its dense analysis kept only if asked: flags and condition
            numbers otherwise).
        samples_per_interval: that density.
        noise: what the printed precision implies for the accelerations the forces use (a
            [`DerivativeNoise`][gsp_jax.DerivativeNoise]), or None where they were given.
    """

    times: np.ndarray
    spline: Spline
    analysis: ForceAnalysis
    check: TrajectoryCheck
    samples_per_interval: int
    noise: object = None

    @property
    def warnings(self) -> list[str]:
        """One line per kind of trouble the dense check found, with its stretches of time."""
        out = []
        for name, intervals in [
            ("near-singular", self.check.near_singular_intervals),
            ("outside the stroke limits", self.check.out_of_stroke_intervals),
            ("beyond a passive joint's limit", self.check.joint_limit_intervals),
            ("with two legs closer than leg_diameter", self.check.leg_clash_intervals),
        ]:
            if intervals:
                spans = ", ".join(f"{a:.4g}-{b:.4g} s" for a, b in intervals[:NAMED_SPANS])
                if len(intervals) > NAMED_SPANS:
                    spans += f" and {len(intervals) - NAMED_SPANS} more stretches"
                out.append(
                    f"trajectory {name} at t = {spans} "
                    f"(checked {self.samples_per_interval} samples per interval)"
                )
        if self.noise is not None and self.noise.noisy:
            out.append(self.noise.message)
        return out


def printed_noise(times, poses, parametrisation, cutoff_hz, printed_degrees: bool):
    """[`derivative_noise`][gsp_jax.derivative_noise] of a pose log at the precision it was printed
    to (angles' step read in degrees if ``printed_degrees``), judged on the orientation the spline
    is fitted to: a quaternion's sign flips, joined there, would otherwise count as signal and hide
    the noise."""
    resolution = printed_resolution(poses)
    if printed_degrees:
        resolution[3:] = np.deg2rad(printed_resolution(np.rad2deg(poses[:, 3:])))
    continuous = continuous_orientation(poses, parametrisation)
    columns = pose_columns(parametrisation)
    return derivative_noise(times, continuous, resolution, cutoff_hz=cutoff_hz, columns=columns)


def trajectory_forces(
    platform: Platform,
    times,
    poses,
    *,
    samples_per_interval: int,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
    progress: bool | None = None,
    cutoff_hz: float | None = None,
    velocities=None,
    accelerations=None,
    printed_degrees: bool = False,
    keep_dense_analysis: bool = False,
    parametrisation: Parametrisation = "zxz",
) -> TrajectoryForces:
    """Forces at each row of a pose log (``times`` ``(T,)`` s, ``poses`` ``(T, 6)`` m and rad,
    or ``(T, m)`` in another ``parametrisation``, e.g. a CSV's, see
    [`read_trajectory`][gsp_jax.read_trajectory]) and the dense check between rows.

    The rates come from a natural cubic spline through the rows, after a zero-phase low-pass
    at ``cutoff_hz`` if given ([`smooth_samples`][gsp_jax.smooth_samples]), or are the logged
    ``velocities`` and ``accelerations`` ``(T, 6)`` where given (used as given). Unless the
    accelerations were given, [`derivative_noise`][gsp_jax.derivative_noise] judges what the printed
    precision does to the ones the spline gives, and [`warnings`][gsp_jax.TrajectoryForces.warnings]
    says so when it is a large fraction of the signal; ``printed_degrees`` says the log printed its
    angles in degrees (converted since), so that their printed step is read in degrees rather than
    judged absent. The spline and the rates are in the log's own coordinates. ``progress`` (default:
    for more than `PROGRESS_ROWS` rows) shows a bar. The dense check keeps its condition numbers and
    flags, and its whole analysis only if ``keep_dense_analysis`` (memory: about 360 bytes per dense
    state, against 9 without). Positions beyond a hundred times the platform's size are refused
    (``ValueError``: a log in mm beside a platform in metres).
    """
    times, poses = np.asarray(times, float), np.asarray(poses, float)
    if poses.ndim == 2 and poses.shape[-1] >= 3:  # the shape itself is judged downstream
        beyond = reach_beyond(platform, np.linalg.norm(poses[:, :3], axis=-1))
        if beyond is not None:
            raise ValueError(
                f"poses: the positions {beyond}: is the log in mm? (positions in metres, "
                "angles in radians)"
            )
    options = dict(
        external_wrench=external_wrench,
        gravity=gravity,
        friction=friction,
        legs=legs,
        parametrisation=parametrisation,
    )
    if len(times) > CHUNK_STATES:
        # A long log: the rows' program compiled first, on one chunk of its poses at rest, and
        # the compiler's heap handed back, before the whole-log work allocates; a first run's
        # peak is then the larger of the two rather than their sum.
        first = poses[:CHUNK_STATES]
        sweep(platform, first, np.zeros_like(first), np.zeros_like(first), **options)
        release_freed_memory(collect=True)
    rho, rho_dot, rho_ddot = rates_from_samples(
        times,
        poses,
        cutoff_hz=cutoff_hz,
        velocities=velocities,
        accelerations=accelerations,
        parametrisation=parametrisation,
    )
    # The noise is judged where it enters: the accelerations (the inertial forces), unless
    # they were logged.
    noise = None
    if accelerations is None:
        noise = printed_noise(times, poses, parametrisation, cutoff_hz, printed_degrees)
    # rho is the poses as the rates were taken from them (smoothed, angles unwrapped).
    spline = fit_spline(times, rho, boundary="natural")
    # The whole-log programs above leave their temporaries in the heap: hand them back
    # before the sweeps allocate their results (else the peak is their sum).
    release_freed_memory(collect=True)
    progress = len(times) > PROGRESS_ROWS if progress is None else progress
    analysis = sweep(platform, rho, rho_dot, rho_ddot, progress=progress, **options)
    del rho, rho_dot, rho_ddot  # the rows' rates: not needed by the dense check, and large
    release_freed_memory(collect=True)
    check = check_trajectory(
        platform,
        spline,
        samples_per_interval=samples_per_interval,
        keep_analysis=keep_dense_analysis,
        progress=progress,
        **options,
    )
    return TrajectoryForces(times, spline, analysis, check, samples_per_interval, noise)
