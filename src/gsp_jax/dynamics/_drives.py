"""From leg force and motion to what a ball-screw drive's motor must deliver.

A motor turns a screw of lead ``p`` (m per revolution) directly; the nut drives the leg:
``ω_m = 2π q̇ / p``. The torque the load needs is ``Q p / (2π η)`` while the motor drives the
load (``Q q̇ ≥ 0``) and ``Q p η / (2π)`` while the load back-drives the motor (``Q q̇ < 0``),
plus ``(J_motor + J_screw) ω̇_m`` to accelerate the rotating parts. Current ``I = τ / k_t``,
terminal voltage ``U = k_t ω_m + R I`` (SI units, where the back-EMF constant equals the torque
constant), electrical power ``U I = τ ω_m + R I²``. Inductance, iron losses and the
efficiency's dependence on speed and load are left out.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jaxtyping import ArrayLike, Float


class BallScrewDrive(NamedTuple):
    """A motor on a ball screw; each field a scalar or one value per leg.

    Attributes:
        lead: m of travel per screw revolution.
        efficiency: of the screw, in (0, 1], the same driving and back-driven.
        motor_inertia, screw_inertia: kg m², about the screw axis.
        torque_constant: N m/A (= V s/rad).
        resistance: winding resistance, Ω.
        peak_torque: optional, the most torque the motor gives, N m (the datasheet's load
            capacity: see `gsp_jax.ActuatorRatings`).
        max_speed: optional, the motor's top speed, rad/s (the datasheet's speed).
    """

    lead: ArrayLike
    efficiency: ArrayLike
    motor_inertia: ArrayLike
    screw_inertia: ArrayLike
    torque_constant: ArrayLike
    resistance: ArrayLike
    peak_torque: ArrayLike | None = None
    max_speed: ArrayLike | None = None


class DriveRequirements(NamedTuple):
    """What each motor must deliver, arrays shaped like the leg forces.

    Attributes:
        speed: motor speed, rad/s.
        torque: motor torque, N m.
        current: A.
        voltage: terminal voltage, V.
        electrical_power: ``U I``, W (negative: regenerating).
    """

    speed: Array
    torque: Array
    current: Array
    voltage: Array
    electrical_power: Array


def check_drive(drive: BallScrewDrive) -> None:
    """Concrete values only: finite scalars or (6,), inertias >= 0, the rest > 0 (the optional
    ``peak_torque`` and ``max_speed`` where given), η <= 1."""
    check_motor_fields(drive)


def check_motor_fields(record) -> None:
    """A motor model's fields (a drive's, a servo's; concrete values only): finite scalars or
    (6,), those named ``*inertia`` >= 0, ``efficiency`` in (0, 1], the rest > 0;
    ``ValueError`` naming the class and the field."""
    kind = type(record).__name__
    for name, value in record._asdict().items():
        if value is None or isinstance(value, jax.core.Tracer):
            continue
        arr = np.asarray(value, dtype=float)
        if arr.shape not in ((), (6,)) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{kind}.{name}: expected a finite scalar or (6,), got {arr}")
        in_range = arr >= 0 if name.endswith("inertia") else arr > 0
        if not np.all(in_range) or (name == "efficiency" and np.any(arr > 1)):
            bounds = (
                ">= 0"
                if name.endswith("inertia")
                else "in (0, 1]"
                if name == "efficiency"
                else "> 0"
            )
            raise ValueError(f"{kind}.{name}: must be {bounds}, got {arr}")


def drive_requirements(
    drive: BallScrewDrive,
    force: Float[ArrayLike, "*batch 6"],
    leg_velocity: Float[ArrayLike, "*batch 6"],
    leg_acceleration: Float[ArrayLike, "*batch 6"],
) -> DriveRequirements:
    """Motor speed, torque, current, voltage and electrical power for leg forces and motions.

    Args:
        drive: the drive of every leg (or per-leg parameters).
        force: actuator force Q along each leg, N (pushing-positive), ``(..., 6)``.
        leg_velocity, leg_acceleration: q̇ in m/s and q̈ in m/s², ``(..., 6)``.
    """
    check_drive(drive)
    Q, q_dot, q_ddot = (jnp.asarray(x) for x in (force, leg_velocity, leg_acceleration))
    ratio = 2 * jnp.pi / jnp.asarray(drive.lead, Q.dtype)  # rad per metre
    speed, accel = ratio * q_dot, ratio * q_ddot
    eta = jnp.asarray(drive.efficiency, Q.dtype)
    driving = Q * q_dot >= 0
    load_torque = Q / ratio * jnp.where(driving, 1 / eta, eta)
    inertia = jnp.asarray(drive.motor_inertia, Q.dtype) + jnp.asarray(drive.screw_inertia, Q.dtype)
    torque = load_torque + inertia * accel
    current = torque / jnp.asarray(drive.torque_constant, Q.dtype)
    voltage = jnp.asarray(drive.torque_constant, Q.dtype) * speed + current * jnp.asarray(
        drive.resistance, Q.dtype
    )
    return DriveRequirements(speed, torque, current, voltage, voltage * current)
