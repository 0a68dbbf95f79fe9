"""The design's terms at a layout: the figures of its states and workspace, the buildability
violations, and the objective that weighs them (see `DesignObjective`)."""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from .._batching._map import map_states, unbatched
from .._linalg import singular_values
from ..forces._loads import Loads
from ..forces._solve import legs_and_jacobian, solve_state
from ..kinematics._buildability import (
    anchor_turns,
    joint_cosines,
    leg_segments,
    segment_distances_sq,
)
from ..kinematics._kinematics import (
    characteristic_length,
    homogenised_jacobian,
    leg_vectors_pose,
)
from ..platform._platform import Platform, actuator_limits, leg_readings
from ..poses._parametrisations import motion_from_pose
from ..sweeps._workspace_goal import good_poses, log_good_fraction, pose_margins
from ._layouts import Layout, layout_platform
from ._objective import DesignObjective, DesignProblem, smooth_max, split_objective


class DesignTerms(NamedTuple):
    """The objective of a layout, its parts and the plain (non-smooth) figures behind them.

    Attributes:
        objective: the weighted sum that is minimised.
        smooth_log_condition, smooth_log_peak_force, log_rms_force, penalty: its terms
            (unweighted; the penalty before ``penalty_weight``).
        worst_condition: max condition number over the states (the kind the objective uses).
        peak_force: max |Q_i| over states and legs, N.
        rms_force: RMS of Q over states and legs, N.
        leg_min_used, leg_max_used: shortest and longest reading of each leg (its length plus
            ``Platform.leg_offsets``), m, ``(6,)``.
        stroke_violation: worst excursion outside ``[leg_min, leg_max]`` (no margin), m.
        min_base_spacing, min_platform_spacing: least distance between two anchors, m.
        max_base_joint_angle, max_platform_joint_angle: largest joint angle over the states
            and legs, rad.
        min_leg_clearance: least distance between two leg axes over the states, m.
        log_workspace_fraction: log of the smooth good fraction of the workspace (0 without
            a workspace).
        workspace_fraction: the fraction of its poses that are good (every margin ≥ 0; NaN
            without a workspace).
    """

    objective: Array
    smooth_log_condition: Array
    smooth_log_peak_force: Array
    log_rms_force: Array
    penalty: Array
    worst_condition: Array
    peak_force: Array
    rms_force: Array
    leg_min_used: Array
    leg_max_used: Array
    stroke_violation: Array
    min_base_spacing: Array
    min_platform_spacing: Array
    max_base_joint_angle: Array
    max_platform_joint_angle: Array
    min_leg_clearance: Array
    log_workspace_fraction: Array
    workspace_fraction: Array


class _StateFigures(NamedTuple):
    log_condition: Array  # (N,)
    forces: Array  # (N, 6), N
    leg_lengths: Array  # (N, 6), m
    cos_base: Array  # (N, 6): cosines of the base joint angles
    cos_platform: Array  # (N, 6)
    leg_distances_sq: Array  # (N, 15), m²: between the legs' axes


def _pose_figures(platform, motion, q, J, kind):
    """The geometry of one pose the objective judges: the singular values of J (homogenised
    or raw, as ``kind``), the joint angles' cosines and the squared leg-axis distances.

    Where the actuation has serial singularities (cranks), each homogenised row is divided by
    its actuator's authority (`ForceAnalysis.actuator_authority`): the matrix then maps the
    twist to the actuators' rates, and its condition grows at either kind of singularity, so
    that the optimiser cannot buy low torques with cranks near their dead centres. The legs
    run from their lower joints (a crank's tip) to B_i."""
    legs_world = leg_vectors_pose(platform, motion.position, motion.rotation)
    if kind == "homogenised":
        actuation = platform.actuation
        if actuation.serial_singularities:
            dpsi_dq = actuation.psi_q_derivative(platform, q, legs_world)
            authority = actuation.authority(platform, dpsi_dq, J)
        J = homogenised_jacobian(J, characteristic_length(platform))
        if actuation.serial_singularities:
            # floored: a rod that cannot reach leaves its crank exactly in line (authority 0),
            # whose infinite row would turn the gradient into NaN; the condition stays huge
            tiny = jnp.finfo(J.dtype).eps ** 2
            J = J / jnp.maximum(authority, tiny)[:, None]
    starts, ends, legs_world, base_axes = leg_segments(platform, legs_world, q)
    cos_base, cos_platform = joint_cosines(platform, legs_world, motion.rotation, base_axes)
    distances = segment_distances_sq(starts, ends)
    return singular_values(J), cos_base, cos_platform, distances


