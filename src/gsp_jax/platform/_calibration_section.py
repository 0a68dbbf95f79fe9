"""The calibration section of a machine: what calibration identified, kept beside the nominal
platform in its file (see [`calibrate`][gsp_jax.calibrate])."""

from typing import NamedTuple

import numpy as np


class CalibrationSection(NamedTuple):
    """The ``calibration`` section of a platform file: what [`calibrate`][gsp_jax.calibrate] found.

    Attributes:
        leg_offsets: encoder reading minus true leg length, per leg, m, ``(6,)`` (required).
        leg_offset_std: their standard deviations, m, ``(6,)``.
        base_anchor_std, platform_anchor_std: standard deviations of the identified anchors,
            m, ``(6, 3)`` (base in the world frame, platform in the platform frame).
        residual_rms: RMS residual of the fit, m (leg readings, or positions for a
            position-only instrument).
        poses: how many measured poses the fit used.
        instrument_frame: where the fit placed the measuring instrument, ``(t, r)`` in the
            world frame (m, rotation vector in rad), ``(6,)``, if it estimated it.
    """

    leg_offsets: np.ndarray
    leg_offset_std: np.ndarray | None = None
    base_anchor_std: np.ndarray | None = None
    platform_anchor_std: np.ndarray | None = None
    residual_rms: float | None = None
    poses: int | None = None
    instrument_frame: np.ndarray | None = None
