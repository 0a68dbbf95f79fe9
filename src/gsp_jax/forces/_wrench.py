"""The platform's gravity, working and inertia wrench F1 of eq. (12), from eqs. (2)-(7).

``F1 = (P1_world, M01_body)``: the force in the world frame and the moment about P in the
platform frame, dual to the twist coordinates ``δx = (δp_world, δγ_body)``. Gravity acts
along -z of the world frame; ``external_wrench = (f_world, m_world)`` is the working force
P_H at P and its moment about P, both in the world frame.
"""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..platform._platform import Platform
from ..poses._motion import RigidMotion
from ._loads import STANDARD_GRAVITY


def platform_wrench(
    platform: Platform,
    motion: RigidMotion,
    *,
    external_wrench: Float[ArrayLike, "6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
) -> Float[Array, "6"]:
    """F1 of eq. (12): the platform's gravity, working and inertia wrench.

    ``P1 = G1 + P_H + Φ1`` (6) in the world frame, with ``Φ1 = -m a_C`` (3) and
    ``a_C = a_P + R (ε × c + ω × (ω × c))``; ``M01 = c × G1 + M_H + L01`` (2), (7) in the
    platform frame about P, with ``L01 = -J ε - ω × J ω + c × Φ1`` (4), (5).

    Returns:
        ``(P1_world [N], M01_body [N m])``, shape ``(6,)``.
    """
    R = motion.rotation
    dtype = R.dtype
    omega, epsilon, com = motion.omega_body, motion.epsilon_body, platform.com
    J = platform.inertia
    a_com_world = motion.acceleration + R @ (
        jnp.cross(epsilon, com) + jnp.cross(omega, jnp.cross(omega, com))
    )
    gravity_world = jnp.stack([0.0, 0.0, -gravity]).astype(dtype) * platform.mass
    inertia_world = -platform.mass * a_com_world
    if external_wrench is None:
        external_wrench = jnp.zeros(6, dtype)
    external_wrench = jnp.asarray(external_wrench, dtype)
    force_world = gravity_world + external_wrench[:3] + inertia_world
    moment_body = (
        jnp.cross(com, R.T @ (gravity_world + inertia_world))
        + R.T @ external_wrench[3:]
        - J @ epsilon
        - jnp.cross(omega, J @ omega)
    )
    return jnp.concatenate([force_world, moment_body])
