"""Gradient-based design: objectives over a set of states, and an optax loop over layouts.

A design problem is a template platform (mass, inertia, stroke limits), a set of states (the
dense samples of a trajectory, static poses of a workspace, or both) and the loads on them.
The objective of a layout (see `gsp_jax._layouts`) is differentiable end to end through
Ψ, the twist Jacobian, its singular values and the force solve:

``f = w_c · smax_T(log κ) + w_p · smax_T(log |Q|) + w_r · log rms(Q) + w_pen · penalties
- w_w · log(good workspace fraction)``

where κ is the condition number of the (homogenised or raw) twist Jacobian at each state,
``smax_T(x) = T · logsumexp(x / T)`` is the smooth maximum at temperature T (natural-log
units: ``smax_T(log κ) = log ‖κ‖_p`` with ``p = 1/T``; it exceeds the true max by at most
``T · log(number of terms)``). Working in logs makes the weights trade relative changes: with
``w_c = w_p = 1`` halving the worst condition number is worth as much as halving the peak force.
Penalties are squared, normalised violations of the stroke limits (with a margin), of a minimum
spacing between anchors on each body, of bounds on the anchors' radii and heights, and of what
the machine needs to be built (`gsp_jax._buildability`): the passive joints' cone limits
and the legs' clearance (the template platform's ``base_joint_limit``,
``platform_joint_limit`` and ``leg_diameter``, with margins) at every state, and anchor
polygons that keep turning one way around their body's axis. The last term, where the problem
has a workspace (a set of poses held at rest), is the smooth fraction of it that the design
reaches with every constraint met and a condition number within a bound
(`gsp_jax._workspace_goal`): the design that maximises it has the largest good workspace,
while the states' penalties keep the trajectory itself inside every bound.
"""

from dataclasses import dataclass, fields
from functools import partial
from typing import Literal, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from .._batching._map import map_states, unbatched
from .._checks import check_array
from .._linalg import singular_values
from ..dynamics._friction import JointFriction
from ..dynamics._legs import Legs
from ..forces._loads import STANDARD_GRAVITY, Loads
from ..forces._solve import legs_and_jacobian, solve_state
from ..kinematics._buildability import anchor_turns, joint_cosines, segment_distances_sq
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
    characteristic_length,
    homogenised_jacobian,
    leg_vectors_pose,
)
from ..platform._platform import Platform, leg_readings
from ..poses._parametrisations import Parametrisation, motion_from_pose, pose_size
from ..sweeps._workspace_goal import DEFAULT_SOFTNESS, good_poses, log_good_fraction, pose_margins
from ..trajectories._content_times import content_times
from ..trajectories._trajectory import Spline, dense_times, sample_spline
from ._layouts import Layout, layout_platform


def smooth_max(x: Array, temperature) -> Array:
    """``T · logsumexp(x / T)`` over all entries: a smooth upper bound of ``max(x)``, above it
    by at most ``T · log(x.size)``, equal to it as ``T → 0``."""
    return temperature * jax.nn.logsumexp(x / temperature)


