"""Kinematic calibration: the machine as built, from measured poses and leg readings.

The model has the usual 42 parameters: the base anchors A_i (world frame, 18), the platform
anchors B_i (platform frame, 18) and one offset per leg encoder (6), a leg reading being
``q_i + leg_offset_i`` with ``q_i = |p + R B_i - A_i|`` (see ``Platform.leg_offsets``).
Optionally six more place the measuring instrument (a laser tracker, a camera) relative to
the base: ``p_world = t + R_world_instrument p_instrument``, ``R_world_instrument =
exp(r) R_guess`` (``t`` in m, ``r`` a rotation vector in rad, world frame).

Two residuals, by what the instrument measures:

- **full poses** (position and orientation of the platform frame): the inverse-kinematic
  residual, predicted minus logged leg readings, 6 per pose (m). Each leg is then
  identified on its own (7 parameters from the pose set).
- **positions only** of a target at ``target_platform`` on the plate: the forward-kinematic
  residual, the target's position by forward kinematics from the readings (Newton on Ψ,
  differentiated implicitly) minus the measured one, 3 per pose (m).

**Gauge.** Some parameter combinations change no prediction whatever the poses; they are
fixed by convention, not estimated: with the instrument frame estimated, a rigid motion of
all six base anchors together with the instrument (the base frame is then the one in which
the as-built base anchors have no net shift or turn from the nominal ones); with positions
only, a turn of the platform anchors about the target (the platform frame's orientation is
unseen; it is the one with no net turn of the platform anchors). Beyond the gauge, a pose
set may leave combinations unseen (every pose at one orientation: ``R B_i - A_i`` is all
that is seen of leg i): those are reported
([`unidentifiable`][gsp_jax.CalibrationResult.unidentifiable]), held at the nominal, and the result
says it is not fully identified.

Parameters are estimated in metres: the instrument's rotation is scaled by the platform's
characteristic length L, so that the identification Jacobian's singular values, the
observability indices and the rank test compare like with like.
"""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_array
from ..io._io import CalibrationSection
from ..kinematics._kinematics import (
    characteristic_length,
    forward_kinematics,
    leg_vectors_pose,
    psi_pose,
    twist_jacobian_pose,
)
from ..platform._platform import Platform
from ..poses._parametrisations import (
    Parametrisation,
    coordinates_from_rotation,
    pose_size,
    rotation_from_coordinates,
)
from ..poses._rotations import so3_exp

#: A direction of the parameters is not seen at all when its singular value of the
#: identification Jacobian is below this fraction of the largest (numerically zero).
RANK_RTOL = 1e-8
#: Default of ``max_std``, as a fraction of the platform's characteristic length L: a
#: direction whose standard deviation would exceed it (1 mm on a 0.1 m stage) is told no
#: more by the poses than the drawing's tolerances tell; it is held at the nominal and
#: reported with the unseen ones. Measurement noise in the poses can make a direction that
#: the geometry leaves unseen look seen, weakly: this is what catches it.
MAX_STD_SHARE = 0.01
#: A pose is suspect when one of its (weighted, standardised) residuals is beyond this many
#: standard deviations of a robust estimate of the noise: among 240 Gaussian residuals (40
#: poses) one gets there with a probability of about 1e-4.
SUSPECT_SIGMA = 5.0

#: The names of the observability indices of a pose set (Sun & Hollerbach 2008's O1-O5),
#: from the singular values s_1 >= ... >= s_n of the identification Jacobian, m residuals:
#: ``determinant`` (O1, Borm & Menq 1991) ``(prod s)^(1/n) / sqrt(m)``; ``inverse_condition``
#: (O2) ``s_n / s_1``; ``min_singular_value`` (O3, Nahvi et al. 1994) ``s_n``;
#: ``noise_amplification`` (O4, Nahvi & Hollerbach 1996) ``s_n^2 / s_1``; ``inverse_sum``
#: (O5) ``1 / sum(1 / s_i)``. Larger is better for all.
OBSERVABILITY_INDICES = (
    "determinant",
    "inverse_condition",
    "min_singular_value",
    "noise_amplification",
    "inverse_sum",
)


def calibration_parameter_names(instrument: bool = False) -> tuple[str, ...]:
    """Names of the calibration parameters in order: ``A1.x .. A6.z``, ``B1.x .. B6.z``,
    ``offset1 .. offset6`` and with the ``instrument`` its ``x, y, z, rx, ry, rz``."""
    names = [f"{a}{i + 1}.{c}" for a in "AB" for i in range(6) for c in "xyz"]
    names += [f"offset{i + 1}" for i in range(6)]
    if instrument:
        names += [f"instrument.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")]
    return tuple(names)


