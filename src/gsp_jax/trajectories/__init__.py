"""Trajectories: splines, logged CSV poses and their rates, smoothing and derivative noise."""

from ._content_times import content_times as content_times
from ._csv import MAX_PLAUSIBLE_TILT as MAX_PLAUSIBLE_TILT
from ._csv import QUATERNION_NORM_TOLERANCE as QUATERNION_NORM_TOLERANCE
from ._csv import TrajectoryLog as TrajectoryLog
from ._csv import pose_columns as pose_columns
from ._csv import read_trajectory as read_trajectory
from ._csv import read_trajectory_csv as read_trajectory_csv
from ._csv import read_trajectory_rates as read_trajectory_rates
from ._csv import trajectory_from_csv as trajectory_from_csv
from ._derivative_noise import NOISE_WARNING_FRACTION as NOISE_WARNING_FRACTION
from ._derivative_noise import DerivativeNoise as DerivativeNoise
from ._derivative_noise import derivative_noise as derivative_noise
from ._smoothing import printed_resolution as printed_resolution
from ._smoothing import rates_from_samples as rates_from_samples
from ._smoothing import smooth_samples as smooth_samples
from ._splines import Spline as Spline
from ._splines import dense_times as dense_times
from ._splines import evaluate_spline as evaluate_spline
from ._splines import fit_spline as fit_spline
from ._splines import paper_track as paper_track
from ._splines import sample_spline as sample_spline
