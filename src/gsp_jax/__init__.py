"""gsp_jax: differentiable, batched kinematics and dynamics of the Gough–Stewart platform."""

from importlib.metadata import PackageNotFoundError, version

from ._design import DesignObjective as DesignObjective
from ._design import DesignProblem as DesignProblem
from ._design import DesignResult as DesignResult
from ._design import DesignTerms as DesignTerms
from ._design import Optimiser as Optimiser
from ._design import design_objective as design_objective
from ._design import design_problem as design_problem
from ._design import design_terms as design_terms
from ._design import evaluate_design as evaluate_design
from ._design import optimise_design as optimise_design
from ._design import smooth_max as smooth_max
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
from ._io import load_platform as load_platform
from ._io import platform_to_dict as platform_to_dict
from ._io import write_forces_csv as write_forces_csv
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
from ._lagrange import actuator_forces_lagrange as actuator_forces_lagrange
from ._lagrange import bias_forces as bias_forces
from ._lagrange import forward_dynamics as forward_dynamics
from ._lagrange import kinetic_energy as kinetic_energy
from ._lagrange import mass_matrix as mass_matrix
from ._lagrange import potential_energy as potential_energy
from ._layouts import LAYOUTS as LAYOUTS
from ._layouts import CubicLayout as CubicLayout
from ._layouts import FreeLayout as FreeLayout
from ._layouts import SemiRegularLayout as SemiRegularLayout
from ._layouts import SymmetricLayout as SymmetricLayout
from ._layouts import initial_layout as initial_layout
from ._layouts import layout_platform as layout_platform
from ._layouts import semi_regular_platform as semi_regular_platform
from ._paper import PAPER_TABLE2 as PAPER_TABLE2
from ._paper import PAPER_TABLE3 as PAPER_TABLE3
from ._paper import PaperExample as PaperExample
from ._paper import paper_example as paper_example
from ._platform import Platform as Platform
from ._platform import paper_platform as paper_platform
from ._platform import paper_poses as paper_poses
from ._rotations import euler_angles as euler_angles
from ._rotations import euler_rate_matrix as euler_rate_matrix
from ._rotations import rotation_matrix as rotation_matrix
from ._rotations import so3_exp as so3_exp
from ._stiffness import cartesian_compliance as cartesian_compliance
from ._stiffness import cartesian_stiffness as cartesian_stiffness
from ._sweeps import SizingReport as SizingReport
from ._sweeps import TrajectoryCheck as TrajectoryCheck
from ._sweeps import WorkspaceMap as WorkspaceMap
from ._sweeps import check_trajectory as check_trajectory
from ._sweeps import orientation_grid as orientation_grid
from ._sweeps import platform_sweep as platform_sweep
from ._sweeps import position_grid as position_grid
from ._sweeps import sizing_report as sizing_report
from ._sweeps import stack_platforms as stack_platforms
from ._sweeps import sweep as sweep
from ._sweeps import workspace_map as workspace_map
from ._trajectory import Spline as Spline
from ._trajectory import dense_times as dense_times
from ._trajectory import evaluate_spline as evaluate_spline
from ._trajectory import fit_spline as fit_spline
from ._trajectory import paper_track as paper_track
from ._trajectory import read_trajectory_csv as read_trajectory_csv
from ._trajectory import sample_spline as sample_spline
from ._trajectory import trajectory_from_csv as trajectory_from_csv

try:
    __version__ = version("gsp_jax")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"