class CalibrationModel(NamedTuple):
    """What a residual needs beside the parameters: a pytree of arrays (no options)."""

    nominal: Platform
    length: jnp.ndarray  # L, m: scales the instrument's rotation to metres
    instrument_guess: jnp.ndarray  # (6,): t (m) and r (rad) of the guess
    target_platform: jnp.ndarray  # (3,), m


def corrected_platform(nominal: Platform, delta) -> Platform:
    """``nominal`` with the corrections ``delta`` (m) of its anchors and offsets, in the
    order of [`calibration_parameter_names`][gsp_jax.calibration_parameter_names] (those beyond 42
    are ignored)."""
    return nominal.replace(
        base_anchors=nominal.base_anchors + delta[:18].reshape(6, 3),
        platform_anchors=nominal.platform_anchors + delta[18:36].reshape(6, 3),
        leg_offsets=nominal.leg_offsets + delta[36:42],
    )


def corrected(model: CalibrationModel, theta):
    """The platform and the instrument frame ``(t, R_world_instrument)`` of the parameters
    ``theta`` (corrections from the nominal, metres; the instrument's rotation times L)."""
    platform = corrected_platform(model.nominal, theta)
    guess = model.instrument_guess
    if theta.shape[0] == 42:
        return platform, guess[:3], so3_exp(guess[3:])
    t = guess[:3] + theta[42:45]
    R_world_instrument = so3_exp(theta[45:48] / model.length) @ so3_exp(guess[3:])
    return platform, t, R_world_instrument


def pose_residual(model, theta, measured, readings, guess, *, parametrisation):
    """Predicted minus logged leg readings at one measured pose (instrument frame), m, (6,)."""
    platform, t, R_world_instrument = corrected(model, theta)
    p_world = t + R_world_instrument @ measured[:3]
    R_world_platform = R_world_instrument @ rotation_from_coordinates(measured[3:], parametrisation)
    legs_world = leg_vectors_pose(platform, p_world, R_world_platform)
    return jnp.linalg.norm(legs_world, axis=-1) + platform.leg_offsets - readings


def position_residual(model, theta, measured, readings, guess, *, parametrisation):
    """The target's position by forward kinematics from the readings minus the measured
    position (both in the world frame), m, (3,). ``guess``: the pose ``(p, R.ravel())`` that
    starts the Newton iteration."""
    platform, t, R_world_instrument = corrected(model, theta)
    fk = forward_kinematics(
        platform, readings - platform.leg_offsets, guess, parametrisation="matrix"
    )
    predicted = fk.position + fk.rotation @ model.target_platform
    return predicted - (t + R_world_instrument @ measured)


def _residual_fn(kind: str, parametrisation: str):
    one = pose_residual if kind == "pose" else position_residual
    return partial(one, parametrisation=parametrisation)


@partial(jax.jit, static_argnames=("kind", "parametrisation"))
def residuals(model, theta, measured, readings, guesses, *, kind, parametrisation):
    """Residuals of every pose, ``(K, 6)`` or ``(K, 3)``, m."""
    one = _residual_fn(kind, parametrisation)
    return jax.vmap(one, in_axes=(None, None, 0, 0, 0))(model, theta, measured, readings, guesses)


@partial(jax.jit, static_argnames=("kind", "parametrisation"))
def pose_jacobians(model, theta, measured, readings, guesses, *, kind, parametrisation):
    """Each pose's identification Jacobian ∂residual/∂theta (jacfwd), ``(K, 6 or 3, n)``."""
    one = _residual_fn(kind, parametrisation)
    jac = jax.jacfwd(one, argnums=1)
    return jax.vmap(jac, in_axes=(None, None, 0, 0, 0))(model, theta, measured, readings, guesses)


@partial(jax.jit, static_argnames=("kind", "parametrisation"))
def whitening(model, theta, measured, readings, guesses, noise, *, kind, parametrisation):
    """Per pose, ``W = L^-1`` with ``L L^T`` the covariance of its residuals from the noise
    of the readings and of the measured coordinates (``noise``: the standard deviation of
    each, ``(6 + size,)``; first order: ``C = J_q diag(σ_q²) J_q^T + J_m diag(σ_m²)
    J_m^T``), ``(K, rows, rows)``: ``W r`` has unit covariance."""
    one = _residual_fn(kind, parametrisation)
    jac = jax.jacfwd(one, argnums=(2, 3))

    def of_pose(measured, readings, guess):
        J_measured, J_readings = jac(model, theta, measured, readings, guess)
        sigma_q, sigma_m = noise[:6], noise[6:]
        C = (J_readings * sigma_q[None, :] ** 2) @ J_readings.T
        C = C + (J_measured * sigma_m[None, :] ** 2) @ J_measured.T
        L = jnp.linalg.cholesky(C)
        return jax.scipy.linalg.solve_triangular(L, jnp.eye(C.shape[0], dtype=C.dtype), lower=True)

    return jax.vmap(of_pose)(measured, readings, guesses)


