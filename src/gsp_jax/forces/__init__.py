"""The actuator forces of eq. (15): one state, a twist, a batch, and the flagged analysis."""

from .._batching._map import EntrywiseFallbackWarning as EntrywiseFallbackWarning
from ._analysis import ForceAnalysis as ForceAnalysis
from ._analysis import force_analysis as force_analysis
from ._forces import actuator_forces as actuator_forces
from ._forces import actuator_forces_batch as actuator_forces_batch
from ._forces import actuator_forces_twist as actuator_forces_twist
from ._loads import STANDARD_GRAVITY as STANDARD_GRAVITY
from ._loads import Loads as Loads
from ._state_checks import NearSingularWarning as NearSingularWarning
from ._wrench import platform_wrench as platform_wrench
