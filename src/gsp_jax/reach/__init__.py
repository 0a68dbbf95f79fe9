"""What a machine reaches: each check by name, the home pose, the nearest reachable pose and
the datasheet (travel, tilt, workspace volume, and where rated load, stiffness, resolution
and speed)."""

from ._capability import LoadCapacity as LoadCapacity
from ._checks import CHECKS as CHECKS
from ._checks import Reachability as Reachability
from ._checks import reachable as reachable
from ._datasheet import AXES as AXES
from ._datasheet import Datasheet as Datasheet
from ._datasheet import datasheet as datasheet
from ._home import home_pose as home_pose
from ._nearest import STATUSES as STATUSES
from ._nearest import NearestPoses as NearestPoses
from ._nearest import nearest_reachable as nearest_reachable