def _orthonormal_complement(modes: np.ndarray, size: int) -> np.ndarray:
    """An orthonormal basis ``(size, size - k)`` of the vectors orthogonal to ``modes``
    ``(size, k)``."""
    q, _ = np.linalg.qr(np.column_stack([modes, np.eye(size)]))
    return q[:, modes.shape[1] : size]


def _rigid_modes(points: np.ndarray, centre: np.ndarray, *, translations: bool) -> np.ndarray:
    """Infinitesimal rigid motions of six points, ``(18, 3 or 6)``: turns about ``centre``
    (and translations)."""
    arms = points - centre
    modes = [np.cross(np.eye(3)[k], arms).ravel() for k in range(3)]
    if translations:
        modes += [np.tile(np.eye(3)[k], 6) for k in range(3)]
    return np.column_stack(modes)


def gauge_basis(nominal: Platform, kind: str, instrument: bool, target_platform) -> tuple:
    """``(G, fixed)``: an orthonormal basis ``(n, n_free)`` of the parameters the data can
    see (theta = G z), and descriptions of the combinations fixed by convention."""
    n = 48 if instrument else 42
    blocks = [np.eye(18), np.eye(18), np.eye(n - 36)]
    fixed = []
    if instrument:
        A = np.asarray(nominal.base_anchors, float)
        blocks[0] = _orthonormal_complement(_rigid_modes(A, A.mean(0), translations=True), 18)
        fixed.append("the base anchors' net shift and turn (they move with the instrument)")
    if kind == "position":
        B = np.asarray(nominal.platform_anchors, float)
        modes = _rigid_modes(B, np.asarray(target_platform, float), translations=False)
        blocks[1] = _orthonormal_complement(modes, 18)
        fixed.append("the platform anchors' net turn about the target (the orientation is unseen)")
    rows = sum(b.shape[0] for b in blocks)
    G = np.zeros((rows, sum(b.shape[1] for b in blocks)))
    r = c = 0
    for b in blocks:
        G[r : r + b.shape[0], c : c + b.shape[1]] = b
        r, c = r + b.shape[0], c + b.shape[1]
    return G, tuple(fixed)


def observability_indices(singular_values, num_residuals: int) -> dict[str, float]:
    """The [`OBSERVABILITY_INDICES`][gsp_jax.OBSERVABILITY_INDICES] of singular values (m
    residuals), as floats."""
    s = np.sort(np.asarray(singular_values, float))[::-1]
    with np.errstate(divide="ignore"):
        log_s = np.log(s)
        return {
            "determinant": float(np.exp(np.mean(log_s)) / np.sqrt(num_residuals)),
            "inverse_condition": float(s[-1] / s[0]),
            "min_singular_value": float(s[-1]),
            "noise_amplification": float(s[-1] ** 2 / s[0]),
            "inverse_sum": float(1 / np.sum(1 / s)),
        }


def sparse_basis(directions: np.ndarray) -> np.ndarray:
    """Another basis of the span of ``directions`` ``(n, k)``, each vector with one pivot
    parameter its own (reduced row echelon form, pivots by QR with column pivoting), unit
    length: combinations that name few parameters, which a singular-vector basis mixes."""
    import scipy.linalg  # here: only a pose set that misses parameters needs it

    if directions.shape[1] == 0:
        return directions
    _, _, pivots = scipy.linalg.qr(directions.T, pivoting=True)
    rows = np.linalg.solve(directions.T[:, pivots[: directions.shape[1]]], directions.T)
    rows[np.abs(rows) < 1e-12] = 0.0
    return (rows / np.linalg.norm(rows, axis=1, keepdims=True)).T


def describe_direction(vector: np.ndarray, names, share: float = 0.2) -> str:
    """A parameter combination in words: its components of at least ``share`` of the
    largest, e.g. ``0.71 A1.x - 0.71 B1.x``."""
    v = vector / np.linalg.norm(vector)
    v = v * np.sign(v[np.argmax(np.abs(v))])
    picked = np.flatnonzero(np.abs(v) >= share * np.max(np.abs(v)))
    picked = picked[np.argsort(-np.abs(v[picked]))]
    terms = [f"{'-' if v[j] < 0 else '+'} {abs(v[j]):.2f} {names[j]}" for j in picked]
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else text


