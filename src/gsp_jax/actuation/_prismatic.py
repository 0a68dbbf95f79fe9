"""Prismatic legs, the paper's: the actuator coordinate is the leg's length.

``q_i = |p + R b_i - a_i|`` (m), ``Ψ_i = |l_i|² - q_i²`` (1), ``∂Ψ_i/∂q_i = -2 q_i``; the
encoder reads ``q_i + leg_offsets_i`` and ``[leg_min, leg_max]`` bounds the readings
([`Platform`][gsp_jax.Platform]'s fields); Q_i is the force along the leg, N, positive when it
pushes B_i away from A_i. Legs with mass ([`Legs`][gsp_jax.Legs]) and joint friction
([`JointFriction`][gsp_jax.JointFriction]) model this kind of leg.
"""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
from jax import Array

from ._actuation import Actuation


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Prismatic(Actuation):
    """A leg whose length is driven (a screw, a hydraulic cylinder): no parameters of its own
    beyond the platform's stroke limits and encoder offsets."""

    name = "prismatic"
    coordinate_unit = "m"
    force_unit = "N"
    leg_bodies = True
    positive_coordinates = True

    def psi(self, platform, q: Array, legs_world: Array) -> Array:
        return jnp.sum(legs_world**2, axis=-1) - q**2

    def coordinates(self, platform, legs_world: Array) -> Array:
        return jnp.linalg.norm(legs_world, axis=-1)

    def psi_q_derivative(self, platform, q: Array, legs_world: Array) -> Array:
        return -2 * q

    def readings(self, platform, q: Array) -> Array:
        return q + _per_leg(platform.leg_offsets, q)

    def from_readings(self, platform, readings: Array) -> Array:
        return readings - _per_leg(platform.leg_offsets, readings)

    def limits(self, platform) -> tuple[Array, Array]:
        return platform.leg_min, platform.leg_max


def _per_leg(values: Array, like: Array) -> Array:
    """``values`` ``(6,)`` shaped ``(1, ..., 1, 6)`` against a batch ``like`` ``(..., 6)``
    (explicit, for strict rank promotion)."""
    return jnp.reshape(values, (1,) * (jnp.ndim(like) - jnp.ndim(values)) + values.shape)
