"""Force analysis: actuator forces with what is needed to trust them (condition number,
stroke, joint-limit, clearance and finiteness flags, leg rates and power), per state and over
batches."""

from functools import cache, partial
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import Array
from jaxtyping import ArrayLike, Float

from .._batching._map import Backend, map_batch
from ..kinematics._buildability import pose_buildability
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
    characteristic_length,
    homogenised_condition,
    leg_accelerations,
    leg_vectors_pose,
)
from ..legs._friction import JointFriction
from ..legs._legs import Legs
from ..platform._platform import Platform, within_limits
from ..poses._parametrisations import Parametrisation
from ._loads import STANDARD_GRAVITY, Loads, batch_states, state_of
from ._solve import Method, solve_state, solved_matrix
from ._state_checks import as_array, batch_inputs, check_threshold


class ForceAnalysis(NamedTuple):
    """Actuator forces with what is needed to trust them, per state.

    Attributes:
        forces: Q in N, ``(..., 6)``.
        condition_number: homogenised condition number (see
            [`singularity_measures`][gsp_jax.singularity_measures]) of the matrix the method solves
            with: the twist Jacobian (``method="twist"``), ∂Ψ/∂ρ (``"paper"``, infinite at θ = 0
            where its Euler angles degenerate), ``(...)``.
        near_singular: ``condition_number > threshold`` or non-finite, ``(...)``.
        within_stroke: every leg's reading within its actuation's limits (prismatic:
            ``[leg_min, leg_max]``; rotary: ``crank_limits``) and every leg reachable,
            ``(...)``.
        finite: every input and force finite, ``(...)``.
        leg_lengths: the actuator coordinates q (prismatic legs: their lengths, m; rotary:
            the crank angles, rad), ``(..., 6)``.
        leg_velocities: q̇ (m/s; rad/s), ``(..., 6)``.
        leg_accelerations: q̈ (m/s²; rad/s²), ``(..., 6)``.
        power: mechanical power of each actuator ``Q_i q̇_i`` in W, ``(..., 6)``.
        base_joint_angles, platform_joint_angles: angle of each passive joint from its
            mounting axis, rad, ``(..., 6)`` (see [`layout_check`][gsp_jax.layout_check]).
        leg_clearance: least distance between two legs' axes, m, ``(...)``.
        joints_ok: every joint within ``Platform.base_joint_limit`` and
            ``Platform.platform_joint_limit`` (always, where the platform gives no limit),
            ``(...)``.
        legs_clear: ``leg_clearance >= Platform.leg_diameter`` (always, where it is 0),
            ``(...)``.
        reachable: every leg closes its loop (a crank's rod reaches B_i; prismatic legs
            always), ``(...)``.
        actuator_authority: the least, over the legs, of ``|∂Ψ_i/∂q_i|`` over its most,
            ``|∂Ψ_i/∂p| · lever_i`` (`Actuation.coordinate_lever`: the crank's length; 1 for a
            length), from the very ∂Ψ/∂q the forces use: 1 for prismatic legs; for a crank
            the sine of the angle between rod and crank, 0 where they line up and the motor
            loses its hold on the platform (the serial singularity), ``(...)``.
        actuator_singular: ``actuator_authority < 1 / threshold`` or non-finite: actuator
            rates amplify the platform's a ``threshold``-fold, ``(...)``.

    For joint angles and clearance the leg is the segment from its lower joint (the base
    anchor; a crank's tip) to B_i.
    """

    forces: Array
    condition_number: Array
    near_singular: Array
    within_stroke: Array
    finite: Array
    leg_lengths: Array
    leg_velocities: Array
    leg_accelerations: Array
    power: Array
    base_joint_angles: Array
    platform_joint_angles: Array
    leg_clearance: Array
    joints_ok: Array
    legs_clear: Array
    # Defaults for an analysis made by hand (before rotary legs it had no such fields):
    # reachable, authority 1, not singular — a prismatic leg's values.
    reachable: Array = np.True_
    actuator_authority: Array = 1.0
    actuator_singular: Array = np.False_

    @property
    def ok(self) -> Array:
        """Finite, reachable and within stroke, singular in neither way, joints within limits
        and legs clear."""
        return (
            self.finite
            & self.within_stroke
            & ~self.near_singular
            & ~self.actuator_singular
            & self.joints_ok
            & self.legs_clear
        )


