"""Poses: rotations, orientation parametrisations and the rigid motion of the platform."""

from ._motion import RigidMotion as RigidMotion
from ._motion import k1_matrix as k1_matrix
from ._motion import motion_from_euler as motion_from_euler
from ._parametrisations import PARAMETRISATIONS as PARAMETRISATIONS
from ._parametrisations import body_rate_matrix as body_rate_matrix
from ._parametrisations import convert_pose as convert_pose
from ._parametrisations import coordinates_from_rotation as coordinates_from_rotation
from ._parametrisations import motion_from_pose as motion_from_pose
from ._parametrisations import pose_size as pose_size
from ._parametrisations import rotation_from_coordinates as rotation_from_coordinates
from ._rotations import euler_angles as euler_angles
from ._rotations import euler_rate_matrix as euler_rate_matrix
from ._rotations import rotation_matrix as rotation_matrix
from ._rotations import so3_exp as so3_exp
