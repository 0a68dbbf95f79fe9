"""The policies of ``gsp-jax optimise`` after the optimiser ran, one function each: the files
written for a better design only (the platform file, the before-and-after plot, the
optimiser's history), the JSON payload, the printed comparison, and the verdict (the exit
status, with a note on stderr where the good workspace shrank or no design was better).
"""

import json
import sys
from pathlib import Path
from typing import NamedTuple


class DesignFiles(NamedTuple):
    """The paths written into ``--out`` (each None where not written)."""

    platform_file: str | None
    plot: str | None
    history_plot: str | None


def write_design(args, machine, choice, result, name: str) -> DesignFiles:
    """A better design's files: the platform file, and without ``--no-plot`` the before and
    after plot and the optimiser's history; a failed run writes nothing, as every command."""
    from .. import plotting, write_platform_json

    out = Path(args.out)
    platform_file = plot_path = history_path = None
    if choice.improved:
        # The design with the file's sections (legs, friction, drive) kept as they were.
        # The calibration's record (its anchors' deviations) is of the old anchors: dropped;
        # the leg offsets stay with the platform, as the stroke was judged with them.
        design = machine._replace(platform=choice.platform, calibration=None)
        platform_file = str(write_platform_json(out / "optimised_platform.json", design))
    if choice.improved and not args.no_plot:
        checks = choice.checks
        fig = plotting.plot_design_comparison(
            checks["before"].times,
            checks["before"].analysis,
            checks["after"].analysis,
            labels=("start", "optimised"),
            title=f"{args.layout} layout on {name}: before and after optimisation",
        )
        plot_path = str(plotting.save(fig, out / "optimise.png"))
    if choice.improved and not args.no_plot:  # a failed run writes nothing, as every command
        fig = plotting.plot_design_history(
            result.history,
            chosen_start=choice.start,
            title=f"{args.layout} layout on {name}: the optimiser's {args.starts} start(s)",
        )
        history_path = str(plotting.save(fig, out / "optimise_history.png"))
    return DesignFiles(platform_file, plot_path, history_path)


def payload(args, problem, states, check_samples: int, choice, files: DesignFiles) -> dict:
    """The ``--json`` output: the run's settings, the chosen start, the verdict, the checks'
    summaries before and after, the objective's terms and constraints, and the files."""
    terms = choice.terms
    return {
        "layout": args.layout,
        "steps": args.steps,
        "starts": args.starts,
        "best_start": choice.start,
        "candidates_checked": choice.candidates_checked,
        "seed": args.seed,
        "states": len(problem.rho),
        "sampling": "per interval" if states is None else "by content",
        "samples_per_interval": args.samples,
        "check_samples_per_interval": check_samples,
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
        "platform_file": files.platform_file,
        "plot": files.plot,
        "history_plot": files.history_plot,
    }


def print_results(args, data: dict, choice, name: str, check_samples: int) -> None:
    """The payload as JSON with ``--json``, else the comparison, the terms and the files."""
    from .. import format_design_comparison
    from ..design._report import format_terms

    if args.json:
        json.dump(data, sys.stdout, indent=2)
        print()
        return
    print(format_design_comparison(choice.summaries, name, check_samples))
    print(format_terms(choice.terms, choice.constraints))
    if data["platform_file"]:
        print(f"Optimised platform: {data['platform_file']}")
    if data["plot"]:
        print(f"Plot: {data['plot']}")
    if data["history_plot"]:
        print(f"Optimiser history: {data['history_plot']}")


def verdict(choice, objective, workspace) -> int:
    """The exit status: 0 for a better design, else 1 with the reason on stderr; a note where
    the good workspace shrank, traded for the other terms."""
    if workspace is not None:
        good = [choice.summaries[k]["workspace_good_fraction"] for k in ("before", "after")]
        if good[1] < good[0]:
            print(
                f"gsp-jax optimise: note: the good workspace shrank, {good[0]:.1%} -> "
                f"{good[1]:.1%}, traded for the other terms: raise --workspace-weight (now "
                f"{objective.workspace_weight:g}) to favour it",
                file=sys.stderr,
            )
    if not choice.improved:
        print(
            f"gsp-jax optimise: no better design: {choice.verdict}; nothing written",
            file=sys.stderr,
        )
        return 1
    return 0
