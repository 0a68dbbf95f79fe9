"""The machine as a MuJoCo model (MJCF): export, assembled at home, with the library's forces
as its actuators' controls."""

from ._export import ACTUATORS as ACTUATORS
from ._export import pose_qpos as pose_qpos
from ._export import to_mjcf as to_mjcf
from ._export import write_mjcf as write_mjcf
