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

This package: the model (``_model``), identifiability (``_identifiability``), the solver
(``_solver``), its result and report (``_result``), the starting poses of a positions-only
fit (``_starting_poses``), measurement files (``_measurements``), planning (``_plan``) and
tolerance analysis (``_tolerance``).
"""

from ._identifiability import observability_indices as observability_indices
from ._measurements import Measurements as Measurements
from ._measurements import read_measurements as read_measurements
from ._measurements import write_poses_csv as write_poses_csv
from ._model import OBSERVABILITY_INDICES as OBSERVABILITY_INDICES
from ._model import RANK_RTOL as RANK_RTOL
from ._model import SUSPECT_SIGMA as SUSPECT_SIGMA
from ._model import calibration_parameter_names as calibration_parameter_names
from ._plan import CalibrationPlan as CalibrationPlan
from ._plan import mid_stroke_pose as mid_stroke_pose
from ._plan import plan_calibration as plan_calibration
from ._result import CalibrationResult as CalibrationResult
from ._solver import calibrate as calibrate
from ._tolerance import MonteCarloErrors as MonteCarloErrors
from ._tolerance import ToleranceMap as ToleranceMap
from ._tolerance import default_tolerance_grid as default_tolerance_grid
from ._tolerance import pose_sensitivity as pose_sensitivity
from ._tolerance import tolerance_map as tolerance_map
from ._tolerance import tolerance_monte_carlo as tolerance_monte_carlo
