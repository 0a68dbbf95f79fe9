"""Calibration of the kinematic parameters, its planning, and tolerance analysis."""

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
