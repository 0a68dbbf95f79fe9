"""A design study: from a machine and a trajectory, the design problem with the library's
state budgets, the optimiser's run over a layout, and the dense check that chooses among its
final layouts, as one call; its result has a summary and ``to_dict()``. ``gsp-jax optimise``
is this call between reading its inputs and writing its files.

State budgets: the objective's states, unless given per knot interval, are about
`OBJECTIVE_STATES` placed by the trajectory's content (as many for a 10,000-row log as for a
1,000-row one), never more than `MAX_SAMPLES` per interval; the independent check's are
about `CHECK_STATES` spread over the intervals, at most `MAX_CHECK_SAMPLES` each.
"""

from collections.abc import Callable
from typing import NamedTuple

from ..forces._loads import STANDARD_GRAVITY
from ..kinematics._kinematics import characteristic_length
from ..legs._friction import JointFriction
from ..legs._legs import Legs
from ..platform._platform import Platform
from ..poses._parametrisations import Parametrisation
from ..trajectories._splines import Spline
from ._design import DesignResult, Optimiser, optimise_design
from ._layouts import initial_layout
from ._objective import DesignObjective, DesignProblem, design_problem
from ._report import DesignChoice, choose_design, format_design_comparison, format_terms

OBJECTIVE_STATES, MAX_SAMPLES = 1000, 40
CHECK_STATES, MAX_CHECK_SAMPLES = 20_000, 200


def samples_per_interval(given, intervals: int, budget: int, most: int) -> int:
    """``given``, or about ``budget`` states over ``intervals``, between 1 and ``most`` each."""
    if given is not None:
        return given
    return max(1, min(most, -(-budget // intervals)))


def state_budget(samples, check_samples, intervals: int) -> tuple[int | None, int]:
    """``(states, check_samples)``: the objective's states placed by content (None where
    ``samples`` per interval are given), and the independent check's samples per interval."""
    states = None if samples is not None else min(OBJECTIVE_STATES, MAX_SAMPLES * intervals)
    check = samples_per_interval(check_samples, intervals, CHECK_STATES, MAX_CHECK_SAMPLES)
    return states, check


class DesignStudy(NamedTuple):
    """What [`design_study`][gsp_jax.design_study] found.

    Attributes:
        layout_name: the layout optimised over (a key of [`LAYOUTS`][gsp_jax.LAYOUTS]).
        problem, layout, objective: what was optimised, from where, by which objective.
        result: the optimiser's [`DesignResult`][gsp_jax.DesignResult].
        choice: the design the dense check chose (``improved``: better with every constraint
            met), with the checks before and after.
        states: the objective's states placed by content, or None where given per interval.
        samples_per_interval: the objective's states per knot interval, where given.
        check_samples_per_interval: the dense check's samples per knot interval.
        steps, starts, seed: the optimiser's run.
    """

    layout_name: str
    problem: DesignProblem
    layout: object
    objective: DesignObjective
    result: DesignResult
    choice: DesignChoice
    states: int | None
    samples_per_interval: int | None
    check_samples_per_interval: int
    steps: int
    starts: int
    seed: int

    @property
    def improved(self) -> bool:
        return self.choice.improved

    def good_workspace(self) -> tuple[float, float] | None:
        """The good workspace's fraction before and after, where the problem has one."""
        if self.problem.workspace is None:
            return None
        summaries = self.choice.summaries
        return tuple(summaries[k]["workspace_good_fraction"] for k in ("before", "after"))

    def summary(self, name: str) -> str:
        """The checks' comparison along the trajectory called ``name``, and the terms."""
        choice = self.choice
        comparison = format_design_comparison(
            choice.summaries,
            name,
            self.check_samples_per_interval,
            choice.platform.actuation.force_unit,
        )
        return comparison + "\n" + format_terms(choice.terms, choice.constraints)

    def to_dict(self) -> dict:
        """The run's settings, the chosen start, the verdict, the checks' summaries before and
        after, the objective's terms and constraints (JSON-ready)."""
        choice, terms = self.choice, self.choice.terms
        return {
            "layout": self.layout_name,
            "steps": self.steps,
            "starts": self.starts,
            "best_start": choice.start,
            "candidates_checked": choice.candidates_checked,
            "seed": self.seed,
            "states": len(self.problem.rho),
            "sampling": "per interval" if self.states is None else "by content",
            "samples_per_interval": self.samples_per_interval,
            "check_samples_per_interval": self.check_samples_per_interval,
            "improved": choice.improved,
            "verdict": choice.verdict,
            **choice.summaries,
            "terms": terms,
            "constraints": choice.constraints,
            "optimiser_reported": {
                "max_condition_number": terms["worst_condition"]["final"],
                "peak_force": terms["peak_force"]["final"],
                "objective_start": terms["objective"]["start"],
                "objective_final": terms["objective"]["final"],
            },
        }


def design_study(
    platform: Platform,
    trajectory: Spline,
    objective: DesignObjective,
    optimiser: Optimiser,
    *,
    layout: str = "semi-regular",
    starts: int = 1,
    seed: int = 0,
    samples_per_interval: int | None = None,
    check_samples_per_interval: int | None = None,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    legs: Legs | None = None,
    friction: JointFriction | None = None,
    workspace=None,
    parametrisation: Parametrisation = "zxz",
    progress: bool = False,
    on_start: Callable | None = None,
) -> DesignStudy:
    """Optimise ``platform``'s anchors over a ``layout`` along ``trajectory`` and choose the
    design by the dense check.

    Args:
        platform: the start (its anchors, limits and mass; stroke and joint limits kept).
        trajectory: the poses' spline (m and rad, in ``parametrisation``).
        objective, optimiser: as [`optimise_design`][gsp_jax.optimise_design] takes them.
        layout: the layout's name (see [`initial_layout`][gsp_jax.initial_layout]).
        starts, seed: the optimiser's starts and their seed.
        samples_per_interval: the objective's states per knot interval; default: the state
            budget placed by content (see the module).
        check_samples_per_interval: the dense check's; default: its state budget.
        external_wrench, gravity, legs, friction, workspace: the problem's loads, leg models
            and workspace goal (see [`design_problem`][gsp_jax.design_problem]).
        progress: a progress bar over the optimiser's steps.
        on_start: called as ``on_start(problem, layout, states)`` once the problem is built
            and before the optimiser runs (a command line says what it is about to do).
    """
    intervals = len(trajectory.knots) - 1
    states, check = state_budget(samples_per_interval, check_samples_per_interval, intervals)
    loads = {"external_wrench": external_wrench, "gravity": gravity}
    models = {"legs": legs, "friction": friction}
    problem = design_problem(
        platform,
        trajectory,
        samples_per_interval=samples_per_interval,
        states=states,
        **loads,
        **models,
        workspace=workspace,
        parametrisation=parametrisation,
    )
    start = initial_layout(layout, platform, problem.home_z)
    if on_start is not None:
        on_start(problem, start, states)
    result = optimise_design(
        problem,
        start,
        objective,
        optimiser,
        num_starts=starts,
        seed=seed,
        progress=progress,
        length_scale=float(characteristic_length(platform)),
    )
    choice = choose_design(
        result,
        problem,
        objective,
        trajectory,
        samples_per_interval=check,
        **loads,
        **models,
        parametrisation=parametrisation,
    )
    return DesignStudy(
        layout,
        problem,
        start,
        objective,
        result,
        choice,
        states,
        samples_per_interval,
        check,
        optimiser.steps,
        starts,
        seed,
    )
