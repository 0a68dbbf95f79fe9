"""Starting poses for the position-only fit: forward kinematics from the readings, started
from each measured position with a fitted orientation."""

import jax
import jax.numpy as jnp
import numpy as np

from ..kinematics._kinematics import (
    forward_kinematics,
    psi_pose,
    twist_jacobian_pose,
)
from ..poses._rotations import so3_exp
from ._model import corrected


def _orientation_fit(platform, p_world, q, R0, iterations: int = 30):
    """The orientation that best fits leg lengths ``q`` with the platform origin held at
    ``p_world``: Gauss–Newton on Ψ over the rotation alone (three unknowns, six equations),
    from ``R0``. Forward kinematics then starts from a pose whose tilt is already near."""

    def step(_, R):
        J = twist_jacobian_pose(platform, p_world, R)[:, 3:]
        dtheta = -jnp.linalg.lstsq(J, psi_pose(platform, q, p_world, R))[0]
        return R @ so3_exp(dtheta)

    return jax.lax.fori_loop(0, iterations, step, R0)


@jax.jit
def _fitted_forward_kinematics(model, theta, measured, readings):
    # Compiled once for every calibration of a shape (a closure jitted per call was not).
    platform, t, R_world_instrument = corrected(model, theta)
    positions = t[None, :] + measured @ R_world_instrument.T

    def one(p, q):
        R = _orientation_fit(platform, p, q, jnp.eye(3, dtype=p.dtype))
        return forward_kinematics(
            platform, q, jnp.concatenate([p, R.ravel()]), parametrisation="matrix"
        )

    return jax.vmap(one)(positions, platform.actuation.from_readings(platform, readings))


def starting_poses(model, theta, measured, readings):
    """For positions only: each pose by forward kinematics on the guess of the parameters,
    ``(K, 12)`` (position and ``R.ravel()``), started at the measured position with the
    orientation that best fits the readings there; ``ValueError`` naming the poses where
    Newton does not converge."""
    fk = _fitted_forward_kinematics(model, theta, measured, readings)
    bad = np.flatnonzero(~np.asarray(fk.converged))
    if bad.size:
        raise ValueError(
            f"leg_readings: forward kinematics does not converge at pose(s) "
            f"{(bad[:5] + 1).tolist()} (counted from 1) from the measured position: readings "
            "outside the machine's reach, or a position that does not go with them"
        )
    return jnp.concatenate([fk.position, fk.rotation.reshape(-1, 9)], axis=1)
