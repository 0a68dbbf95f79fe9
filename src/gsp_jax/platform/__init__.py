"""The Platform pytree: the machine's geometry, mass and limits, validated once."""

from ._calibration_section import CalibrationSection as CalibrationSection
from ._platform import Platform as Platform
from ._platform import actuator_limits as actuator_limits
from ._platform import leg_readings as leg_readings
from ._platform import paper_platform as paper_platform
from ._platform import paper_poses as paper_poses
