"""The report of a design before and after optimisation: each checked independently along the
trajectory (densely sampled, its own sizing report), summarised as a dict and as text."""

from typing import NamedTuple

import jax
import numpy as np

from ..forces._loads import STANDARD_GRAVITY
from ..io._platform_files import platform_to_dict
from ..kinematics._buildability import layout_check, limits_given
from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION
from ..platform._platform import actuator_limits
from ..poses._parametrisations import Parametrisation
from ..sweeps._sizing import SizingReport, sizing_report
from ..sweeps._sweeps import TrajectoryCheck, check_trajectory, workspace_map
from ..sweeps._workspace_goal import DEFAULT_SOFTNESS
from ._bounds import least_spacing


def design_summary(
    platform, check: TrajectoryCheck, report: SizingReport, home_z: float | None = None
) -> dict:
    """Anchors (m), worst condition number, peak force (N), stroke used, the largest joint
    angles (rad), the least leg clearance (m), the stretches (s) near-singular, beyond a joint
    limit or with legs clashing of one design along one trajectory, and (given the height
    ``home_z`` of its home pose, m) its layout check ([`layout_check`][gsp_jax.layout_check]),
    JSON-ready."""
    anchors = platform_to_dict(platform)
    layout = {} if home_z is None else layout_check(platform, home_z)._asdict()
    return {
        "base_anchors": anchors["base_anchors"],
        "platform_anchors": anchors["platform_anchors"],
        "max_condition_number": report.max_condition_number,
        "peak_force": float(np.max(report.peak_force)),
        "peak_force_per_leg": report.peak_force.tolist(),
        "leg_min_used": report.stroke_min.tolist(),
        "leg_max_used": report.stroke_max.tolist(),
        "stroke_used": report.stroke_used.tolist(),
        "within_stroke": report.within_stroke,
        "near_singular_intervals": check.near_singular_intervals,
        "max_base_joint_angle": check.max_base_joint_angle,
        "max_platform_joint_angle": check.max_platform_joint_angle,
        "joint_limit_intervals": check.joint_limit_intervals,
        "min_leg_clearance": check.min_leg_clearance,
        "leg_clash_intervals": check.leg_clash_intervals,
        **{f"layout_{k}": v for k, v in layout.items()},
    }


def check_designs(
    designs: dict,
    trajectory,
    *,
    samples_per_interval: int,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    legs=None,
    friction=None,
    parametrisation: Parametrisation = "zxz",
    workspace=None,
    workspace_condition: float = NEAR_SINGULAR_CONDITION,
    workspace_softness: float = DEFAULT_SOFTNESS,
) -> tuple[dict, dict]:
    """Each named platform of ``designs`` checked along ``trajectory`` (a
    [`Spline`][gsp_jax.Spline] of poses in ``parametrisation``), with the ``legs`` and the
    ``friction`` where given: ``(summaries, checks)``, dicts
    by the same names, of [`design_summary`][gsp_jax.design_summary] and
    [`TrajectoryCheck`][gsp_jax.TrajectoryCheck]. The layouts are checked at the home pose P = (0,
    0, mean height of the trajectory), level, as [`design_problem`][gsp_jax.design_problem] places
    it. Given a ``workspace`` (poses ``(M, m)`` in ``parametrisation``), the summaries also hold its
    good fraction by [`workspace_map`][gsp_jax.workspace_map] (``workspace_good_fraction``,
    condition number at most ``workspace_condition``) and the smooth measure of it
    (``workspace_smooth_good_fraction``)."""
    summaries, checks = {}, {}
    home_z = float(np.mean(np.asarray(trajectory.values)[:, 2]))
    for key, design in designs.items():
        check = check_trajectory(
            design,
            trajectory,
            samples_per_interval=samples_per_interval,
            external_wrench=external_wrench,
            gravity=gravity,
            legs=legs,
            friction=friction,
            parametrisation=parametrisation,
        )
        checks[key] = check
        summaries[key] = design_summary(
            design, check, sizing_report(design, check.times, check.analysis), home_z
        )
        if workspace is not None:
            good = workspace_map(
                design,
                workspace,
                legs=legs,
                parametrisation=parametrisation,
                condition_limit=workspace_condition,
                softness=workspace_softness,
            )
            summaries[key]["workspace_good_fraction"] = float(good.good.mean())
            summaries[key]["workspace_smooth_good_fraction"] = good.smooth_good_fraction
    return summaries, checks


