"""Rotary legs (RSS): a motor turns a crank, a rod with a ball joint at each end joins the
crank's tip to the platform.

Frames and units: everything in the world (base) frame, metres and radians. The crank of leg i
turns about the unit axis ``u_i`` (``crank_axes``) through its pivot ``a_i`` (the platform's
``base_anchors``, on the motor shaft); at ``q_i = 0`` it points along the unit ``d_i``
(``crank_zero``, ⊥ ``u_i``), and a positive ``q_i`` turns it by the right-hand rule about
``u_i``. Its tip is ``C_i(q) = a_i + h_i (cos q_i d_i + sin q_i (u_i × d_i))`` (h:
``crank_length``); the rod of length ``L_i`` (``rod_length``) joins ``C_i`` to ``B_i``:

``Ψ_i(q, ρ) = |p + R b_i - C_i(q_i)|² - L_i²``.

Q_i is the torque the motor applies to its crank about ``+u_i``, N m (dual to q_i by virtual
work). Inverse kinematics solves ``α cos q + β sin q = γ`` (α = l·d, β = l·(u × d),
γ = (|l|² + h² - L²)/(2h), l = B_i - a_i): two assembly branches where ``γ² < α² + β²``,
none where the rod cannot reach (``reachable`` says which legs). ``branch="nearest"`` takes
the solution nearest ``q = 0``, ``"other"`` the second one.
"""

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from ._actuation import Actuation

