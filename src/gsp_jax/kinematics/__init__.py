"""Ψ (1), its Jacobians, inverse and forward kinematics, singularity measures, buildability."""

from ._buildability import LayoutCheck as LayoutCheck
from ._buildability import layout_check as layout_check
from ._buildability import polygon_crossings as polygon_crossings
from ._kinematics import NEAR_SINGULAR_CONDITION as NEAR_SINGULAR_CONDITION
from ._kinematics import ForwardKinematicsResult as ForwardKinematicsResult
from ._kinematics import SingularityMeasures as SingularityMeasures
from ._kinematics import actuator_coordinates as actuator_coordinates
from ._kinematics import analytic_jacobian as analytic_jacobian
from ._kinematics import characteristic_length as characteristic_length
from ._kinematics import forward_kinematics as forward_kinematics
from ._kinematics import jacobians as jacobians
from ._kinematics import leg_accelerations as leg_accelerations
from ._kinematics import leg_lengths as leg_lengths
from ._kinematics import leg_vectors as leg_vectors
from ._kinematics import psi as psi
from ._kinematics import sample_poses as sample_poses
from ._kinematics import singularity_measures as singularity_measures
from ._kinematics import twist_jacobian as twist_jacobian