def format_design_comparison(
    summaries: dict, name: str, samples_per_interval: int, force_unit: str = "N"
) -> str:
    """The text table of [`check_designs`][gsp_jax.check_designs]' summaries, one column
    per design; Q in ``force_unit`` (the actuation's: N m for cranks)."""
    rows = [
        ("worst condition number", "max_condition_number", "{:>12.4g}"),
        (f"peak |Q| [{force_unit}]", "peak_force", "{:>12.4g}"),
    ]
    lines = [
        f"Design on {name} (checked at {samples_per_interval} samples per interval)",
        f"  {'':<26}" + "".join(f"{key:>12}" for key in summaries),
    ]
    if all("workspace_good_fraction" in s for s in summaries.values()):
        rows.append(("good workspace", "workspace_good_fraction", "{:>12.1%}"))
    for label, key, fmt in rows:
        lines.append(f"  {label:<26}" + "".join(fmt.format(summaries[k][key]) for k in summaries))
    for key in summaries:
        spans = summaries[key]["near_singular_intervals"]
        text = ", ".join(f"{a:.4g}-{b:.4g} s" for a, b in spans) or "none"
        lines.append(f"  near-singular {key}: {text}")
    for key in summaries:
        used = " ".join(f"{u:>5.0%}" for u in summaries[key]["stroke_used"])
        lines.append(f"  stroke used per leg {key:<6} {used}")
    return "\n".join(lines)


#: A bound is active when the design lies within this fraction of the bound's scale (the
#: spacing itself, the radius or height span) of it, and met when it lies inside it or past
#: it by at most as much: the objective's penalties are soft, and leave an optimum a little
#: past the bounds it presses against. The stroke is met only within the limits themselves.
ACTIVE_FRACTION = 0.01


def constraint_report(design, objective, summary: dict) -> dict:
    """Each constraint of ``objective`` judged on ``design``'s own geometry and on its
    independent check (``summary``, [`design_summary`][gsp_jax.design_summary]), not through the
    optimiser's penalties: ``{name: {"value", "bound", "met", "active"}}``, lengths in m."""
    base, plat = (np.asarray(x) for x in (design.base_anchors, design.platform_anchors))
    spacing = least_spacing(design)
    report = {
        "anchor_spacing": _judged(spacing, objective.min_spacing, None, objective.min_spacing),
    }
    for name, points in [("base", base), ("platform", plat)]:
        for kind, values in [
            ("radius", np.hypot(points[:, 0], points[:, 1])),
            ("height", points[:, 2]),
        ]:
            bounds = getattr(objective, f"{name}_{kind}")
            if bounds is None:
                continue
            low, high = bounds
            report[f"{name}_{kind}"] = _judged(
                [float(values.min()), float(values.max())], low, high, high - low
            )
    low, high = (np.asarray(x) for x in actuator_limits(design))
    used = np.asarray(summary["leg_min_used"]), np.asarray(summary["leg_max_used"])
    margin = max(objective.stroke_margin, ACTIVE_FRACTION * float(np.min(high - low)))
    report["stroke"] = {
        "value": [float(used[0].min()), float(used[1].max())],
        "bound": [float(low.min()), float(high.max())],
        "met": bool(summary["within_stroke"]),
        "active": bool(np.any(used[0] < low + margin) or np.any(used[1] > high - margin)),
    }
    report.update(_build_constraints(design, objective, summary))
    return report


