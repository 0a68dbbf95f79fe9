"""From crank torque and motion to what a rotary leg's servo must deliver, against its
torque–speed line.

A motor turns the crank through a gearbox of ratio ``G`` (motor turns per crank turn):
``ω_m = G q̇``. The torque the load needs at the motor is ``Q / (G η)`` while the motor drives
the crank (``Q q̇ ≥ 0``) and ``Q η / G`` while the load back-drives it, plus ``J_rotor G q̈``
to accelerate the rotor. A DC motor (a hobby servo's, at its rated voltage) gives at most
``τ_stall (1 - |ω_m| / ω_0)`` at speed ``|ω_m|`` (its torque–speed line, ω_0 the no-load
speed): the *line use* ``|τ| / (τ_stall (1 - |ω_m| / ω_0))`` must stay below 1 (infinite at or
beyond the no-load speed). A hobby servo's datasheet gives stall torque and no-load speed at
its output shaft: use them with ``gear_ratio = 1``. Current, heating and the controller's own
limits are left out.
"""

from typing import NamedTuple

import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float

from ._drives import check_motor_fields


class Servo(NamedTuple):
    """A servo motor on each crank; each field a scalar or one value per leg, SI units.

    Attributes:
        stall_torque: the motor's torque at zero speed, N m (at the output with
            ``gear_ratio = 1``; a datasheet's kg cm times 0.0981).
        no_load_speed: the motor's speed at zero torque, rad/s (a datasheet's "0.1 s/60°"
            is (π/3)/0.1 ≈ 10.5 rad/s).
        gear_ratio: motor turns per crank turn, > 0 (default 1).
        efficiency: of the gearbox, in (0, 1], the same driving and back-driven (default 1).
        rotor_inertia: the rotor's inertia about its axis, kg m² (default 0).
    """

    stall_torque: ArrayLike
    no_load_speed: ArrayLike
    gear_ratio: ArrayLike = 1.0
    efficiency: ArrayLike = 1.0
    rotor_inertia: ArrayLike = 0.0


class ServoRequirements(NamedTuple):
    """What each servo must deliver, arrays shaped like the torques.

    Attributes:
        speed: motor speed, rad/s.
        torque: motor torque, N m.
        available: what the torque–speed line allows at that speed, N m (0 at and beyond the
            no-load speed).
        line_use: ``|torque| / available``: within the servo's capability where <= 1.
    """

    speed: Array
    torque: Array
    available: Array
    line_use: Array


def check_servo(servo: Servo) -> None:
    """Concrete values only: finite scalars or (6,), the rotor inertia >= 0, the rest > 0,
    η <= 1; ``ValueError`` naming the field."""
    check_motor_fields(servo)


def servo_requirements(
    servo: Servo,
    torque: Float[ArrayLike, "*batch 6"],
    crank_velocity: Float[ArrayLike, "*batch 6"],
    crank_acceleration: Float[ArrayLike, "*batch 6"],
) -> ServoRequirements:
    """Motor speed and torque, and their place under the torque–speed line.

    Args:
        servo: the servo of every leg (or per-leg parameters).
        torque: Q, the torque on each crank about +u_i, N m, ``(..., 6)``.
        crank_velocity, crank_acceleration: q̇ in rad/s and q̈ in rad/s², ``(..., 6)``.
    """
    check_servo(servo)
    Q, q_dot, q_ddot = (jnp.asarray(x) for x in (torque, crank_velocity, crank_acceleration))
    ratio = jnp.asarray(servo.gear_ratio, Q.dtype)
    eta = jnp.asarray(servo.efficiency, Q.dtype)
    speed = ratio * q_dot
    driving = Q * q_dot >= 0
    load = Q / ratio * jnp.where(driving, 1 / eta, eta)
    motor_torque = load + jnp.asarray(servo.rotor_inertia, Q.dtype) * ratio * q_ddot
    fraction = 1 - jnp.abs(speed) / jnp.asarray(servo.no_load_speed, Q.dtype)
    available = jnp.asarray(servo.stall_torque, Q.dtype) * jnp.maximum(fraction, 0)
    use = jnp.where(
        available > 0, jnp.abs(motor_torque) / jnp.where(available > 0, available, 1), jnp.inf
    )
    return ServoRequirements(speed, motor_torque, available, use)
