"""The legs' own models: cylinder-and-piston legs with mass, and the joints' friction (for an
actuation whose legs have those bodies, `Actuation.leg_bodies`)."""

from ._friction import JointFriction as JointFriction
from ._legs import Legs as Legs
