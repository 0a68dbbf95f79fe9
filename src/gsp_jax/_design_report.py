"""The report of a design before and after optimisation: each checked independently along the
trajectory (densely sampled, its own sizing report), summarised as a dict and as text."""

import numpy as np

from ._io import platform_to_dict
from ._loads import STANDARD_GRAVITY
from ._parametrisations import Parametrisation
from ._sizing import SizingReport, sizing_report
from ._sweeps import TrajectoryCheck, check_trajectory


def design_summary(platform, check: TrajectoryCheck, report: SizingReport) -> dict:
    """Anchors (m), worst condition number, peak force (N), stroke used and near-singular
    stretches (s) of one design along one trajectory, JSON-ready."""
    anchors = platform_to_dict(platform)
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
    }


def check_designs(
    designs: dict,
    trajectory,
    *,
    samples_per_interval: int,
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    parametrisation: Parametrisation = "zxz",
) -> tuple[dict, dict]:
    """Each named platform of ``designs`` checked along ``trajectory`` (a
    :class:`gsp_jax.Spline` of poses in ``parametrisation``): ``(summaries, checks)``, dicts
    by the same names, of :func:`design_summary` and :class:`gsp_jax.TrajectoryCheck`."""
    summaries, checks = {}, {}
    for key, design in designs.items():
        check = check_trajectory(
            design,
            trajectory,
            samples_per_interval=samples_per_interval,
            external_wrench=external_wrench,
            gravity=gravity,
            parametrisation=parametrisation,
        )
        checks[key] = check
        summaries[key] = design_summary(
            design, check, sizing_report(design, check.times, check.analysis)
        )
    return summaries, checks


def format_design_comparison(summaries: dict, name: str, samples_per_interval: int) -> str:
    """The text table of :func:`check_designs`' summaries, one column per design."""
    rows = [
        ("worst condition number", "max_condition_number", "{:>12.4g}"),
        ("peak |Q| [N]", "peak_force", "{:>12.4g}"),
    ]
    lines = [
        f"Design on {name} (checked at {samples_per_interval} samples per interval)",
        f"  {'':<26}" + "".join(f"{key:>12}" for key in summaries),
    ]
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
