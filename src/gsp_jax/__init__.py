"""gsp_jax: differentiable, batched kinematics and dynamics of the Gough–Stewart platform."""

from importlib.metadata import PackageNotFoundError, version

from ._dynamics import STANDARD_GRAVITY as STANDARD_GRAVITY
from ._dynamics import ForceAnalysis as ForceAnalysis
from ._dynamics import NearSingularWarning as NearSingularWarning
from ._dynamics import RigidMotion as RigidMotion
from ._dynamics import actuator_forces as actuator_forces
from ._dynamics import actuator_forces_batch as actuator_forces_batch
from ._dynamics import actuator_forces_twist as actuator_forces_twist
from ._dynamics import force_analysis as force_analysis
from ._dynamics import k1_matrix as k1_matrix
from ._dynamics import motion_from_euler as motion_from_euler
from ._dynamics import platform_wrench as platform_wrench
from ._jaccheck import JacobianCheckReport as JacobianCheckReport
from ._jaccheck import check_jacobian as check_jacobian
from ._kinematics import NEAR_SINGULAR_CONDITION as NEAR_SINGULAR_CONDITION
from ._kinematics import ForwardKinematicsResult as ForwardKinematicsResult
from ._kinematics import SingularityMeasures as SingularityMeasures
from ._kinematics import analytic_jacobian as analytic_jacobian
from ._kinematics import characteristic_length as characteristic_length
from ._kinematics import forward_kinematics as forward_kinematics
from ._kinematics import jacobians as jacobians
from ._kinematics import leg_lengths as leg_lengths
from ._kinematics import leg_vectors as leg_vectors
from ._kinematics import psi as psi
from ._kinematics import sample_poses as sample_poses
from ._kinematics import singularity_measures as singularity_measures
from ._kinematics import twist_jacobian as twist_jacobian
from ._paper import PAPER_TABLE2 as PAPER_TABLE2
from ._paper import PAPER_TABLE3 as PAPER_TABLE3
from ._paper import PaperExample as PaperExample
from ._paper import paper_example as paper_example
from ._platform import Platform as Platform
from ._platform import paper_platform as paper_platform
from ._platform import paper_poses as paper_poses
from ._platform import semi_regular_platform as semi_regular_platform
from ._rotations import euler_angles as euler_angles
from ._rotations import euler_rate_matrix as euler_rate_matrix
from ._rotations import rotation_matrix as rotation_matrix
from ._rotations import so3_exp as so3_exp

try:
    __version__ = version("gsp_jax")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"
