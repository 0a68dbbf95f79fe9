"""The home pose: every actuator at the middle of its range, found by forward kinematics."""

import jax.numpy as jnp
import numpy as np

from ..calibration._plan import mid_stroke_pose
from ..kinematics._kinematics import forward_kinematics
from ..platform._platform import Platform, actuator_limits
from ..poses._parametrisations import Parametrisation


def home_pose(platform: Platform, parametrisation: Parametrisation = "zxz") -> np.ndarray:
    """The pose at which every reading is mid-range (prismatic legs: mid-stroke lengths; cranks:
    the middle of ``crank_limits``), m and rad, in ``parametrisation``: forward kinematics of
    those coordinates from the level mid-range pose (`mid_stroke_pose`). ``ValueError`` where
    the platform has no limits or forward kinematics does not converge."""
    low, high = (np.asarray(x, float) for x in actuator_limits(platform))
    guess = mid_stroke_pose(platform, parametrisation)
    dtype = jnp.asarray(platform.base_anchors).dtype
    readings = jnp.asarray((low + high) / 2, dtype)
    q = platform.actuation.from_readings(platform, readings)
    fk = forward_kinematics(platform, q, jnp.asarray(guess, dtype), parametrisation=parametrisation)
    if not bool(fk.converged):
        raise ValueError(
            "home: forward kinematics of the mid-range readings did not converge from the "
            f"level mid-range pose {np.round(guess, 4).tolist()} "
            f"(residual {float(fk.residual):.3g})"
        )
    return np.asarray(fk.rho)
