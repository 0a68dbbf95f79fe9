"""Drives and servos, stiffness, and the Lagrange and forward dynamics of the platform."""

from ._drives import BallScrewDrive as BallScrewDrive
from ._drives import DriveRequirements as DriveRequirements
from ._drives import drive_requirements as drive_requirements
from ._lagrange import actuator_forces_lagrange as actuator_forces_lagrange
from ._lagrange import bias_forces as bias_forces
from ._lagrange import forward_dynamics as forward_dynamics
from ._lagrange import kinetic_energy as kinetic_energy
from ._lagrange import mass_matrix as mass_matrix
from ._lagrange import potential_energy as potential_energy
from ._servo import Servo as Servo
from ._servo import ServoRequirements as ServoRequirements
from ._servo import servo_requirements as servo_requirements
from ._stiffness import cartesian_compliance as cartesian_compliance
from ._stiffness import cartesian_stiffness as cartesian_stiffness