def _build_constraints(design, objective, summary: dict) -> dict:
    """The buildability constraints, judged on the dense check and the layout check of
    ``summary``: the joint limits and the leg clearance where the platform sets them, the
    polygons' simplicity and the base below the platform where the summary has a layout
    check, and no near-singular stretch along the trajectory."""
    out = {}
    given = limits_given(design)
    for name in ("base", "platform"):
        if given[f"{name}_joint_limit"]:
            limit = np.asarray(getattr(design, f"{name}_joint_limit"))
            angle = summary[f"max_{name}_joint_angle"]
            out[f"{name}_joint_angle"] = {
                "value": angle,
                "bound": float(limit.min()),
                # Within the least limit, or no joint beyond its own anywhere.
                "met": bool(angle <= float(limit.min())) or not summary["joint_limit_intervals"],
                # Active: at the limit the objective keeps (the margin inside the real one).
                "active": bool(
                    angle > (1 - objective.joint_margin - ACTIVE_FRACTION) * float(limit.min())
                ),
            }
    if given["leg_diameter"]:
        diameter = float(np.asarray(design.leg_diameter))
        clearance = summary["min_leg_clearance"]
        out["leg_clearance"] = {
            "value": clearance,
            "bound": diameter,
            "met": not summary["leg_clash_intervals"],
            "active": bool(
                clearance < (1 + objective.clearance_margin + ACTIVE_FRACTION) * diameter
            ),
        }
    if "layout_base_crossings" in summary:
        for name in ("base", "platform"):
            crossings = summary[f"layout_{name}_crossings"]
            out[f"{name}_polygon_simple"] = {
                "value": len(crossings),
                "bound": 0,
                "met": not crossings,
                "active": False,
            }
        gap = summary["layout_vertical_gap"]
        out["base_below_platform"] = {
            "value": gap,
            "bound": 0.0,
            "met": bool(summary["layout_base_below_platform"]),
            "active": False,
        }
    spans = summary["near_singular_intervals"]
    out["not_near_singular"] = {
        "value": len(spans),
        "bound": 0,
        "met": not spans,
        "active": False,
    }
    return out


def _judged(value, low, high, scale) -> dict:
    """A value (or a ``[least, greatest]`` pair) against ``low`` and ``high`` (None: none)."""
    least, greatest = (value, value) if np.isscalar(value) else value
    tol = ACTIVE_FRACTION * scale
    met = (low is None or least >= low - tol) and (high is None or greatest <= high + tol)
    active = (low is not None and least < low + tol) or (high is not None and greatest > high - tol)
    bound = low if high is None else [low, high]
    return {"value": value, "bound": bound, "met": bool(met), "active": bool(active)}


#: The objective's terms compared before and after (the plain figures beside the smooth ones).
TERMS = (
    "objective",
    "smooth_log_condition",
    "smooth_log_peak_force",
    "log_rms_force",
    "penalty",
    "worst_condition",
    "peak_force",
    "rms_force",
)


#: The workspace terms, reported where the problem has a workspace.
WORKSPACE_TERMS = ("log_workspace_fraction", "workspace_fraction")


def term_changes(initial, final) -> dict:
    """``{term: {"start", "final"}}`` of the optimiser's [`DesignTerms`][gsp_jax.DesignTerms], with
    the workspace terms where the problem has a workspace."""
    names = TERMS + (WORKSPACE_TERMS if np.isfinite(float(final.workspace_fraction)) else ())
    return {
        t: {"start": float(getattr(initial, t)), "final": float(getattr(final, t))} for t in names
    }


def verdict(terms: dict, constraints: dict) -> tuple[bool, str]:
    """Whether the optimised design is an answer: a lower objective than the start's with
    every constraint met; and why not if it is not."""
    unmet = [name for name, c in constraints.items() if not c["met"]]
    start, final = terms["objective"]["start"], terms["objective"]["final"]
    if unmet:
        return False, f"the best design breaks {', '.join(unmet)}"
    if not final < start:
        return False, f"no design beats the start's objective ({final:.6g} >= {start:.6g})"
    return True, f"objective {start:.6g} -> {final:.6g}, every constraint met"


