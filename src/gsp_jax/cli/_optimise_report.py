"""What ``gsp-jax optimise`` writes and prints of its design study, one function each: the files
written for a better design only (the platform file, the before-and-after plot, the
optimiser's history), the printed summary or the JSON (the study's ``to_dict()`` and the
files), and the exit status (with a note on stderr where the good workspace shrank or no
design was better).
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
            force_unit=choice.platform.actuation.force_unit,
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


def print_results(args, study, files: DesignFiles, name: str) -> None:
    """The study and its files as JSON with ``--json``, else its summary and the files."""
    if args.json:
        json.dump({**study.to_dict(), **files._asdict()}, sys.stdout, indent=2)
        print()
        return
    print(study.summary(name))
    if files.platform_file:
        print(f"Optimised platform: {files.platform_file}")
    if files.plot:
        print(f"Plot: {files.plot}")
    if files.history_plot:
        print(f"Optimiser history: {files.history_plot}")


def verdict(study) -> int:
    """The exit status: 0 for a better design, else 1 with the reason on stderr; a note where
    the good workspace shrank, traded for the other terms."""
    good = study.good_workspace()
    if good is not None and good[1] < good[0]:
        print(
            f"gsp-jax optimise: note: the good workspace shrank, {good[0]:.1%} -> "
            f"{good[1]:.1%}, traded for the other terms: raise --workspace-weight (now "
            f"{study.objective.workspace_weight:g}) to favour it",
            file=sys.stderr,
        )
    if not study.improved:
        print(
            f"gsp-jax optimise: no better design: {study.choice.verdict}; nothing written",
            file=sys.stderr,
        )
        return 1
    return 0