def _state_figures(platform, problem, kind) -> _StateFigures:
    """What the objective needs of each state, mapped over the states by
    the batching layer's ``map_states``."""

    def one(platform, rho, rho_dot, rho_ddot, loads):
        motion, q, J, Q = solve_state(
            platform, rho, rho_dot, rho_ddot, loads, parametrisation=problem.parametrisation
        )
        s, cos_base, cos_platform, distances = _pose_figures(platform, motion, q, J, kind)
        return _StateFigures(
            jnp.log(s[0]) - jnp.log(s[-1]), Q, q, cos_base, cos_platform, distances
        )

    loads = Loads(problem.external_wrench, problem.gravity, problem.friction, problem.legs)
    args = (platform, problem.rho, problem.rho_dot, problem.rho_ddot, loads)
    return map_states(one, (unbatched(platform), True, True, True, unbatched(loads)), args)


def _workspace_margins(platform, problem, kind, condition_limit) -> Array:
    """The workspace poses' margins ``(M, 26)`` (``(M, 32)`` with legs that may not reach;
    ``pose_margins`` of the workspace goal),
    at rest, from the geometry alone."""

    def one(platform, rho):
        zero = jnp.zeros_like(rho)
        motion = motion_from_pose(rho, zero, zero, problem.parametrisation)
        q, J = legs_and_jacobian(platform, motion)
        s, cos_base, cos_platform, distances = _pose_figures(platform, motion, q, J, kind)
        legs = leg_vectors_pose(platform, motion.position, motion.rotation)
        reach = platform.actuation.reach_margin(platform, legs)
        figures = (q, s[0] / s[-1], cos_base, cos_platform, jnp.sqrt(jnp.min(distances)))
        return figures if reach is None else (*figures, reach)

    figures = map_states(one, (unbatched(platform), True), (platform, problem.workspace))
    reach = figures[5] if len(figures) == 6 else None
    return pose_margins(platform, *figures[:5], condition_limit, reach=reach)


def pair_distances_sq(points: Array) -> Array:
    """Squared distance between every two of ``points`` ``(n, 3)``, ``(n (n - 1) / 2,)``."""
    i, j = np.triu_indices(points.shape[0], 1)
    return jnp.sum((points[i] - points[j]) ** 2, axis=-1)


def _bound_violation(values: Array, bounds) -> Array:
    """Sum of squared excursions of ``values`` outside ``(low, high)``, per unit of width."""
    if bounds is None:
        return jnp.zeros((), values.dtype)
    low, high = bounds
    outside = jax.nn.relu(low - values) + jax.nn.relu(values - high)
    return jnp.sum((outside / (high - low)) ** 2)


def _joint_violation(cosines: Array, limit: Array, margin: float) -> Array:
    """Sum of squared shortfalls of the joint angles' cosines below the cosine of the
    shrunk limit, per unit of ``1 - cos(limit)``: zero for a limit of π."""
    kept = jnp.cos(limit * (1 - margin))[None, :]
    return jnp.sum((jax.nn.relu(kept - cosines) / (1 - kept + jnp.finfo(cosines.dtype).eps)) ** 2)


def _clearance_violation(distances_sq: Array, diameter: Array, margin: float) -> Array:
    """Sum of squared relative shortfalls of the legs' squared distances below the grown
    diameter's square; zero where the diameter is 0 (not checked)."""
    wanted_sq = (diameter * (1 + margin)) ** 2
    safe = jnp.where(wanted_sq > 0, wanted_sq, 1)
    return jnp.where(wanted_sq > 0, jnp.sum(jax.nn.relu(1 - distances_sq / safe) ** 2), 0)


def _turn_violation(points: Array) -> Array:
    """Sum of squared turns against the polygon's sense: the sine of the angle from anchor i
    to anchor i + 1 about the body's z axis, which keeps the sign of the polygon's area along
    a polygon that winds once around the axis."""
    cross = anchor_turns(points)
    xy = points[:, :2]
    tiny = jnp.finfo(points.dtype).tiny
    norms = jnp.sqrt(jnp.sum(xy**2, -1) * jnp.sum(jnp.roll(xy, -1, axis=0) ** 2, -1) + tiny)
    sense = jnp.sign(jnp.sum(cross))
    return jnp.sum(jax.nn.relu(-sense * cross / norms) ** 2)


def _size_violation(platform: Platform, numbers: dict) -> Array:
    def radius(points):
        return jnp.sqrt(points[:, 0] ** 2 + points[:, 1] ** 2 + jnp.finfo(points.dtype).tiny)

    base, plat = platform.base_anchors, platform.platform_anchors
    return (
        _bound_violation(radius(base), numbers["base_radius"])
        + _bound_violation(radius(plat), numbers["platform_radius"])
        + _bound_violation(base[:, 2], numbers["base_height"])
        + _bound_violation(plat[:, 2], numbers["platform_height"])
    )


def design_terms(layout: Layout, problem: DesignProblem, objective: DesignObjective) -> DesignTerms:
    """The objective of ``layout`` on ``problem`` with all its parts (jit-able, differentiable
    in the layout and the problem's arrays)."""
    return terms_from_numbers(layout, problem, *split_objective(objective))


