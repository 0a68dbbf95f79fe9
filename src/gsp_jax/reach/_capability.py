"""What the actuators' ratings let the machine do, per datasheet axis: the load it carries, its
stiffness, the smallest step its encoders see, its speed.

The axes are the datasheet's (`AXES`): x, y, z translations of the pivot (world frame, m) and
rotations about the world X, Y, Z axes through it (rad). ``J`` is the actuator coordinates'
rate per unit motion along each axis at a pose, ``J[i, k] = ∂q_i/∂t_k`` (``jax.jacfwd`` through
the actuation's inverse kinematics, one per way of driving a leg), in the actuation's units
(`gsp_jax.ActuatorRatings`). With rods, joints and frame rigid:

- **speed** along axis k: ``min_i v_i / |J_ik|`` (the first actuator to reach its speed limit);
- **stiffness** along axis k: ``1 / C_kk``, ``C = J⁻¹ diag(1/k) J⁻ᵀ`` the compliance (a force
  along the axis alone, the other axes free to yield);
- **resolution**: the smallest step along axis k that moves some reading by one encoder step,
  ``min_i r_i / |J_ik|``, and the pose's uncertainty along it with every reading within half a
  step, ``Σ_i |J⁻¹_ki| r_i / 2`` (the tolerance analysis's worst case for encoder errors alone);
- **load**: a force ``f d`` (``|d| = 1``, world frame) at the pivot on top of the machine's own
  weight (the platform's, and the legs' where given), the actuator forces ``Q = Q₀ + f A d``
  from the force solve of eq. (15) at rest (`gsp_jax.actuator_forces_twist`; ``Q`` is affine in
  the load). The largest ``f`` with every ``|Q_i| <= F_i`` is, in the worst direction,
  ``min_{i, s=±1} (F_i - s Q₀_i) / |A_i|`` with ``d = s A_i / |A_i|`` (closed form: each
  actuator's limit is a slab in load space); straight down it is the payload's weight.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..forces._forces import actuator_forces_twist
from ..kinematics._kinematics import leg_vectors_pose

#: Poses of each axis's travel at which the load capacity is evaluated (ends included).
LOAD_SAMPLES = 9


class LoadCapacity(NamedTuple):
    """The largest force at the pivot the actuators carry (see the module), N.

    Attributes:
        worst: in the worst direction at home; ``worst_direction`` that direction (world, unit).
        vertical: straight down at home (a payload of ``vertical / gravity`` kg).
        travel_worst: the least worst-direction capacity over home and the single-axis
            travel (`LOAD_SAMPLES` poses per axis, ends included); ``travel_direction`` its
            direction, ``travel_axis`` and ``travel_offset`` where (the axis's name and the
            offset from home, m or rad).
        own_weight_limited: the machine's own weight alone takes some actuator past its
            rating somewhere on the travel (capacities there are 0).
        gravity: the gravity the loads were found under, m/s² (``vertical / gravity`` is
            the payload in kg; none without gravity).
    """

    worst: float
    worst_direction: np.ndarray
    vertical: float
    travel_worst: float
    travel_direction: np.ndarray
    travel_axis: str
    travel_offset: float
    own_weight_limited: bool
    gravity: float = 9.80665

    @property
    def payload_kg(self) -> float | None:
        """The payload straight down, kg (None without gravity)."""
        return self.vertical / self.gravity if self.gravity > 0 else None


def axis_jacobian(platform, path, dtype) -> jax.Array:
    """``J[i, k] = ∂q_i/∂t_k`` at home along the six datasheet axes, ``(6, 6)``: ``path(t, 1)``
    with ``t`` the six axes' offsets together is the pose they make (to first order, all
    that the derivative sees)."""

    def coordinates(t):
        legs = leg_vectors_pose(platform, *path(t, 1.0))
        return platform.actuation.coordinates(platform, legs)

    return jax.jacfwd(coordinates)(jnp.zeros(6, dtype))


def per_axis(J, speed_limit, stiffness, resolution):
    """Speed, stiffness, resolution step and uncertainty per axis, ``(6,)`` each (None where
    the rating is None)."""
    rate = jnp.abs(J)
    inverse = jnp.linalg.inv(J)
    out = {}
    if speed_limit is not None:
        out["speed"] = jnp.min(speed_limit[:, None] / rate, axis=0)
    if stiffness is not None:
        compliance = inverse @ (inverse.T / stiffness[:, None])
        out["stiffness"] = 1 / jnp.diag(compliance)
    if resolution is not None:
        out["step"] = jnp.min(resolution[:, None] / rate, axis=0)
        out["uncertainty"] = jnp.abs(inverse) @ resolution / 2
    return out


def pose_load(platform, p_world, R_world_platform, pivot_world, force_limit, legs, gravity):
    """At one pose: the worst-direction capacity, its direction, the downward capacity."""
    arm = pivot_world - p_world
    eye = jnp.eye(3, dtype=p_world.dtype)
    wrenches = jnp.concatenate(
        [jnp.zeros((1, 6), p_world.dtype), jnp.concatenate([eye, jnp.cross(arm, eye)], -1)]
    )
    zero = jnp.zeros(3, p_world.dtype)

    def forces(wrench):
        return actuator_forces_twist(
            platform,
            p_world,
            R_world_platform,
            zero,
            zero,
            zero,
            external_wrench=wrench,
            gravity=gravity,
            legs=legs,
        )

    Q = jax.vmap(forces)(wrenches)
    Q0, A = Q[0], (Q[1:] - Q[:1]).T  # (6,), (6, 3): actuator forces per newton along x, y, z
    norm = jnp.linalg.norm(A, axis=-1)
    room = jnp.stack([force_limit - Q0, force_limit + Q0])  # s = +1, s = -1
    capacity = room / norm[None]
    flat = jnp.argmin(capacity)
    sign, leg = jnp.where(flat < 6, 1.0, -1.0), flat % 6
    direction = sign * A[leg] / norm[leg]
    down = A @ jnp.array([0.0, 0.0, -1.0], p_world.dtype)
    vertical = jnp.where(
        down > 0,
        (force_limit - Q0) / down,
        jnp.where(down < 0, (force_limit + Q0) / -down, jnp.inf),
    )
    return jnp.min(capacity), direction, jnp.min(vertical)


def travel_offsets(ranges: np.ndarray) -> np.ndarray:
    """`LOAD_SAMPLES` offsets across each axis's travel ``(6, 2)``, ``(6, LOAD_SAMPLES)``."""
    s = np.linspace(0.0, 1.0, LOAD_SAMPLES)
    return ranges[:, :1] + s * (ranges[:, 1:] - ranges[:, :1])
