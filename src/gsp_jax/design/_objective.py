"""Gradient-based design: the problem (a template, states, loads) and the objective's spec.

A design problem is a template platform (mass, inertia, stroke limits), a set of states (the
dense samples of a trajectory, static poses of a workspace, or both) and the loads on them.
The objective of a layout (see [`LAYOUTS`][gsp_jax.LAYOUTS]) is differentiable end to end through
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
the machine needs to be built ([`layout_check`][gsp_jax.layout_check]): the passive joints' cone
limits and the legs' clearance (the template platform's ``base_joint_limit``,
``platform_joint_limit`` and ``leg_diameter``, with margins) at every state, and anchor
polygons that keep turning one way around their body's axis. The last term, where the problem
has a workspace (a set of poses held at rest), is the smooth fraction of it that the design
reaches with every constraint met and a condition number within a bound
([`workspace_map`][gsp_jax.workspace_map]): the design that maximises it has the largest good
workspace, while the states' penalties keep the trajectory itself inside every bound."""

from dataclasses import dataclass, fields
from functools import partial
from typing import Literal

import jax
import jax.numpy as jnp
from jax import Array

from .._checks import check_array
from ..forces._loads import STANDARD_GRAVITY
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
)
from ..legs._friction import JointFriction
from ..legs._legs import Legs
from ..platform._platform import Platform
from ..poses._parametrisations import Parametrisation, pose_size
from ..sweeps._workspace_goal import DEFAULT_SOFTNESS
from ..trajectories._content_times import content_times
from ..trajectories._splines import Spline, dense_times, sample_spline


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
            ([`workspace_map`][gsp_jax.workspace_map]).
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