def terms_from_numbers(layout, problem, shape: DesignObjective, numbers: dict) -> DesignTerms:
    """`design_terms` of an objective split (`split_objective`) into its ``shape`` and its
    ``numbers`` (floats, or arrays traced by a compiled caller)."""
    n = numbers
    platform = layout_platform(layout, problem.template, problem.home_z)
    figures = _state_figures(platform, problem, shape.condition)
    log_cond, Q, q = figures.log_condition, figures.forces, figures.leg_lengths
    T = n["temperature"]
    tiny = jnp.finfo(Q.dtype).tiny
    log_abs_Q = 0.5 * jnp.log(Q**2 + tiny)
    smooth_cond = smooth_max(log_cond, T)
    smooth_force = smooth_max(log_abs_Q, T)
    log_rms = 0.5 * jnp.log(jnp.mean(Q**2))

    low, high = (x[None, :] for x in actuator_limits(platform))
    q = leg_readings(platform, q)  # the limits bound the encoders' readings
    span = high - low
    margin = n["stroke_margin"]
    outside = jax.nn.relu(low + margin - q) + jax.nn.relu(q - high + margin)
    stroke = jnp.sum((outside / span) ** 2)
    d_min = n["min_spacing"]
    base_d2 = pair_distances_sq(platform.base_anchors)
    plat_d2 = pair_distances_sq(platform.platform_anchors)
    spacing = jnp.zeros((), Q.dtype)
    if shape.min_spacing > 0:
        spacing = jnp.sum(jax.nn.relu(1 - base_d2 / d_min**2) ** 2) + jnp.sum(
            jax.nn.relu(1 - plat_d2 / d_min**2) ** 2
        )
    size = _size_violation(platform, n)
    joints = _joint_violation(
        figures.cos_base, platform.base_joint_limit, n["joint_margin"]
    ) + _joint_violation(figures.cos_platform, platform.platform_joint_limit, n["joint_margin"])
    clearance = _clearance_violation(
        figures.leg_distances_sq, platform.leg_diameter, n["clearance_margin"]
    )
    turns = jnp.zeros((), Q.dtype)
    if shape.keep_polygons:
        turns = _turn_violation(platform.base_anchors) + _turn_violation(platform.platform_anchors)
    penalty = stroke + spacing + size + joints + clearance + turns
    log_fraction, fraction = jnp.zeros((), Q.dtype), jnp.full((), jnp.nan, Q.dtype)
    if problem.workspace is not None:
        margins = _workspace_margins(platform, problem, shape.condition, n["workspace_condition"])
        log_fraction = log_good_fraction(margins, n["workspace_softness"])
        fraction = jnp.mean(good_poses(margins).astype(Q.dtype))
    total = (
        n["condition_weight"] * smooth_cond
        + n["peak_force_weight"] * smooth_force
        + n["rms_force_weight"] * log_rms
        + n["penalty_weight"] * penalty
        - n["workspace_weight"] * log_fraction
    )
    return DesignTerms(
        objective=total,
        smooth_log_condition=smooth_cond,
        smooth_log_peak_force=smooth_force,
        log_rms_force=log_rms,
        penalty=penalty,
        worst_condition=jnp.exp(jnp.max(log_cond)),
        peak_force=jnp.max(jnp.abs(Q)),
        rms_force=jnp.sqrt(jnp.mean(Q**2)),
        leg_min_used=jnp.min(q, axis=0),
        leg_max_used=jnp.max(q, axis=0),
        stroke_violation=jnp.max(jax.nn.relu(low - q) + jax.nn.relu(q - high)),
        min_base_spacing=jnp.sqrt(jnp.min(base_d2)),
        min_platform_spacing=jnp.sqrt(jnp.min(plat_d2)),
        max_base_joint_angle=jnp.arccos(jnp.clip(jnp.min(figures.cos_base), -1, 1)),
        max_platform_joint_angle=jnp.arccos(jnp.clip(jnp.min(figures.cos_platform), -1, 1)),
        min_leg_clearance=jnp.sqrt(jnp.min(figures.leg_distances_sq)),
        log_workspace_fraction=log_fraction,
        workspace_fraction=fraction,
    )


def design_objective(layout: Layout, problem: DesignProblem, objective: DesignObjective) -> Array:
    """The scalar objective of [`design_terms`][gsp_jax.design_terms] (for ``jax.grad``)."""
    return design_terms(layout, problem, objective).objective


def evaluate_design(
    layout: Layout, problem: DesignProblem, objective: DesignObjective
) -> DesignTerms:
    """[`design_terms`][gsp_jax.design_terms], compiled: once per layout kind, problem size
    and objective shape (its numbers are arguments of the program, `split_objective`)."""
    return evaluate_program(layout, problem, *split_objective(objective))


@partial(jax.jit, static_argnums=(2,))
def evaluate_program(layout, problem, shape, numbers):
    return terms_from_numbers(layout, problem, shape, numbers)
