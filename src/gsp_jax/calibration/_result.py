"""The calibration's result: the identified platform, its uncertainties, and its report
(text summary, the platform file's section, JSON)."""

from typing import NamedTuple

import numpy as np

from ..platform._calibration_section import CalibrationSection
from ..platform._platform import Platform
from ._model import SUSPECT_SIGMA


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
        # Pose residuals are readings, in the actuator's unit; position residuals are metres.
        unit = self.platform.actuation.coordinate_unit if self.kind == "pose" else "m"
        lines = [
            f"Calibration from {len(self.residuals_after)} poses ({what}): RMS residual "
            f"{self.rms_before:.3e} {unit} before, {self.rms_after:.3e} {unit} after "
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
        # millimetres for lengths, degrees for angles (a servo's zero): the units people set
        label, scale = ("Leg offsets [mm]", 1e3)
        if self.platform.actuation.coordinate_unit == "rad":
            label, scale = ("Servo zero offsets [deg]", 180 / np.pi)
        lines.append(
            f"{label}: "
            + ", ".join(
                f"{o * scale:+.4f}±{s * scale:.4f}"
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