class CalibrationResult(NamedTuple):
    """Result of [`calibrate`][gsp_jax.calibrate].

    Attributes:
        platform: the nominal platform with the identified anchors and ``leg_offsets``.
        parameter_names: one name per parameter
            ([`calibration_parameter_names`][gsp_jax.calibration_parameter_names]).
        estimates: each parameter's correction from the nominal, ``(n,)``: anchors and
            offsets in m, the instrument's translation in m and rotation vector in rad.
        std: their standard deviations, same units, ``(n,)``: from the Jacobian at the
            solution and the residual variance, ``sigma^2 (J^T J)^+``; 0 for what the gauge
            or the pose set fixes (read with `unidentifiable`).
        covariance: ``(n, n)``, same units.
        instrument_frame: ``(t, r)`` of the instrument in the world frame, ``(6,)`` (m, rad
            rotation vector), or None where it was not estimated.
        residuals_before, residuals_after: per pose, ``(K, 6)`` leg readings or ``(K, 3)``
            target positions, predicted minus measured, m, at the nominal and the estimate.
        noise_std: residual standard deviation, ``|r| / sqrt(m - rank)``, m.
        noise_ratio: with the measurement noise stated (``reading_std``, ...), the weighted
            residual's standard deviation: about 1 where the statement is right (above:
            more noise than stated, or a model that does not fit); None without.
        singular_values: of the identification Jacobian in the gauge-fixed parameters, m per
            m, largest first.
        rank: how many combinations are identified: singular values above
            [`RANK_RTOL`][gsp_jax.RANK_RTOL] of the largest whose standard deviation is at most
            ``max_std``.
        unidentifiable: the combinations the pose set does not see, or sees too weakly
            (standard deviation beyond ``max_std``), in words.
        null_directions: the same, as unit vectors over the parameters, ``(n, k)``.
        gauge: the combinations fixed by convention (see the module), in words.
        observability: the [`OBSERVABILITY_INDICES`][gsp_jax.OBSERVABILITY_INDICES] of the pose set,
            at the estimate.
        converged: the Levenberg–Marquardt solve met its tolerance (and, with positions,
            every forward kinematics converged).
        steps: solver steps taken.
        kind: ``"pose"`` or ``"position"``, what the instrument measured.
        suspect_poses: the poses (indices from 0) with a residual beyond
            [`SUSPECT_SIGMA`][gsp_jax.SUSPECT_SIGMA] standard deviations of the noise: a mistyped
            reading, a tracker glitch, a pose logged against the wrong readings. They are kept in
            the fit (which they pull); remove them and calibrate again.
    """

    platform: Platform
    parameter_names: tuple[str, ...]
    estimates: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    instrument_frame: np.ndarray | None
    residuals_before: np.ndarray
    residuals_after: np.ndarray
    noise_std: float
    noise_ratio: float | None
    singular_values: np.ndarray
    rank: int
    unidentifiable: tuple[str, ...]
    null_directions: np.ndarray
    gauge: tuple[str, ...]
    observability: dict
    converged: bool
    steps: int
    kind: str
    suspect_poses: np.ndarray

    @property
    def identifiable(self) -> bool:
        """Every gauge-fixed parameter combination is seen by the pose set."""
        return self.rank == len(self.singular_values)

    @property
    def leg_offsets(self) -> np.ndarray:
        """The identified offsets, m, ``(6,)``."""
        return np.asarray(self.platform.leg_offsets)

    @property
    def leg_offset_std(self) -> np.ndarray:
        return self.std[36:42]

    @property
    def base_anchor_std(self) -> np.ndarray:
        return self.std[:18].reshape(6, 3)

    @property
    def platform_anchor_std(self) -> np.ndarray:
        return self.std[18:36].reshape(6, 3)

    @property
    def rms_before(self) -> float:
        return float(np.sqrt(np.mean(self.residuals_before**2)))

    @property
    def rms_after(self) -> float:
        return float(np.sqrt(np.mean(self.residuals_after**2)))

    @property
    def summary(self) -> str:
        """A few lines for a person: the fit, the identifiability, the largest corrections."""
        what = "leg readings" if self.kind == "pose" else "target positions"
        lines = [
            f"Calibration from {len(self.residuals_after)} poses ({what}): RMS residual "
            f"{self.rms_before:.3e} m before, {self.rms_after:.3e} m after "
            f"({'converged' if self.converged else 'NOT converged'}, {self.steps} steps)",
            f"Identified {self.rank} of {len(self.singular_values)} parameter combinations; "
            f"condition of the identification Jacobian over them {self._condition():.3g}",
        ]
        if self.noise_ratio is not None:
            lines.append(
                f"Residuals {self.noise_ratio:.3g} times the stated measurement noise"
                + (
                    " (more noise than stated, or a model that does not fit)"
                    if self.noise_ratio > 1.5
                    else ""
                )
            )
        if not self.identifiable:
            lines.append(
                f"NOT IDENTIFIABLE from these poses ({len(self.unidentifiable)} combinations, "
                "held at the nominal): "
                + "; ".join(self.unidentifiable[:4])
                + (" ..." if len(self.unidentifiable) > 4 else "")
            )
        if self.gauge:
            lines.append("Fixed by convention: " + "; ".join(self.gauge))
        if len(self.suspect_poses):
            shown = ", ".join(str(k + 1) for k in self.suspect_poses[:10])
            lines.append(
                f"SUSPECT pose(s) {shown} (counted from 1): a residual beyond {SUSPECT_SIGMA:g} "
                "standard deviations of the others' noise; a bad measurement? remove and "
                "calibrate again"
            )
        lines.append(
            "Leg offsets [mm]: "
            + ", ".join(
                f"{o * 1e3:+.4f}±{s * 1e3:.4f}"
                for o, s in zip(self.leg_offsets, self.leg_offset_std, strict=True)
            )
        )
        anchors = np.abs(self.estimates[:36]).reshape(12, 3)
        moved = np.linalg.norm(anchors, axis=-1)
        worst = int(np.argmax(moved))
        label = f"{'AB'[worst // 6]}{worst % 6 + 1}"
        lines.append(
            f"Largest anchor correction: {label} by {moved[worst] * 1e3:.4f} mm; largest "
            f"anchor std {np.max(self.std[:36]) * 1e3:.4f} mm"
        )
        return "\n".join(lines)

    def section(self) -> CalibrationSection:
        """The ``calibration`` section of a platform file that records this result."""
        return CalibrationSection(
            leg_offsets=self.leg_offsets,
            leg_offset_std=self.leg_offset_std,
            base_anchor_std=self.base_anchor_std,
            platform_anchor_std=self.platform_anchor_std,
            residual_rms=self.rms_after,
            poses=len(self.residuals_after),
            instrument_frame=self.instrument_frame,
        )

    def to_dict(self) -> dict:
        """The result as JSON-ready values (the platform as its file object)."""
        return {
            "kind": self.kind,
            "poses": len(self.residuals_after),
            "converged": self.converged,
            "steps": self.steps,
            "identifiable": self.identifiable,
            "rank": self.rank,
            "parameters": len(self.singular_values),
            "rms_residual_before": self.rms_before,
            "rms_residual_after": self.rms_after,
            "noise_std": self.noise_std,
            "estimates": dict(zip(self.parameter_names, self.estimates.tolist(), strict=True)),
            "std": dict(zip(self.parameter_names, self.std.tolist(), strict=True)),
            "instrument_frame": None
            if self.instrument_frame is None
            else self.instrument_frame.tolist(),
            "singular_values": self.singular_values.tolist(),
            "unidentifiable": list(self.unidentifiable),
            "gauge": list(self.gauge),
            "observability": self.observability,
            "suspect_poses": self.suspect_poses.tolist(),
        }

    def _condition(self) -> float:
        """Of the identified combinations: the largest singular value over the least kept."""
        return float(self.singular_values[0] / self.singular_values[self.rank - 1])