@dataclass(frozen=True)
class DesignObjective:
    """Weights, smoothing and constraints of a design objective (hashable: static under jit).

    Attributes:
        condition_weight: weight of the smooth worst log condition number.
        peak_force_weight: weight of the smooth worst log |Q_i| (N) over states and legs.
        rms_force_weight: weight of the log RMS force over states and legs.
        condition: ``"homogenised"`` (default: dimensionless rows, see
            [`singularity_measures`][gsp_jax.singularity_measures]) or ``"raw"`` (the twist Jacobian
            as it is). The condition number is not differentiable where the extreme singular values
            are repeated (a symmetric design at its centred home pose); the smooth maximum does not
            change that, a generic set of states avoids it.
        temperature: T of the smooth maxima, natural-log units (0.05: within 5 % of the max
            where one state dominates; ``T log N`` above it at worst).
        stroke_margin: legs are kept within ``[leg_min + margin, leg_max - margin]``, m.
        min_spacing: least distance between two anchors on the same body, m.
        base_radius, platform_radius: ``(low, high)`` bounds on each anchor's distance from
            its body's z axis, m, or None.
        base_height, platform_height: ``(low, high)`` bounds on each anchor's z (world frame
            for the base, platform frame for the platform), m, or None: keeps free anchors
            near their mounting planes.
        penalty_weight: weight of the sum of squared normalised violations.
        joint_margin: the joints are kept within ``(1 - joint_margin)`` times their limits
            (a fraction; limits from the template platform, π: none).
        clearance_margin: the legs' axes are kept ``(1 + clearance_margin)`` times the
            template's ``leg_diameter`` apart (a fraction; a diameter of 0: not checked).
        keep_polygons: penalise an anchor polygon (leg order, seen along its body's z axis)
            whose turn from one anchor to the next goes against the polygon's own sense: a
            smooth stand-in for "does not cross itself", which the report checks exactly.
        workspace_weight: weight of ``-log`` of the smooth good fraction of the problem's
            workspace (0: not used; a problem without a workspace ignores it). With weight 1,
            doubling the good fraction is worth halving the worst condition number.
        workspace_condition: a workspace pose is good only with its condition number (the
            kind of ``condition``) at most this (default: the near-singular threshold of
            [`workspace_map`][gsp_jax.workspace_map]). The report's independent map judges the
            homogenised condition number: with ``condition="raw"`` the two differ.
        workspace_softness: s of the smooth fraction, in margin units
            (`gsp_jax._workspace_goal`).
    """

    condition_weight: float = 1.0
    peak_force_weight: float = 0.0
    rms_force_weight: float = 0.0
    condition: Literal["homogenised", "raw"] = "homogenised"
    temperature: float = 0.05
    stroke_margin: float = 0.0
    min_spacing: float = 0.1
    base_radius: tuple[float, float] | None = None
    platform_radius: tuple[float, float] | None = None
    base_height: tuple[float, float] | None = None
    platform_height: tuple[float, float] | None = None
    penalty_weight: float = 100.0
    joint_margin: float = 0.0
    clearance_margin: float = 0.0
    keep_polygons: bool = False
    workspace_weight: float = 0.0
    workspace_condition: float = NEAR_SINGULAR_CONDITION
    workspace_softness: float = DEFAULT_SOFTNESS

    def __post_init__(self):
        if self.condition not in ("homogenised", "raw"):
            raise ValueError(f"condition: expected 'homogenised' or 'raw', got {self.condition!r}")
        if not self.temperature > 0:
            raise ValueError(f"temperature: must be > 0, got {self.temperature}")
        if not 0 <= self.joint_margin < 1:
            raise ValueError(f"joint_margin: a fraction in [0, 1), got {self.joint_margin}")
        if not self.clearance_margin >= 0:
            raise ValueError(f"clearance_margin: must be >= 0, got {self.clearance_margin}")
        if not self.workspace_weight >= 0:
            raise ValueError(f"workspace_weight: must be >= 0, got {self.workspace_weight}")
        if not self.workspace_condition > 1:
            raise ValueError(
                f"workspace_condition: a condition number > 1, got {self.workspace_condition}"
            )
        if not self.workspace_softness > 0:
            raise ValueError(f"workspace_softness: must be > 0, got {self.workspace_softness}")
        for name in ("base_radius", "platform_radius", "base_height", "platform_height"):
            bounds = getattr(self, name)
            if bounds is not None and not (len(bounds) == 2 and bounds[0] < bounds[1]):
                raise ValueError(f"{name}: expected (low, high) with low < high, got {bounds}")


#: `DesignObjective`'s fields that shape its program; the others are numbers.
_SHAPING = ("condition", "keep_polygons")
_BOUNDS = ("base_radius", "platform_radius", "base_height", "platform_height")


def split_objective(objective: DesignObjective) -> tuple[DesignObjective, dict]:
    """``objective``'s shape and its numbers: compiled programs take the numbers as
    arguments and the shape as a static one, so that one program serves objectives that
    differ only in numbers (the command line's, bounded around each platform, included).

    The shape is a `DesignObjective` whose numbers are the defaults, keeping what changes
    the program: the condition kind, the polygon term, which bounds are set and whether the
    spacing term is on (``min_spacing > 0``). The numbers: ``{field: value}`` for every
    other field, a bound as its ``(low, high)`` pair or None."""
    defaults = DesignObjective()
    numbers, shape = {}, {}
    for field in fields(objective):
        value = getattr(objective, field.name)
        if field.name in _SHAPING:
            shape[field.name] = value
            continue
        numbers[field.name] = value
        if field.name in _BOUNDS:
            shape[field.name] = None if value is None else (0.0, 1.0)
        elif field.name == "min_spacing":
            shape[field.name] = 1.0 if value > 0 else 0.0
        else:
            shape[field.name] = getattr(defaults, field.name)
    return DesignObjective(**shape), numbers


@partial(
    jax.tree_util.register_dataclass,
    data_fields=[
        "template",
        "rho",
        "rho_dot",
        "rho_ddot",
        "external_wrench",
        "gravity",
        "home_z",
        "legs",
        "friction",
        "workspace",
    ],
    meta_fields=["parametrisation"],
)
@dataclass(frozen=True)
class DesignProblem:
    """What a layout is judged on (a pytree; build it with
    [`design_problem`][gsp_jax.design_problem]).

    Attributes:
        template: platform whose mass, inertia, centre of mass and stroke limits are kept.
        rho, rho_dot, rho_ddot: the states, ``(N, m)``: poses in ``parametrisation`` (m and
            rad) and their two time derivatives.
        external_wrench: working wrench ``(f_world, m_world)`` at P, N and N m, ``(6,)``.
        gravity: m/s² along -z of the world.
        home_z: height of the platform origin at the home pose, m (used by layouts with a
            ``height``).
        legs: [`Legs`][gsp_jax.Legs] whose weight and inertia the forces include, or None.
        friction: [`JointFriction`][gsp_jax.JointFriction] the forces overcome, or None.
        workspace: ``(M, m)`` poses in ``parametrisation`` whose good fraction the workspace
            term counts (judged at rest, on the geometry alone), or None.
        parametrisation: that of the states (static: part of the pytree's structure).
    """

    template: Platform
    rho: Array
    rho_dot: Array
    rho_ddot: Array
    external_wrench: Array
    gravity: Array
    home_z: Array
    legs: Legs | None = None
    friction: JointFriction | None = None
    workspace: Array | None = None
    parametrisation: Parametrisation = "zxz"


