"""What acts on the platform besides its actuators, as one pytree: the working wrench, gravity,
the joints' friction and the legs' mass.

Every per-state program takes one [`Loads`][gsp_jax.Loads] rather than its parts one by one, so that
adding a load touches the bundle and its readers, not every signature between them. Absent
parts are ``None``: an empty subtree, folded away by the entrywise evaluation.
"""

from typing import NamedTuple

from jax import Array
from jaxtyping import ArrayLike

from ..legs._friction import JointFriction
from ..legs._legs import Legs

#: Standard gravity, m/s².
STANDARD_GRAVITY = 9.80665


class Loads(NamedTuple):
    """The loads on the platform at one state (a pytree; fields may be batched under vmap).

    Attributes:
        external_wrench: working wrench ``(f_world, m_world)`` at P, N and N m, ``(6,)``, or
            None (no working wrench).
        gravity: m/s² along -z of the world (0 switches gravity off).
        friction: [`JointFriction`][gsp_jax.JointFriction], or None.
        legs: [`Legs`][gsp_jax.Legs] (masses and inertias), or None (massless legs).
    """

    external_wrench: Array | None = None
    gravity: ArrayLike = STANDARD_GRAVITY
    friction: JointFriction | None = None
    legs: Legs | None = None


def batch_states(rho, rho_dot, rho_ddot, loads: Loads) -> tuple[tuple, Loads]:
    """The arrays that vary per state (``(..., 6)`` each) and the loads shared by all: a wrench
    with batch dimensions travels with the states, one of shape ``(6,)`` (or none) stays
    shared."""
    wrench = loads.external_wrench
    if wrench is not None and wrench.ndim > 1:
        return (rho, rho_dot, rho_ddot, wrench), loads._replace(external_wrench=None)
    return (rho, rho_dot, rho_ddot), loads


def state_of(states: tuple, loads: Loads):
    """The inverse of `batch_states` for one state: ``(rho, rho_dot, rho_ddot, loads)``."""
    rho, rho_dot, rho_ddot, *wrench = states
    if wrench:
        loads = loads._replace(external_wrench=wrench[0])
    return rho, rho_dot, rho_ddot, loads