def _check_data(measured, readings, parametrisation):
    measured = np.asarray(measured)
    if measured.ndim != 2:
        raise ValueError(f"measured_poses: expected shape (K, 3) or (K, m), got {measured.shape}")
    size = pose_size(parametrisation)
    if measured.shape[1] not in (3, size):
        raise ValueError(
            f"measured_poses: expected 3 columns (positions) or {size} ({parametrisation!r} "
            f"poses), got {measured.shape[1]}"
        )
    check_array("measured_poses", measured, (-1, measured.shape[1]), states=True)
    check_array("leg_readings", readings, (measured.shape[0], 6), states=True)
    return "position" if measured.shape[1] == 3 and size != 3 else "pose"


def _dtype(nominal: Platform):
    return jnp.asarray(nominal.base_anchors).dtype


def _orientation_fit(platform, p_world, q, R0, iterations: int = 30):
    """The orientation that best fits leg lengths ``q`` with the platform origin held at
    ``p_world``: Gauss–Newton on Ψ over the rotation alone (three unknowns, six equations),
    from ``R0``. Forward kinematics then starts from a pose whose tilt is already near."""

    def step(_, R):
        J = twist_jacobian_pose(platform, p_world, R)[:, 3:]
        dtheta = -jnp.linalg.lstsq(J, psi_pose(platform, q, p_world, R))[0]
        return R @ so3_exp(dtheta)

    return jax.lax.fori_loop(0, iterations, step, R0)