def format_terms(terms: dict, constraints: dict) -> str:
    """The text of `term_changes` and `constraint_report`."""
    lines = ["Objective terms (optimiser's states)", f"  {'':<26}{'start':>12}{'final':>12}"]
    for name, change in terms.items():
        lines.append(f"  {name:<26}{change['start']:>12.5g}{change['final']:>12.5g}")
    lines.append("Constraints of the optimised design (from its geometry and its check)")
    for name, c in constraints.items():
        state = ("met" if c["met"] else "BROKEN") + (", active" if c["active"] else "")
        lines.append(f"  {name:<26}{state:<16}{_value_and_bound(name, c)}")
    return "\n".join(lines)


def _value_and_bound(name: str, c: dict) -> str:
    """``value (bound)`` of one constraint: angles in degrees, lengths in m, counts as they
    are."""
    if name.endswith("_angle"):
        return f"{np.rad2deg(c['value']):.3g} deg (limit {np.rad2deg(c['bound']):.3g} deg)"

    def text(x):
        return " to ".join(f"{v:.4g}" for v in x) if isinstance(x, list | tuple) else f"{x:.4g}"

    return f"{text(c['value'])} (bound {text(c['bound'])})"


class DesignChoice(NamedTuple):
    """The design `choose_design` picked among the optimiser's final layouts.

    Attributes:
        platform: the chosen design (the best final layout when none passes).
        start: index of the start that gave it.
        improved: it beats the start's objective with every constraint met.
        verdict: why it is, or why not.
        terms: `term_changes` from the user's start (start 0) to it.
        constraints: `constraint_report` of it.
        summaries, checks: ``"before"`` (the start) and ``"after"`` (it), as
            [`check_designs`][gsp_jax.check_designs] gives them.
        candidates_checked: how many final layouts the dense check judged.
    """

    platform: object
    start: int
    improved: bool
    verdict: str
    terms: dict
    constraints: dict
    summaries: dict
    checks: dict
    candidates_checked: int


def choose_design(result, problem, objective, trajectory, **check_options) -> DesignChoice:
    """The first of the optimiser's final layouts, in order of their objective, that beats
    the start's (start 0, the user's design) with every constraint met by the independent
    dense check ([`check_designs`][gsp_jax.check_designs] with ``check_options``) and the geometry;
    the best by objective, with the reason, when none does. Layouts whose objective does not beat
    the start's are not checked: they cannot be answers."""
    from ._layouts import layout_platform  # the layouts import the platform, not reports

    def platform_of(layouts, k):
        layout = jax.tree_util.tree_map(lambda x: x[k], layouts)
        return layout_platform(layout, problem.template, problem.home_z)

    start_terms = jax.tree_util.tree_map(lambda x: x[0], result.initial)
    if problem.workspace is not None:
        check_options = {
            "workspace": problem.workspace,
            "workspace_condition": objective.workspace_condition,
            "workspace_softness": objective.workspace_softness,
            **check_options,
        }
    before, before_check = check_designs(
        {"before": platform_of(result.start_layouts, 0)}, trajectory, **check_options
    )
    objectives = np.asarray(result.final_each.objective, dtype=float)
    order = [int(k) for k in np.argsort(np.where(np.isfinite(objectives), objectives, np.inf))]
    first = None
    checked = 0
    for k in order:
        if checked and not objectives[k] < float(start_terms.objective):
            break
        design = platform_of(result.final_layouts, k)
        after, after_check = check_designs({"after": design}, trajectory, **check_options)
        checked += 1
        final = jax.tree_util.tree_map(lambda x, k=k: x[k], result.final_each)
        terms = term_changes(start_terms, final)
        constraints = constraint_report(design, objective, after["after"])
        improved, why = verdict(terms, constraints)
        choice = DesignChoice(
            design,
            k,
            improved,
            why,
            terms,
            constraints,
            before | after,
            before_check | after_check,
            checked,
        )
        if improved:
            return choice
        first = first or choice
    return first._replace(candidates_checked=checked)
