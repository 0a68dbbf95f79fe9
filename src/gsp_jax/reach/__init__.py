"""What a machine reaches: each check by name, the home pose, and the nearest reachable pose."""

from ._checks import CHECKS as CHECKS
from ._checks import Reachability as Reachability
from ._checks import reachable as reachable
from ._home import home_pose as home_pose
from ._nearest import STATUSES as STATUSES
from ._nearest import NearestPoses as NearestPoses
from ._nearest import nearest_reachable as nearest_reachable
