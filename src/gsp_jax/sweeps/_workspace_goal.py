"""The workspace goal: which poses of a set a design reaches with every constraint met and its
condition number within a bound, and a smooth measure of how many, for the design objective.

Each pose has dimensionless margins, positive inside and zero on the bound:

- stroke, per leg: ``(q - leg_min) / stroke`` and ``(leg_max - q) / stroke``;
- condition: ``log(limit) - log(κ)`` (natural log: 0.05 is 5 % below the limit);
- joints, per joint: ``(cos α - cos α_max) / (1 - cos α_max)``, 1 on the axis, 0 at the
  cone's edge (not judged where the platform gives no limit, ``α_max = π``);
- clearance: ``d² / D² - 1`` for the least distance d between two leg axes and the leg
  diameter D (not judged where D = 0).

A pose is *good* where every margin is ≥ 0. The smooth measure gives each pose the weight
``Π_k σ(m_k / s)`` (σ the logistic function, s the softness), which tends to the indicator of
a good pose as s → 0, and returns the log of the mean weight, summed in logs so that its
gradient does not vanish when every pose is outside: the objective term ``-log(fraction)``
then pulls the poses nearest to their bounds inside.
"""

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from ..kinematics._kinematics import leg_vectors
from ..platform._platform import Platform, actuator_limits, leg_readings

#: Default softness of the smooth measure, in margin units (5 % of the stroke, of the
#: condition limit's log, of a joint's cone).
DEFAULT_SOFTNESS = 0.05


def pose_margins(
    platform: Platform,
    leg_lengths: Array,
    condition_number: Array,
    cos_base: Array,
    cos_platform: Array,
    clearance: Array,
    condition_limit,
    reach: Array | None = None,
) -> Array:
    """The margins of the poses, ``(..., 26)``: 12 stroke, 1 condition, 6 + 6 joint and 1
    clearance margin (see the module), from the leg lengths ``(..., 6)`` (m), the condition
    numbers ``(...)``, the joint angles' cosines ``(..., 6)`` each and the least leg-axis
    distances ``(...)`` (m); with ``reach`` (``(..., 6)``, `Actuation.reach_margin`: legs
    that may fail to close their loop), six more. Margins the platform does not ask for
    read 1."""

    def per_leg(x):  # (6,) to (1, ..., 1, 6), as the batch of legs
        return jnp.reshape(x, (1,) * (jnp.ndim(leg_lengths) - 1) + (6,))

    low, high = (per_leg(x) for x in actuator_limits(platform))
    leg_lengths = leg_readings(platform, leg_lengths)  # the limits bound readings
    stroke = [(leg_lengths - low) / (high - low), (high - leg_lengths) / (high - low)]
    condition = jnp.log(condition_limit) - jnp.log(condition_number)
    joints = []
    for cosine, limit in [
        (cos_base, per_leg(platform.base_joint_limit)),
        (cos_platform, per_leg(platform.platform_joint_limit)),
    ]:
        edge = jnp.cos(limit)
        judged = limit < jnp.pi
        joints.append(jnp.where(judged, (cosine - edge) / jnp.where(judged, 1 - edge, 1), 1))
    diameter_sq = platform.leg_diameter**2
    judged = diameter_sq > 0
    clear = jnp.where(judged, clearance**2 / jnp.where(judged, diameter_sq, 1) - 1, 1)
    extra = () if reach is None else (reach,)
    return jnp.concatenate(
        [*stroke, condition[..., None], *joints, clear[..., None], *extra], axis=-1
    )


def good_poses(margins: Array) -> Array:
    """Poses with every margin ≥ 0 (a NaN margin: not good), ``(...)``."""
    return jnp.all(margins >= 0, axis=-1)


def log_good_fraction(margins: Array, softness: float = DEFAULT_SOFTNESS) -> Array:
    """Log of the smooth good fraction of the poses ``margins`` ``(M, K)``:
    ``log mean_j Π_k σ(m_jk / s)``. Margins are clipped to ±50 s, where σ is 0 or 1 to
    within e^-50, so that an infinite condition number does not give a NaN gradient; a NaN
    margin counts as outside."""
    scaled = jnp.clip(margins / softness, -50, 50)
    scaled = jnp.where(jnp.isnan(scaled), -50, scaled)
    log_weights = jnp.sum(jax.nn.log_sigmoid(scaled), axis=-1)
    return jax.nn.logsumexp(log_weights) - jnp.log(log_weights.size)


def reach_margins(platform: Platform, poses, parametrisation):
    """`Actuation.reach_margin` of each pose ``(..., 6)``, or None where every leg always
    reaches (the smooth measure then counts a crank's clipped angle beyond reach as outside)."""
    if platform.actuation.reach_margin(platform, platform.base_anchors) is None:
        return None

    def one(rho):
        legs = leg_vectors(platform, rho, parametrisation=parametrisation)
        return platform.actuation.reach_margin(platform, legs)

    flat = jnp.asarray(poses).reshape(-1, poses.shape[-1])
    return np.asarray(jax.jit(jax.vmap(one))(flat)).reshape(*poses.shape[:-1], 6)