@jax.jit
def _fitted_forward_kinematics(model, theta, measured, readings):
    # Compiled once for every calibration of a shape (a closure jitted per call was not).
    platform, t, R_world_instrument = corrected(model, theta)
    positions = t[None, :] + measured @ R_world_instrument.T

    def one(p, q):
        R = _orientation_fit(platform, p, q, jnp.eye(3, dtype=p.dtype))
        return forward_kinematics(
            platform, q, jnp.concatenate([p, R.ravel()]), parametrisation="matrix"
        )

    return jax.vmap(one)(positions, readings - platform.leg_offsets[None, :])


def starting_poses(model, theta, measured, readings):
    """For positions only: each pose by forward kinematics on the guess of the parameters,
    ``(K, 12)`` (position and ``R.ravel()``), started at the measured position with the
    orientation that best fits the readings there; ``ValueError`` naming the poses where
    Newton does not converge."""
    fk = _fitted_forward_kinematics(model, theta, measured, readings)
    bad = np.flatnonzero(~np.asarray(fk.converged))
    if bad.size:
        raise ValueError(
            f"leg_readings: forward kinematics does not converge at pose(s) "
            f"{(bad[:5] + 1).tolist()} (counted from 1) from the measured position: readings "
            "outside the machine's reach, or a position that does not go with them"
        )
    return jnp.concatenate([fk.position, fk.rotation.reshape(-1, 9)], axis=1)


