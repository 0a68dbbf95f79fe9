"""The ``gsp-jax`` command line. Exit status: 0 success, 1 failure, 2 bad usage or input."""

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np


def _paper_command(args) -> int:
    from . import format_paper_report, load_section, paper_report

    legs = None if args.legs is None else _read_inputs(load_section, args.legs, "legs")
    data = paper_report(Path(args.out), plot=not args.no_plot, legs=legs)
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        print()
    else:
        print(format_paper_report(data))
    return 0


class InputError(Exception):
    """Bad input from the user: exit status 2, a message, no traceback."""


def _read_inputs(fn, *args, **kwargs):
    """Call a reader; its ValueErrors and warnings become input errors and printed warnings."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            value = fn(*args, **kwargs)
        except ValueError as err:
            raise InputError(str(err)) from None
    for w in caught:
        print(f"gsp-jax: warning: {w.message}", file=sys.stderr)
    return value


SECTION_LABELS = {
    "legs": "legs with mass",
    "friction": "joint friction",
    "drive": "ball-screw drive",
}


def _load_machine(args, uses=tuple(SECTION_LABELS)):
    """The platform file with its sections, each replaced by ``--legs/--friction/--drive
    FILE`` where given; a section the command does not use is reported, not dropped silently.
    Returns the machine and a one-line description of the model used."""
    from . import load_machine, load_section

    machine = _read_inputs(load_machine, args.platform)
    for name in SECTION_LABELS:
        path = getattr(args, name, None)
        if path is not None:
            machine = machine._replace(**{name: _read_inputs(load_section, path, name)})
        if getattr(machine, name) is not None and name not in uses:
            print(
                f"gsp-jax: warning: {args.platform}: the {name} section is not used by "
                f"'gsp-jax {args.command}'",
                file=sys.stderr,
            )
    used = [SECTION_LABELS[n] for n in uses if getattr(machine, n) is not None]
    return machine, "Model: " + (", ".join(used) if used else "massless, frictionless legs")


def _add_section_options(parser, names=tuple(SECTION_LABELS)) -> None:
    for name in names:
        parser.add_argument(
            f"--{name}",
            metavar="FILE",
            help=f"{SECTION_LABELS[name]}: a JSON/TOML object of its fields "
            f"(replaces the platform file's '{name}' section)",
        )


def _forces_command(args) -> int:
    from . import (
        plotting,
        read_trajectory_csv,
        sizing_report,
        trajectory_forces,
        write_forces_csv,
    )

    machine, model = _load_machine(args)
    platform = machine.platform
    times, poses = _read_inputs(read_trajectory_csv, args.trajectory, degrees=args.degrees)
    result = trajectory_forces(
        platform,
        times,
        poses,
        samples_per_interval=args.dense,
        external_wrench=None if args.wrench is None else np.asarray(args.wrench, float),
        gravity=args.gravity,
        friction=machine.friction,
        legs=machine.legs,
    )
    for line in result.warnings:
        print(f"gsp-jax: warning: {line}", file=sys.stderr)
    analysis, check = result.analysis, result.check
    path = write_forces_csv(args.output, times, analysis, machine.drive)
    print(model)
    print(sizing_report(platform, times, analysis, machine.drive))
    print(f"Forces: {path}")
    if args.plot:
        fig = plotting.plot_forces_and_condition(
            check.times,
            check.analysis.forces,
            check.analysis.condition_number,
            marks=None,
            title=f"{Path(args.trajectory).name}: actuator forces and condition number",
        )
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0


def _workspace_command(args) -> int:
    from . import plane_grid, plotting, tilt_grid, workspace_map, write_workspace_csv

    machine, model = _load_machine(args, uses=("legs",))  # at rest: no friction, no drive
    to_rad = np.deg2rad if args.degrees else np.asarray
    if args.tilt is not None:
        if args.position is None:
            raise InputError("--tilt needs --position X Y Z")
        grid, psi, theta = tilt_grid(args.position, float(to_rad(args.tilt)), args.n)
        axes = (np.rad2deg(psi), np.rad2deg(theta), "tilt azimuth psi [deg]", "tilt theta [deg]")
    else:
        if args.z is None or args.x is None or args.y is None:
            raise InputError("give --x MIN MAX --y MIN MAX --z Z (or --position X Y Z --tilt MAX)")
        orientation = to_rad(np.asarray(args.orientation or [0.0, 0.0, 0.0], float))
        grid, x, y = plane_grid(orientation, args.x, args.y, args.z, args.n)
        axes = (x, y, "x [m]", "y [m]")
    size = grid[..., 0].size
    result = workspace_map(machine.platform, grid, progress=size > 20_000, legs=machine.legs)
    out = write_workspace_csv(args.output, grid, result)
    print(model)
    print(result.summary)
    print(f"Map: {out}")
    if args.plot:
        fig = plotting.plot_workspace(
            axes[0],
            axes[1],
            result.condition_number,
            xlabel=axes[2],
            ylabel=axes[3],
            mask=~result.within_stroke,
            title="condition number (blank: outside the stroke)",
        )
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0


def _optimise_command(args) -> int:
    import jax.numpy as jnp

    from . import (
        PAPER_EXTERNAL_WRENCH,
        Optimiser,
        check_designs,
        default_objective,
        design_problem,
        format_design_comparison,
        initial_layout,
        layout_platform,
        optimise_design,
        paper_platform,
        paper_track,
        plotting,
        trajectory_from_csv,
        write_platform_json,
    )

    if args.steps < 1 or args.starts < 1 or args.samples < 1 or args.check_samples < 1:
        raise InputError("--steps, --starts, --samples and --check-samples must be >= 1")
    platform = (
        paper_platform() if args.platform is None else _load_machine(args, uses=())[0].platform
    )
    if args.trajectory is None:
        track, name = paper_track(), "the paper's track"
    else:
        track = _read_inputs(trajectory_from_csv, args.trajectory, degrees=args.degrees)
        name = Path(args.trajectory).name
    if args.wrench is not None:
        wrench = np.asarray(args.wrench, float)
    else:
        wrench = PAPER_EXTERNAL_WRENCH if args.trajectory is None else np.zeros(6)
    problem = design_problem(
        platform,
        track,
        samples_per_interval=args.samples,
        external_wrench=wrench,
        gravity=args.gravity,
    )

    try:
        objective = default_objective(
            platform,
            peak_force_weight=args.force_weight,
            stroke_margin=args.stroke_margin,
            min_spacing=args.min_spacing,
            height_tolerance=args.height_tolerance,
            base_radius=args.base_radius,
            platform_radius=args.platform_radius,
        )
    except ValueError as err:
        raise InputError(str(err)) from None
    layout = initial_layout(args.layout, platform, problem.home_z)
    num_params = sum(int(jnp.size(x)) for x in layout)
    print(
        f"gsp-jax optimise: {args.layout} layout ({num_params} parameters) on {name}, "
        f"{args.steps} steps, {args.starts} start(s), {len(problem.rho)} states",
        file=sys.stderr,
    )
    result = optimise_design(
        problem,
        layout,
        objective,
        Optimiser(learning_rate=args.learning_rate, steps=args.steps),
        num_starts=args.starts,
        seed=args.seed,
        progress=True,
    )
    start_platform = layout_platform(layout, platform, problem.home_z)
    summaries, checks = check_designs(
        {"before": start_platform, "after": result.platform},
        track,
        samples_per_interval=args.check_samples,
        external_wrench=wrench,
        gravity=args.gravity,
    )
    out = Path(args.out)
    platform_file = write_platform_json(out / "optimised_platform.json", result.platform)
    plot_path = None
    if not args.no_plot:
        fig = plotting.plot_design_comparison(
            checks["before"].times,
            checks["before"].analysis,
            checks["after"].analysis,
            labels=("start", "optimised"),
            title=f"{args.layout} layout on {name}: before and after optimisation",
        )
        plot_path = str(plotting.save(fig, out / "optimise.png"))
    data = {
        "layout": args.layout,
        "steps": args.steps,
        "starts": args.starts,
        "best_start": result.best_start,
        "seed": args.seed,
        "check_samples_per_interval": args.check_samples,
        **summaries,
        "optimiser_reported": {
            "max_condition_number": float(result.final.worst_condition),
            "peak_force": float(result.final.peak_force),
            "objective_start": float(result.initial.objective[result.best_start]),
            "objective_final": float(result.final.objective),
        },
        "platform_file": str(platform_file),
        "plot": plot_path,
    }
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        print()
        return 0
    print(format_design_comparison(summaries, name, args.check_samples))
    print(f"Optimised platform: {platform_file}")
    if plot_path:
        print(f"Plot: {plot_path}")
    return 0


def _add_load_options(parser, wrench_help: str) -> None:
    """``--gravity`` and ``--wrench``, shared by the commands that solve for forces."""
    from . import STANDARD_GRAVITY

    parser.add_argument("--gravity", type=float, default=STANDARD_GRAVITY, help="m/s^2 (0: off)")
    parser.add_argument(
        "--wrench",
        type=float,
        nargs=6,
        metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"),
        help=wrench_help,
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="gsp-jax", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    paper = commands.add_parser("paper", help="reproduce the paper's example (§7)")
    paper.add_argument("--json", action="store_true", help="print the results as JSON")
    paper.add_argument("--out", default="gsp-jax-out", help="folder for the plot")
    paper.add_argument("--no-plot", action="store_true", help="skip the PNG")
    paper.add_argument(
        "--legs", metavar="FILE", help="legs for the Table 3 re-run with legs (JSON/TOML object)"
    )
    paper.set_defaults(run=_paper_command)

    forces = commands.add_parser("forces", help="actuator forces along a trajectory CSV")
    forces.add_argument("trajectory", help="CSV with header t,x,y,z,psi,theta,phi")
    forces.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    forces.add_argument("-o", "--output", required=True, help="output CSV")
    forces.add_argument("--plot", help="PNG of forces and condition number")
    forces.add_argument("--degrees", action="store_true", help="angles in the CSV are degrees")
    _add_load_options(forces, "external wrench at P, world frame, N and N m")
    _add_section_options(forces)
    forces.add_argument(
        "--dense",
        type=int,
        default=20,
        help="samples per interval for the singularity check between rows",
    )
    forces.set_defaults(run=_forces_command)

    workspace = commands.add_parser("workspace", help="condition number and forces over a grid")
    workspace.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    workspace.add_argument("-o", "--output", required=True, help="output CSV")
    workspace.add_argument("--plot", help="PNG heat map")
    workspace.add_argument("--x", type=float, nargs=2, metavar=("MIN", "MAX"))
    workspace.add_argument("--y", type=float, nargs=2, metavar=("MIN", "MAX"))
    workspace.add_argument("--z", type=float, help="height of the position grid, m")
    workspace.add_argument("--orientation", type=float, nargs=3, metavar=("PSI", "THETA", "PHI"))
    workspace.add_argument("--position", type=float, nargs=3, metavar=("X", "Y", "Z"))
    workspace.add_argument(
        "--tilt", type=float, help="max tilt of an orientation map at --position"
    )
    workspace.add_argument("--degrees", action="store_true", help="angles given in degrees")
    workspace.add_argument("--n", type=int, default=81, help="grid points per axis")
    _add_section_options(workspace, ("legs",))
    workspace.set_defaults(run=_workspace_command)

    optimise = commands.add_parser(
        "optimise", help="move the anchors away from singularity along a trajectory (optax)"
    )
    optimise.add_argument(
        "--layout", default="free", choices=["free", "symmetric", "semi-regular", "cubic"]
    )
    optimise.add_argument("--platform", help="platform file (default: the paper's platform)")
    optimise.add_argument("--trajectory", help="trajectory CSV (default: the paper's track)")
    optimise.add_argument("--degrees", action="store_true", help="angles in the CSV are degrees")
    optimise.add_argument("--steps", type=int, default=300, help="optimiser steps")
    optimise.add_argument("--starts", type=int, default=1, help="layouts optimised side by side")
    optimise.add_argument("--seed", type=int, default=0, help="seeds the extra starts")
    optimise.add_argument("--learning-rate", type=float, default=0.02, help="m or rad per step")
    optimise.add_argument(
        "--samples", type=int, default=40, help="samples per knot interval in the objective"
    )
    optimise.add_argument(
        "--check-samples",
        type=int,
        default=200,
        help="samples per knot interval of the independent check before and after",
    )
    optimise.add_argument(
        "--force-weight", type=float, default=0.1, help="weight of the peak-force term"
    )
    optimise.add_argument("--min-spacing", type=float, default=0.3, help="between anchors, m")
    optimise.add_argument("--stroke-margin", type=float, default=0.05, help="m")
    optimise.add_argument(
        "--height-tolerance",
        type=float,
        default=0.1,
        help="anchors stay within this of their start's z range, m",
    )
    optimise.add_argument("--base-radius", type=float, nargs=2, metavar=("MIN", "MAX"))
    optimise.add_argument("--platform-radius", type=float, nargs=2, metavar=("MIN", "MAX"))
    _add_load_options(
        optimise, "external wrench at P, world frame (default: the paper's on its track, else 0)"
    )
    optimise.add_argument("--json", action="store_true", help="print the results as JSON")
    optimise.add_argument("--out", default="gsp-jax-out", help="folder for the plot and platform")
    optimise.add_argument("--no-plot", action="store_true", help="skip the PNG")
    optimise.set_defaults(run=_optimise_command)
    args = parser.parse_args(argv)

    import jax

    jax.config.update("jax_enable_x64", True)  # near-singular poses need float64
    try:
        return args.run(args)
    except InputError as err:
        print(f"gsp-jax: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. `head`
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silences the flush at exit
        return 0
    except (ValueError, OSError) as err:
        print(f"gsp-jax: error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