def analyse_state(
    platform: Platform,
    rho,
    rho_dot,
    rho_ddot,
    loads: Loads,
    threshold,
    *,
    method: Method,
    parametrisation: Parametrisation = "zxz",
) -> ForceAnalysis:
    """[`ForceAnalysis`][gsp_jax.ForceAnalysis] of one state given by its pose rates (``(6,)`` each
    for Z-X-Z, a pose's size in ``parametrisation`` otherwise)."""
    options = dict(method=method, parametrisation=parametrisation)
    solution = solve_state(platform, rho, rho_dot, rho_ddot, loads, **options)
    motion, q, J, forces = solution
    condition = homogenised_condition(
        solved_matrix(platform, rho, q, J, **options), characteristic_length(platform)
    )
    # Ψ = 0 along the motion: J (v, ω_body) + ∂Ψ/∂q q̇ = 0 (prismatic: 2q q̇ = J (v, ω_body)).
    legs_world = leg_vectors_pose(platform, motion.position, motion.rotation)
    dpsi_dq = platform.actuation.psi_q_derivative(platform, q, legs_world)
    q_dot = -(J @ jnp.concatenate([motion.velocity, motion.omega_body])) / dpsi_dq
    reach = jnp.all(platform.actuation.reachable(platform, legs_world))
    within = within_limits(platform, q, reach)
    authority = jnp.min(platform.actuation.authority(platform, dpsi_dq, J))
    wrench = () if loads.external_wrench is None else (loads.external_wrench,)
    inputs = jnp.concatenate([rho, rho_dot, rho_ddot, *wrench])
    finite = jnp.all(jnp.isfinite(forces)) & jnp.all(jnp.isfinite(inputs))
    return ForceAnalysis(
        forces,
        condition,
        ~(condition <= threshold),
        within,
        finite,
        q,
        q_dot,
        leg_accelerations(platform, rho, rho_dot, rho_ddot, parametrisation=parametrisation),
        forces * q_dot,
        *pose_buildability(platform, motion.position, motion.rotation, q),
        reach,
        authority,
        ~(authority * threshold >= 1),
    )


def analysis_of_row(platform, states, shared, *, method, parametrisation):
    loads, threshold = shared
    rho, rho_dot, rho_ddot, loads = state_of(states, loads)
    options = dict(method=method, parametrisation=parametrisation)
    return analyse_state(platform, rho, rho_dot, rho_ddot, loads, threshold, **options)


@cache
def row_program(method: str, parametrisation: str = "zxz"):
    return partial(analysis_of_row, method=method, parametrisation=parametrisation)


def analyse_batch(
    platform: Platform,
    rho,
    rho_dot,
    rho_ddot,
    loads: Loads,
    threshold,
    *,
    method: Method = "twist",
    platform_axis: bool = False,
    backend: Backend = "auto",
    parametrisation: Parametrisation = "zxz",
) -> ForceAnalysis:
    """`analyse_state` over states ``(..., m)`` (and platforms along a leading axis if
    ``platform_axis``), through the batching layer's ``map_batch``; inputs already checked."""
    states, shared_loads = batch_states(rho, rho_dot, rho_ddot, loads)
    return map_batch(
        row_program(method, parametrisation),
        platform,
        states,
        (shared_loads, threshold),
        platform_axis=platform_axis,
        backend=backend,
        compile_heavy=True,
    )


def force_analysis(
    platform: Platform,
    rho: Float[ArrayLike, "*batch 6"],
    rho_dot: Float[ArrayLike, "*batch 6"],
    rho_ddot: Float[ArrayLike, "*batch 6"],
    *,
    external_wrench: Float[ArrayLike, "*#batch 6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
    method: Method = "twist",
    threshold: float = NEAR_SINGULAR_CONDITION,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
    backend: Backend = "auto",
    parametrisation: Parametrisation = "zxz",
) -> ForceAnalysis:
    """Actuator forces with condition number and flags for each state (any leading dims).

    Never raises on values: a NaN, an out-of-stroke pose or a singular one comes back as the
    ``finite``, ``within_stroke`` and ``near_singular`` flags (``ok`` combines them).
    Arguments as in [`actuator_forces`][gsp_jax.actuator_forces]; ``threshold`` on the homogenised
    condition number; ``backend`` chooses the evaluator (see the batching layer: the
    same values either way). With ``friction``, ``power`` is the actuators' (friction losses
    included). ``parametrisation`` as in [`actuator_forces`][gsp_jax.actuator_forces]: the flags
    judge the mechanism (the twist Jacobian), whatever writes the pose.
    """
    rho, rho_dot, rho_ddot, wrench, gravity = batch_inputs(
        platform,
        rho,
        rho_dot,
        rho_ddot,
        external_wrench,
        gravity,
        method,
        finite=False,
        parametrisation=parametrisation,
    )
    loads = Loads(wrench, gravity, friction, legs)
    check_threshold(threshold)
    threshold = as_array(threshold, rho.dtype)
    options = dict(method=method, backend=backend, parametrisation=parametrisation)
    return analyse_batch(platform, rho, rho_dot, rho_ddot, loads, threshold, **options)