def design_problem(
    template: Platform,
    trajectory: Spline | None = None,
    *,
    samples_per_interval: int = 40,
    states: int | None = None,
    poses=None,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    home_z: float | None = None,
    legs: Legs | None = None,
    friction: JointFriction | None = None,
    workspace=None,
    parametrisation: Parametrisation = "zxz",
) -> DesignProblem:
    """A design problem from a trajectory (sampled densely between its knots), static poses
    (at rest), or both; and a workspace whose good part the objective may enlarge.

    Args:
        template: keeps its mass, inertia, centre of mass and stroke limits.
        trajectory: a [`Spline`][gsp_jax.Spline] of poses in ``parametrisation``, sampled
            ``samples_per_interval`` times per knot interval, or at ``states`` times placed
            by its content ([`content_times`][gsp_jax.content_times]: half evenly in time, half
            where the poses bend), as many for a 10-row and a 10,000-row log.
        poses: ``(M, m)`` poses in ``parametrisation`` held at rest, m and rad.
        external_wrench: ``(6,)``, N and N m (default 0).
        gravity: m/s².
        home_z: default: the mean height of P over the states.
        legs, friction: as in [`actuator_forces`][gsp_jax.actuator_forces]: the forces of the peak-
            and RMS-force terms then include the legs' weight and inertia and the joints' friction
            (the condition number does not depend on them).
        workspace: ``(M, m)`` poses in ``parametrisation`` (e.g.
            [`workspace_box`][gsp_jax.workspace_box]) for the objective's workspace term: unlike the
            states, they need not all be reachable. For a workspace-only design give the home pose
            as ``poses``: the states' penalties then keep it buildable.
        parametrisation: of the trajectory's and the poses' coordinates
            ([`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]; default the paper's Z-X-Z).
    """
    size = pose_size(parametrisation)
    parts = []
    if trajectory is not None:
        if trajectory.values.shape[-1] != size:
            raise ValueError(
                f"trajectory: its values have {trajectory.values.shape[-1]} columns, a "
                f"{parametrisation!r} pose has {size}"
            )
        if states is None:
            times = dense_times(trajectory, samples_per_interval)
        else:
            times = content_times(trajectory, states)
        parts.append(sample_spline(trajectory, times))
    if poses is not None:
        check_array("poses", poses, (-1, size))
        poses = jnp.asarray(poses)
        parts.append((poses, jnp.zeros_like(poses), jnp.zeros_like(poses)))
    if not parts:
        raise ValueError("design_problem: give a trajectory, poses, or both")
    rho, rho_dot, rho_ddot = (jnp.concatenate(x) for x in zip(*parts, strict=True))
    dtype = rho.dtype
    if external_wrench is None:
        external_wrench = jnp.zeros(6, dtype)
    check_array("external_wrench", external_wrench, (6,))
    check_array("gravity", gravity, ())
    home_z = jnp.mean(rho[:, 2]) if home_z is None else home_z
    check_array("home_z", home_z, ())
    if workspace is not None:
        check_array("workspace", workspace, (-1, size))
        workspace = jnp.asarray(workspace, dtype)
    return DesignProblem(
        template,
        rho,
        rho_dot,
        rho_ddot,
        jnp.asarray(external_wrench, dtype),
        jnp.asarray(gravity, dtype),
        jnp.asarray(home_z, dtype),
        legs,
        friction,
        workspace,
        parametrisation,
    )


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
    or raw, as ``kind``), the joint angles' cosines and the squared leg-axis distances."""
    if kind == "homogenised":
        J = homogenised_jacobian(J, q, characteristic_length(platform))
    legs_world = leg_vectors_pose(platform, motion.position, motion.rotation)
    cos_base, cos_platform = joint_cosines(platform, legs_world, motion.rotation)
    distances = segment_distances_sq(platform.base_anchors, platform.base_anchors + legs_world)
    return singular_values(J), cos_base, cos_platform, distances


def _state_figures(platform, problem, kind) -> _StateFigures:
    """What the objective needs of each state, mapped over the states by
    `_batching.map_states`."""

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
    """The workspace poses' margins ``(M, 26)`` (`_workspace_goal.pose_margins`),
    at rest, from the geometry alone."""

    def one(platform, rho):
        zero = jnp.zeros_like(rho)
        motion = motion_from_pose(rho, zero, zero, problem.parametrisation)
        q, J = legs_and_jacobian(platform, motion)
        s, cos_base, cos_platform, distances = _pose_figures(platform, motion, q, J, kind)
        return q, s[0] / s[-1], cos_base, cos_platform, jnp.sqrt(jnp.min(distances))

    figures = map_states(one, (unbatched(platform), True), (platform, problem.workspace))
    return pose_margins(platform, *figures, condition_limit)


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

    low, high = platform.leg_min[None, :], platform.leg_max[None, :]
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
