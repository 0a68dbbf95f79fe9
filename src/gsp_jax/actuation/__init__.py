"""How a leg is driven: the seam that Ψ, inverse kinematics, limits and readings go through."""

from ._actuation import Actuation as Actuation
from ._prismatic import Prismatic as Prismatic
from ._ratings import ActuatorRatings as ActuatorRatings
from ._ratings import actuator_ratings as actuator_ratings
from ._rotary import Rotary as Rotary