def calibrate(
    platform: Platform,
    measured_poses,
    leg_readings,
    *,
    parametrisation: Parametrisation = "zxz",
    instrument: bool = False,
    instrument_guess=None,
    target_platform=None,
    rank_rtol: float = RANK_RTOL,
    max_std: float | None = None,
    reading_std: float | None = None,
    position_std: float | None = None,
    orientation_std: float | None = None,
    max_steps: int = 100,
) -> CalibrationResult:
    """Identify the as-built anchors and leg offsets (and the instrument's frame) by
    Levenberg–Marquardt (optimistix) on the residual of the module, its Jacobian by jacfwd.

    Args:
        platform: the nominal machine (its ``leg_offsets`` the starting offsets).
        measured_poses: ``(K, m)`` poses of the platform frame as measured, in the
            instrument's frame (the base frame unless ``instrument``), m and rad, in
            ``parametrisation``; or ``(K, 3)`` positions of the target alone.
        leg_readings: ``(K, 6)`` what each leg's encoder read at that pose, m.
        parametrisation: of the measured orientations (see `gsp_jax._parametrisations`).
        instrument: also estimate the instrument's frame relative to the base (6 parameters).
        instrument_guess: ``(t, r)`` of it, ``(6,)``, m and rad (rotation vector), the start
            of the estimate and, without ``instrument``, its known value (default identity).
        target_platform: for positions, the target on the plate, platform frame, m (default
            the plate centre P).
        rank_rtol: the test of an unseen direction, [`RANK_RTOL`][gsp_jax.RANK_RTOL].
        max_std: the largest standard deviation of an identified direction, m (default
            `MAX_STD_SHARE` of the characteristic length).
        reading_std, position_std, orientation_std: the measurement noise, standard
            deviations of each leg reading (m), of each measured position coordinate (m) and
            of each measured orientation coordinate (rad; a quaternion's components): given
            (any of them; the others 0), each pose's residuals are weighted by the inverse
            square root of their covariance, so that noise in the measured poses, which
            moves all six of a pose's residuals together, is accounted for in the estimate
            and its standard deviations (the implicit-loop weighting of Wampler, Hollerbach
            & Arai 1995, to first order). Without, the residuals count as independent and
            equally noisy, which makes the standard deviations optimistic where the pose
            noise is not small against the readings'.
        max_steps: solver step limit.

    Returns:
        a [`CalibrationResult`][gsp_jax.CalibrationResult]. A pose set that does not see every
        parameter is solved in the combinations it sees, the others held at the nominal and reported
        (``identifiable`` False, ``unidentifiable`` naming them); fewer residuals than identifiable
        combinations raise ``ValueError``.
    """
    import optimistix as optx  # here, not at the top: it adds half a second to every import

    kind = _check_data(measured_poses, leg_readings, parametrisation)
    dtype = _dtype(platform)
    measured = jnp.asarray(measured_poses, dtype)
    readings = jnp.asarray(leg_readings, dtype)
    length = characteristic_length(platform)
    guess = jnp.zeros(6, dtype) if instrument_guess is None else jnp.asarray(instrument_guess)
    check_array("instrument_guess", guess, (6,))
    target = jnp.zeros(3, dtype) if target_platform is None else jnp.asarray(target_platform)
    check_array("target_platform", target, (3,))
    model = CalibrationModel(platform, length, guess.astype(dtype), target.astype(dtype))
    n = 48 if instrument else 42
    names = calibration_parameter_names(instrument)
    G, fixed = gauge_basis(platform, kind, instrument, target)
    theta0 = jnp.zeros(n, dtype)
    if kind == "position":
        guesses = starting_poses(model, theta0, measured, readings)
    else:
        guesses = jnp.zeros((measured.shape[0], 0), dtype)
    options = dict(kind=kind, parametrisation=parametrisation)
    data = (measured, readings, guesses)
    stds = (reading_std, position_std, orientation_std)
    unweighted = all(x is None for x in stds)
    weights = _weights(model, theta0, data, stds, options)
    before = np.asarray(residuals(model, theta0, *data, **options))

    def jacobian(theta):
        J = weights @ np.asarray(pose_jacobians(model, theta, *data, **options))
        return J.reshape(-1, n) @ G

    J0 = jacobian(theta0)
    _, s0, Vt0 = np.linalg.svd(J0, full_matrices=False)
    m = J0.shape[0]
    limit = MAX_STD_SHARE * float(length) if max_std is None else max_std
    check_array("max_std", limit, (), positive=True)
    rank = int(np.sum(s0 > rank_rtol * s0[0]))

    def solve(rank):
        _check_rank(rank, m, measured.shape[0])
        basis = jnp.asarray(G @ Vt0[:rank].T, dtype)  # theta = basis @ w
        solution = _solve(optx, model, basis, data, weights, kind, parametrisation, max_steps)
        return solution, basis

    def weighted(theta):
        return np.einsum("kij,kj->ki", weights, residuals(model, theta, *data, **options))

    solution, basis = solve(rank)
    # The directions the noise leaves too uncertain: held at the nominal, solved again.
    noise = np.sqrt(np.sum(weighted(basis @ solution.value) ** 2) / (m - rank))
    seen = int(np.sum(noise / s0[:rank] <= limit))
    if seen < rank:
        rank = seen
        solution, basis = solve(rank)
    theta = basis @ solution.value
    after = np.asarray(residuals(model, theta, *data, **options))
    J = jacobian(theta)
    s = np.linalg.svd(J, compute_uv=False)
    noise_var = float(np.sum(weighted(theta) ** 2)) / (m - rank)
    # Covariance in the identified combinations, mapped back to the parameters.
    U_r = G @ Vt0[:rank].T
    _, s_r, Vt_r = np.linalg.svd(J @ Vt0[:rank].T, full_matrices=False)
    cov_w = (Vt_r.T / s_r**2) @ Vt_r * noise_var
    scale = np.ones(n)
    scale[45:48] = 1 / float(length)  # the instrument's rotation back to radians
    covariance = scale[:, None] * (U_r @ cov_w @ U_r.T) * scale[None, :]
    estimates = np.asarray(theta) * scale
    null = sparse_basis(G @ Vt0[rank:].T)
    converged = solution.result == optx.RESULTS.successful
    if kind == "position":
        converged = converged & _fk_converged(model, theta, data)
    identified, t_instr, R_instr = corrected(model, theta)
    instrument_frame = None
    if instrument:
        rotvec = np.asarray(coordinates_from_rotation(R_instr, "rotvec"))
        instrument_frame = np.concatenate([np.asarray(t_instr), rotvec])
    return CalibrationResult(
        platform=identified,
        parameter_names=names,
        estimates=estimates,
        std=np.sqrt(np.clip(np.diag(covariance), 0, None)),
        covariance=covariance,
        instrument_frame=instrument_frame,
        residuals_before=before,
        residuals_after=after,
        noise_std=float(np.sqrt(np.sum(after**2) / (m - rank))),
        noise_ratio=None if unweighted else float(np.sqrt(noise_var)),
        singular_values=s,
        rank=rank,
        unidentifiable=tuple(describe_direction(null[:, k], names) for k in range(null.shape[1])),
        null_directions=null,
        gauge=fixed,
        observability=observability_indices(s, m),
        converged=bool(converged),
        steps=int(solution.stats["num_steps"]),
        kind=kind,
        suspect_poses=suspect_poses(weighted(theta), J @ Vt0[:rank].T),
    )