Branch = Literal["nearest", "other"]
BRANCHES = ("nearest", "other")


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Rotary(Actuation):
    """A leg driven by a motor turning a crank; build one with `Rotary.create` (validated).

    Attributes (array leaves, per leg, world frame; all differentiable):
        crank_axes: u_i, unit motor-shaft axes, ``(6, 3)``.
        crank_zero: d_i, the crank's unit direction at q = 0, ⊥ u_i, ``(6, 3)``.
        crank_length: h_i, pivot to the crank tip's ball joint, m, ``(6,)``.
        rod_length: L_i, ball joint to ball joint, m, ``(6,)``.
        crank_min, crank_max: the servo's range, rad, ``(6,)`` (bounds the readings).
        crank_inertia: each crank's moment of inertia about its shaft (rotor reflected
            through the gears included if wanted), kg m², ``(6,)``; its centre of mass on the
            shaft.
        rod_mass: each rod's mass, kg, ``(6,)``: a uniform slender rod between its ball joints.
        moving_parts: whether cranks and rods carry inertia (static; `create` sets it where any
            mass or inertia is non-zero, so a massless machine costs nothing extra).
        branch: the assembly branch inverse kinematics returns (static).
    """

    crank_axes: Array
    crank_zero: Array
    crank_length: Array
    rod_length: Array
    crank_min: Array
    crank_max: Array
    crank_inertia: Array
    rod_mass: Array
    moving_parts: bool = field(default=False, metadata=dict(static=True))
    branch: Branch = field(default="nearest", metadata=dict(static=True))

    name = "rotary"
    coordinate_unit = "rad"
    force_unit = "N m"
    serial_singularities = True

    @classmethod
    def create(
        cls,
        crank_axes,
        crank_zero,
        crank_length,
        rod_length,
        *,
        crank_limits=None,
        crank_inertia=0.0,
        rod_mass=0.0,
        branch: Branch = "nearest",
        dtype=None,
    ) -> "Rotary":
        """A validated rotary actuation; scalars are given to all six legs.

        Raises ``ValueError`` naming the argument: axes not unit (within 1e-6) or zero
        directions not perpendicular to them, lengths not positive, limits not ``min < max``,
        negative masses, an unknown ``branch``. Accepted axes are normalised and the zero
        directions made exactly perpendicular and unit (in float64, before the cast to
        ``dtype``): Ψ and the closed-form inverse kinematics assume it, and disagree by the
        defect otherwise.
        """
        if branch not in BRANCHES:
            raise ValueError(f"branch: one of {BRANCHES}, got {branch!r}")
        values = {}
        for name, value in (("crank_axes", crank_axes), ("crank_zero", crank_zero)):
            rows = _array(name, value, (6, 3))
            norms = np.linalg.norm(rows, axis=-1)
            if np.any(np.abs(norms - 1) > 1e-6):
                i = int(np.argmax(np.abs(norms - 1)))
                raise ValueError(
                    f"{name}: row {i + 1} is not a unit vector (length {norms[i]:.6g})"
                )
            values[name] = rows
        dots = np.sum(values["crank_axes"] * values["crank_zero"], axis=-1)
        if np.any(np.abs(dots) > 1e-6):
            i = int(np.argmax(np.abs(dots)))
            raise ValueError(
                f"crank_zero: row {i + 1} is not perpendicular to crank_axes row {i + 1} "
                f"(dot product {dots[i]:.3g})"
            )
        axes = values["crank_axes"] / np.linalg.norm(values["crank_axes"], axis=-1, keepdims=True)
        zero = values["crank_zero"] - np.sum(values["crank_zero"] * axes, -1, keepdims=True) * axes
        values["crank_axes"] = axes
        values["crank_zero"] = zero / np.linalg.norm(zero, axis=-1, keepdims=True)
        lower, upper = (-np.pi, np.pi) if crank_limits is None else _limits(crank_limits)
        for name, value, positive in (
            ("crank_length", crank_length, True),
            ("rod_length", rod_length, True),
            ("crank_min", lower, False),
            ("crank_max", upper, False),
            ("crank_inertia", crank_inertia, False),
            ("rod_mass", rod_mass, False),
        ):
            values[name] = np.broadcast_to(_array(name, value, None), (6,)).copy()
            if positive and np.any(values[name] <= 0):
                raise ValueError(f"{name}: must be > 0 m, got {values[name]}")
        for name in ("crank_inertia", "rod_mass"):
            if np.any(values[name] < 0):
                raise ValueError(f"{name}: must be >= 0, got {values[name]}")
        if np.any(values["crank_min"] >= values["crank_max"]):
            raise ValueError(
                f"crank_limits: [min, max] with min < max, rad, got {values['crank_min']} and "
                f"{values['crank_max']}"
            )
        moving = bool(np.any(values["crank_inertia"] > 0) or np.any(values["rod_mass"] > 0))
        arrays = {k: jnp.asarray(v, dtype) for k, v in values.items()}
        return cls(**arrays, moving_parts=moving, branch=branch)

    def astype(self, dtype) -> "Rotary":
        """The same actuation in ``dtype``, validated and normalised again there (a float32
        one's axes are unit only to float32's precision)."""
        limits = np.stack([np.asarray(self.crank_min), np.asarray(self.crank_max)], -1)
        return Rotary.create(
            np.asarray(self.crank_axes, float),
            np.asarray(self.crank_zero, float),
            np.asarray(self.crank_length, float),
            np.asarray(self.rod_length, float),
            crank_limits=limits,
            crank_inertia=np.asarray(self.crank_inertia, float),
            rod_mass=np.asarray(self.rod_mass, float),
            branch=self.branch,
            dtype=dtype,
        )

    # -- the position equation and its closed-form inverse -------------------------------------

    def tips(self, q: Array) -> Array:
        """``C_i - a_i``, the crank tips relative to their pivots, world frame, m, ``(6, 3)``."""
        sideways = jnp.cross(self.crank_axes, self.crank_zero)
        cos, sin = jnp.cos(q)[:, None], jnp.sin(q)[:, None]
        return self.crank_length[:, None] * (cos * self.crank_zero + sin * sideways)

    def psi(self, platform, q: Array, legs_world: Array) -> Array:
        rods = legs_world - self.tips(q)
        return jnp.sum(rods**2, axis=-1) - self.rod_length**2

    def _equation(self, legs_world: Array):
        """``(α, β, γ)`` of ``α cos q + β sin q = γ``, m each, ``(6,)``."""
        sideways = jnp.cross(self.crank_axes, self.crank_zero)
        h = self.crank_length
        alpha = jnp.sum(legs_world * self.crank_zero, axis=-1)
        beta = jnp.sum(legs_world * sideways, axis=-1)
        gamma = (jnp.sum(legs_world**2, axis=-1) + h**2 - self.rod_length**2) / (2 * h)
        return alpha, beta, gamma

    def coordinates(self, platform, legs_world: Array) -> Array:
        """The crank angles, rad, in ``(-π, π]``, on ``branch``; where a rod cannot reach
        (`reachable` false) the angle nearest to closing the loop — the crank towards B_i where
        the rod is too short, away from it where too long — never NaN."""
        alpha, beta, gamma = self._equation(legs_world)
        # (cos q, sin q) = (α γ ∓ β s, β γ ± α s) / (α² + β²), s = √(α² + β² - γ²): one
        # arctangent per leg; the solution nearest q = 0 is the one of larger cos q.
        radius_sq = alpha**2 + beta**2
        spare = radius_sq - gamma**2
        positive = spare > 0
        s = jnp.where(positive, jnp.sqrt(jnp.where(positive, spare, 1.0)), 0.0)
        cos_plus, cos_minus = alpha * gamma - beta * s, alpha * gamma + beta * s
        nearest = cos_plus >= cos_minus
        if self.branch == "other":
            nearest = ~nearest
        sign = jnp.where(nearest, 1.0, -1.0)
        cos = jnp.where(nearest, cos_plus, cos_minus)
        sin = beta * gamma + sign * alpha * s
        scale = jnp.where(radius_sq > 0, radius_sq, 1.0)  # B_i on the shaft's axis: q = 0
        return jnp.arctan2(sin / scale, cos / scale)

    def reachable(self, platform, legs_world: Array) -> Array:
        alpha, beta, gamma = self._equation(legs_world)
        return gamma**2 <= alpha**2 + beta**2

    def reach_margin(self, platform, legs_world: Array) -> Array:
        """``(√(α² + β²) - |γ|) / h``: the room left, in crank lengths, before the rod can no
        longer close the loop (0 at the crank's dead centres)."""
        alpha, beta, gamma = self._equation(legs_world)
        return (jnp.sqrt(alpha**2 + beta**2) - jnp.abs(gamma)) / self.crank_length

    # -- readings, limits, levers ----------------------------------------------------------------

    def readings(self, platform, q: Array) -> Array:
        """The servos' angles, rad: ``q + leg_offsets`` (the offsets are the servos' zero
        errors, rad)."""
        return q + _per_leg(platform.leg_offsets, q)

    def from_readings(self, platform, readings: Array) -> Array:
        return readings - _per_leg(platform.leg_offsets, readings)

    def limits(self, platform) -> tuple[Array, Array]:
        return self.crank_min, self.crank_max

    def coordinate_lever(self, platform) -> Array:
        return self.crank_length

    def coordinate_scale(self, q: Array) -> Array:
        return jnp.asarray(np.pi, q.dtype)

    def lower_joints(self, platform, q: Array) -> tuple[Array, Array]:
        """The rods' lower ball joints: the crank tips ``C_i`` and the joints' mounting axes,
        ``platform.base_joint_axes`` as given at q = 0, turned with the crank about u_i."""
        axes = platform.base_joint_axes
        u = self.crank_axes
        cos, sin = jnp.cos(q)[:, None], jnp.sin(q)[:, None]
        along = jnp.sum(u * axes, axis=-1, keepdims=True) * u
        turned = along + cos * (axes - along) + sin * jnp.cross(u, axes)
        return platform.base_anchors + self.tips(q), turned

    def moved(self, old_base: Array, new_base: Array) -> "Rotary":
        """Each servo turned about the world z axis with its pivot's azimuth (its shaft and zero
        direction keep their angle to the base's radial line), as a designer moving a servo
        around the base mounts it; a pivot on the z axis keeps its servo as it was."""
        old, new = old_base[:, :2], new_base[:, :2]
        dot = jnp.sum(old * new, axis=-1)
        cross = old[:, 0] * new[:, 1] - old[:, 1] * new[:, 0]
        norm = jnp.sqrt(jnp.sum(old**2, -1) * jnp.sum(new**2, -1))
        centred = norm > 0
        cos = jnp.where(centred, dot / jnp.where(centred, norm, 1.0), 1.0)[:, None]
        sin = jnp.where(centred, cross / jnp.where(centred, norm, 1.0), 0.0)[:, None]

        def turn(v):
            x, y = v[:, :1], v[:, 1:2]
            return jnp.concatenate([cos * x - sin * y, sin * x + cos * y, v[:, 2:]], axis=-1)

        return dataclasses.replace(
            self, crank_axes=turn(self.crank_axes), crank_zero=turn(self.crank_zero)
        )

    # -- moving parts ------------------------------------------------------------------------

    def parts_energies(self, platform, legs_world, legs_velocity, gravity):
        """Kinetic and potential energy of cranks and rods, J, from the leg vectors
        ``B_i - a_i`` and their rates (world frame): ``½ I q̇²`` per crank, ``m/6 (|Ċ|² + Ċ·Ḃ
        + |Ḃ|²)`` per uniform slender rod (exact: a rigid rod's velocity is linear along it),
        ``m g (C_z + B_z)/2``; zero without `moving_parts`."""
        if not self.moving_parts:
            return None

        def tips_of(legs):
            q = self.coordinates(platform, legs)
            return q, self.tips(q)

        (_, tip), (q_dot, tip_dot) = jax.jvp(tips_of, (legs_world,), (legs_velocity,))
        bottom = platform.base_anchors + tip
        top = platform.base_anchors + legs_world
        kinetic = 0.5 * jnp.sum(self.crank_inertia * q_dot**2) + jnp.sum(
            self.rod_mass
            * (
                jnp.sum(tip_dot**2, -1)
                + jnp.sum(tip_dot * legs_velocity, -1)
                + jnp.sum(legs_velocity**2, -1)
            )
            / 6
        )
        potential = gravity * jnp.sum(self.rod_mass * (bottom[:, 2] + top[:, 2]) / 2)
        return kinetic, potential

    def parts_wrench(self, platform, legs_of_twist, motion_legs, gravity):
        """The cranks' and rods' gravity and inertia as a wrench dual to the platform twist
        (like F1 of (12)), or None without `moving_parts`.

        ``legs_of_twist(dx)`` gives the leg vectors after a small twist ``dx``; ``motion_legs``
        is ``(l, l̇, l̈)`` of this instant. The rod's inertia forces at its ends, ``m (a_C/3 +
        a_B/6)`` and ``m (a_C/6 + a_B/3)``, and its weight, half at each end, are exact for a
        uniform slender rod; the crank's is ``I q̈`` about its shaft.
        """
        if not self.moving_parts:
            return None
        legs, legs_dot, legs_ddot = motion_legs
        dtype = legs.dtype

        def crank(t):
            q = self.coordinates(platform, legs + legs_dot * t + 0.5 * legs_ddot * t**2)
            return q, self.tips(q)

        def rates(t):
            return jax.jvp(crank, (t,), (jnp.ones_like(t),))[1]

        zero = jnp.zeros((), dtype)
        _, (q_ddot, tip_ddot) = jax.jvp(rates, (zero,), (jnp.ones_like(zero),))
        g_world = jnp.stack([zero, zero, -jnp.asarray(gravity, dtype)])[None, :]
        m = self.rod_mass[:, None]
        f_bottom = m * (0.5 * g_world - tip_ddot / 3 - legs_ddot / 6)
        f_top = m * (0.5 * g_world - tip_ddot / 6 - legs_ddot / 3)

        def points(dx):
            legs_dx = legs_of_twist(dx)
            q = self.coordinates(platform, legs_dx)
            return self.tips(q), legs_dx, q

        _, pullback = jax.vjp(points, jnp.zeros(6, dtype))
        (wrench,) = pullback((f_bottom, f_top, -self.crank_inertia * q_ddot))
        return wrench


def _per_leg(values: Array, like: Array) -> Array:
    return jnp.reshape(values, (1,) * (jnp.ndim(like) - jnp.ndim(values)) + values.shape)


def _array(name: str, value, shape) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}: not a numeric array ({err})") from None
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    if shape is None and arr.shape not in ((), (6,)):
        raise ValueError(f"{name}: one number or six, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or inf")
    return arr


def _limits(limits) -> tuple[np.ndarray, np.ndarray]:
    try:
        arr = np.asarray(limits, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"crank_limits: not a numeric array ({err})") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError("crank_limits: contains NaN or inf")
    if arr.shape == (2,):
        return arr[0], arr[1]
    if arr.shape == (6, 2):
        return arr[:, 0], arr[:, 1]
    raise ValueError(f"crank_limits: [min, max] or six of them, rad, got shape {arr.shape}")