def suspect_poses(weighted_residuals: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """The poses with a residual beyond [`SUSPECT_SIGMA`][gsp_jax.SUSPECT_SIGMA] standard
    deviations, found one at a time. Each pose's residuals ``(K, rows)`` are standardised by their
    block of the hat matrix of ``jacobian`` ``(K * rows, n)``: ``(I - H_kk)^-1/2 r_k``, unit
    variance in a linear model (a pose set aside is predicted by the others, ``(I + J_k A
    J_k^T)^-1/2``); the noise comes from the median pose (its mean square over the chi-square median
    per degree of freedom). The worst pose beyond the threshold is set aside, the (linearised) fit
    redone without it, and the test repeated, so that one bad pose neither hides itself by inflating
    the noise nor condemns the poses it pulls."""
    from scipy.stats import chi2

    K, rows = weighted_residuals.shape
    J = jacobian.reshape(K, rows, -1)
    keep = np.ones(K, bool)
    suspects: list[int] = []
    while keep.sum() * rows > J.shape[-1] + rows:
        J_keep = J[keep].reshape(-1, J.shape[-1])
        step = np.linalg.lstsq(J_keep, weighted_residuals[keep].ravel(), rcond=None)[0]
        r = weighted_residuals - J @ step  # the fit to the kept poses, linearised
        hat = np.einsum("kri,ij,ksj->krs", J, np.linalg.pinv(J_keep.T @ J_keep), J)
        sign = np.where(keep, -1.0, 1.0)[:, None, None]  # fitted: I - H; predicted: I + H
        values, vectors = np.linalg.eigh(np.eye(rows) + sign * hat)
        inverse_root = np.einsum(
            "kri,ki,ksi->krs", vectors, 1 / np.sqrt(np.clip(values, 1e-12, None)), vectors
        )
        z = np.einsum("krs,ks->kr", inverse_root, r)
        noise = np.sqrt(np.median(np.mean(z[keep] ** 2, axis=1)) / (chi2.ppf(0.5, rows) / rows))
        score = np.where(keep, np.max(np.abs(z), axis=1) / noise, 0.0)
        worst = int(np.argmax(score))
        if score[worst] <= SUSPECT_SIGMA:
            break
        suspects.append(worst)
        keep[worst] = False
    return np.asarray(sorted(suspects), int)


def _check_rank(rank: int, m: int, poses: int) -> int:
    if m <= rank:
        raise ValueError(
            f"measured_poses: {poses} poses give {m} residuals, no more than the {rank} "
            "parameter combinations they identify: measure more poses"
        )
    return rank


def _weights(model, theta, data, stds, options):
    """The whitening of each pose's residuals (`whitening`) where a noise is stated,
    else the identity, ``(K, rows, rows)``, NumPy."""
    measured, readings, _ = data
    rows = 6 if options["kind"] == "pose" else 3
    if all(x is None for x in stds):
        return np.broadcast_to(np.eye(rows), (len(readings), rows, rows))
    for name, value in zip(("reading_std", "position_std", "orientation_std"), stds, strict=True):
        if value is not None:
            check_array(name, value, ())
            if not value >= 0:
                raise ValueError(f"{name}: a standard deviation >= 0, got {value}")
    reading, position, orientation = (0.0 if x is None else float(x) for x in stds)
    noise = np.concatenate([np.full(6, reading), np.full(3, position)])
    noise = np.concatenate([noise, np.full(measured.shape[1] - 3, orientation)])
    W = np.asarray(whitening(model, theta, *data, jnp.asarray(noise, measured.dtype), **options))
    if not np.all(np.isfinite(W)):
        raise ValueError(
            "reading_std, position_std, orientation_std: these noises leave some pose's "
            "residuals without variance (give reading_std > 0)"
        )
    return W


def _solve(optx, model, basis, data, weights, kind, parametrisation, max_steps):
    """Levenberg–Marquardt over ``w``, ``theta = basis @ w``, from the nominal."""
    dtype = basis.dtype
    tol = float(jnp.finfo(dtype).eps) ** 0.5
    return optx.least_squares(
        _solver_residuals,
        optx.LevenbergMarquardt(rtol=tol, atol=tol * float(model.length) * 1e-3),
        jnp.zeros(basis.shape[1], dtype),
        args=(model, basis, data, jnp.asarray(weights, dtype), kind, parametrisation),
        max_steps=max_steps,
        throw=False,
    )


def _solver_residuals(w, args):
    # One function for every call, so that optimistix's compiled solve is reused; the strings
    # in ``args`` are static to its filter_jit.
    model, basis, data, weights, kind, parametrisation = args
    r = residuals(model, basis @ w, *data, kind=kind, parametrisation=parametrisation)
    return jnp.einsum("kij,kj->ki", weights, r).ravel()


def _fk_converged(model, theta, data) -> bool:
    measured, readings, guesses = data
    platform = corrected(model, theta)[0]

    def one(q, guess):
        return forward_kinematics(platform, q, guess, parametrisation="matrix").converged

    return bool(
        np.all(np.asarray(jax.vmap(one)(readings - platform.leg_offsets[None, :], guesses)))
    )
