"""The ``gsp-jax`` command line. Exit status: 0 success, 1 failure, 2 bad usage or input."""

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

CONVENTIONS = {
    "frames": "world: base, z up, gravity along -z; platform: fixed to the plate, origin P",
    "rotation": "R_world_platform = Rz(psi) Rx(theta) Rz(phi), radians inside",
    "forces": "Q_i: force of actuator i on the platform along A_i -> B_i, positive pushing",
    "external_wrench": "force at P in the world frame; moment about P in the world frame",
    "motion_7f": (
        "same at every point: acceleration of P (0.1, 0.01, 0.002) m/s^2 in the world frame; "
        "angular velocity (0.8, 0.16, 0.01) deg/s and angular acceleration "
        "(0.15, 0.1, 0.01) deg/s^2 in the platform frame"
    ),
    "paper_conventions": (
        "gravity omitted, and the sign of (15) evaluated with dPsi/dq = +diag(2q) as printed "
        "(the derivative of the paper's Psi is -diag(2q)): Q_paper = -Q"
    ),
    "condition_number": (
        "homogenised twist-Jacobian condition number (unit leg directions, moment arms over "
        "the RMS platform radius); near-singular above the threshold"
    ),
}


def _paper_data(out_dir: Path, plot: bool, legs=None) -> dict:
    from . import NEAR_SINGULAR_CONDITION, plotting
    from ._paper import ILLUSTRATIVE_LEGS, SINGULAR_POINT, paper_example
    from ._sweeps import intervals

    r = paper_example(legs=ILLUSTRATIVE_LEGS if legs is None else legs)
    variants = {}
    for name, forces in [
        ("full_physics", r.forces_full),
        ("paper_conventions", r.forces_paper_conventions),
    ]:
        variants[name] = {
            "forces": forces.tolist(),
            "relative_difference_per_point": r.table3_relative_difference(forces).tolist(),
            "overall_difference_regular_points": r.table3_overall_difference(forces),
        }
    data = {
        "conventions": CONVENTIONS,
        "poses_deg": np.column_stack([r.poses[:, :3], np.rad2deg(r.poses[:, 3:])]).tolist(),
        "table2": {
            "ours": r.leg_lengths.tolist(),
            "paper": r.table2.tolist(),
            "max_abs_difference": r.table2_max_error,
            "tolerance": 2.5e-4,
        },
        "singularity": {
            "cond_dpsi_drho": r.cond_dpsi_drho.tolist(),
            "cond_twist_raw": r.cond_twist_raw.tolist(),
            "cond_twist_homogenised": r.cond_twist_homogenised.tolist(),
            "near_singular": r.near_singular.tolist(),
            "threshold": NEAR_SINGULAR_CONDITION,
            "singular_points": [int(i) + 1 for i in np.flatnonzero(r.near_singular)],
            "expected_singular_point": SINGULAR_POINT + 1,
        },
        "table3": {
            "paper": r.table3.tolist(),
            **variants,
            "full_physics_with_legs": {
                "legs": {k: np.asarray(v, float).tolist() for k, v in r.legs._asdict().items()},
                "legs_source": "illustrative, not from the paper" if legs is None else "file",
                "forces": r.forces_with_legs.tolist(),
                "change_vs_legless_per_point": r.legs_change.tolist(),
            },
        },
        "track": {
            "max_condition_number": float(r.track_condition.max()),
            "max_abs_force": float(np.abs(r.track_forces).max()),
            "near_singular_fraction": float(np.mean(r.track_condition > NEAR_SINGULAR_CONDITION)),
            "near_singular_stretches": intervals(
                r.track_s, r.track_condition > NEAR_SINGULAR_CONDITION
            ),
        },
        "plot": None,
    }
    if plot:
        fig = plotting.plot_forces_and_condition(
            r.track_s,
            r.track_forces,
            r.track_condition,
            xlabel="track parameter (1-6 = Table 1 points)",
            marks=np.arange(1, 7),
            title="Paper §7 track, full physics: forces and condition number",
        )
        data["plot"] = str(plotting.save(fig, out_dir / "paper_track.png"))
    return data


def _row(label, values, fmt="{:>11.4f}"):
    return f"  {label:<10}" + "".join(fmt.format(v) for v in values)


def _force_fmt(v):
    return f"{v:>11.3e}" if abs(v) >= 1e5 else f"{v:>11.3f}"


def _print_paper(data: dict) -> None:
    print("gsp-jax paper: the example of §7, recomputed\n")
    print("Conventions:")
    for key, text in data["conventions"].items():
        print(f"  {key}: {text}")
    t2 = data["table2"]
    print(
        f"\nTable 2, leg lengths [m]: ours / paper / difference (max {t2['max_abs_difference']:.2e}"
        f", tolerance {t2['tolerance']:.1e}: anchors printed to 3 decimals)"
    )
    ours, paper = np.asarray(t2["ours"]), np.asarray(t2["paper"])
    print("  " + " " * 10 + "".join(f"{'point ' + str(i + 1):>11}" for i in range(6)))
    for leg in range(6):
        print(_row(f"q{leg + 1} ours", ours[:, leg]))
        print(_row("   paper", paper[:, leg]))
        print(_row("   diff", ours[:, leg] - paper[:, leg], "{:>11.1e}"))
    s = data["singularity"]
    print(f"\nConditioning (near-singular above {s['threshold']:g}):")
    print(_row("dPsi/drho", s["cond_dpsi_drho"], "{:>11.3g}"))
    print(_row("twist raw", s["cond_twist_raw"], "{:>11.3g}"))
    print(_row("twist hom.", s["cond_twist_homogenised"], "{:>11.3g}"))
    flags = ["SINGULAR" if f else "ok" for f in s["near_singular"]]
    print("  " + f"{'flag':<10}" + "".join(f"{f:>11}" for f in flags))
    t3 = data["table3"]
    paper3 = np.asarray(t3["paper"])
    for name, title in [
        ("paper_conventions", "paper's apparent conventions (gravity off, Q_paper = -Q)"),
        ("full_physics", "full physics (gravity on, Q positive pushing)"),
    ]:
        v = t3[name]
        forces = np.asarray(v["forces"])
        print(f"\nTable 3 [N], {title}: ours / paper")
        for leg in range(6):
            print(f"  Q{leg + 1} ours  " + "".join(_force_fmt(x) for x in forces[:, leg]))
            print("     paper " + "".join(_force_fmt(x) for x in paper3[:, leg]))
        print(_row("rel. diff", v["relative_difference_per_point"], "{:>11.1%}"))
        print(
            f"  overall over the five regular points: {v['overall_difference_regular_points']:.1%}"
        )
    w = t3["full_physics_with_legs"]
    legs = w["legs"]
    print(
        f"\nTable 3 [N], full physics with legs ({w['legs_source']}: cylinder "
        f"{np.max(legs['m1']):g} kg, piston {np.max(legs['m2']):g} kg; P at rest, the paper gives "
        "no velocity): with legs / without"
    )
    full = np.asarray(t3["full_physics"]["forces"])
    for leg in range(6):
        print(
            f"  Q{leg + 1} legs  " + "".join(_force_fmt(x) for x in np.asarray(w["forces"])[:, leg])
        )
        print("     none  " + "".join(_force_fmt(x) for x in full[:, leg]))
    print(_row("change", w["change_vs_legless_per_point"], "{:>11.0%}"))
    print("  (change: max |Q_legs - Q| over the legs, relative to max |Q| without legs)")
    print(
        "\nTable 3 cannot be matched exactly: its forces (a few N) only fit with the platform's "
        "147 N weight left out, and then with the opposite sign to the pushing-positive Q; "
        "the remaining difference (above) is not removed by any plausible choice of frames. "
        "Point 4 lies on a singularity: its forces are set by the condition number, not by the "
        "load, and are not physical."
    )
    track = data["track"]
    print(
        f"\nDense track (1,001 poses): max condition number {track['max_condition_number']:.3g}, "
        f"max |Q| {track['max_abs_force']:.3g} N, near-singular on "
        f"{track['near_singular_fraction']:.1%} of it, at track parameter "
        + ", ".join(f"{a:.3f}-{b:.3f}" for a, b in track["near_singular_stretches"])
    )
    if data["plot"]:
        print(f"Plot: {data['plot']}")


def _paper_command(args) -> int:
    from ._io import load_section

    legs = None if args.legs is None else _read_inputs(load_section, args.legs, "legs")
    data = _paper_data(Path(args.out), plot=not args.no_plot, legs=legs)
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        print()
    else:
        _print_paper(data)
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
    from ._io import load_machine, load_section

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
    from . import plotting
    from ._io import write_forces_csv
    from ._sweeps import check_trajectory, sizing_report, sweep
    from ._trajectory import fit_spline, read_trajectory_csv, sample_spline

    machine, model = _load_machine(args)
    platform, legs, friction = machine.platform, machine.legs, machine.friction
    times, poses = _read_inputs(read_trajectory_csv, args.trajectory, degrees=args.degrees)
    wrench = None if args.wrench is None else np.asarray(args.wrench, float)
    spline = fit_spline(times, poses, boundary="natural")
    rho, rho_dot, rho_ddot = sample_spline(spline, times)
    analysis = sweep(
        platform,
        rho,
        rho_dot,
        rho_ddot,
        external_wrench=wrench,
        gravity=args.gravity,
        progress=len(times) > 20_000,
        friction=friction,
        legs=legs,
    )
    check = check_trajectory(
        platform,
        spline,
        samples_per_interval=args.dense,
        external_wrench=wrench,
        gravity=args.gravity,
        friction=friction,
        legs=legs,
    )
    for name, intervals in [
        ("near-singular", check.near_singular_intervals),
        ("outside the stroke limits", check.out_of_stroke_intervals),
    ]:
        if intervals:
            spans = ", ".join(f"{a:.4g}-{b:.4g} s" for a, b in intervals)
            print(
                f"gsp-jax: warning: trajectory {name} at t = {spans} "
                f"(checked {args.dense} samples per interval)",
                file=sys.stderr,
            )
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
    import csv

    from . import plotting
    from ._sweeps import orientation_grid, position_grid, workspace_map

    machine, model = _load_machine(args, uses=("legs",))  # at rest: no friction, no drive
    platform = machine.platform
    to_rad = np.deg2rad if args.degrees else np.asarray
    if args.tilt is not None:
        if args.position is None:
            raise InputError("--tilt needs --position X Y Z")
        psi = np.linspace(-np.pi, np.pi, args.n)
        theta = np.linspace(0.0, float(to_rad(args.tilt)), args.n)
        grid = np.array(orientation_grid(args.position, psi, theta, [0.0]))[:, :, 0]
        grid[..., 5] = -grid[..., 3]  # φ = -ψ: tilt by θ towards azimuth ψ without net twist
        axes = (np.rad2deg(psi), np.rad2deg(theta), "tilt azimuth psi [deg]", "tilt theta [deg]")
    else:
        if args.z is None or args.x is None or args.y is None:
            raise InputError("give --x MIN MAX --y MIN MAX --z Z (or --position X Y Z --tilt MAX)")
        x, y = np.linspace(*args.x, args.n), np.linspace(*args.y, args.n)
        orientation = to_rad(np.asarray(args.orientation or [0.0, 0.0, 0.0], float))
        grid = np.asarray(position_grid(orientation, x, y, [args.z]))[:, :, 0]
        axes = (x, y, "x [m]", "y [m]")
    result = workspace_map(platform, grid, progress=grid[..., 0].size > 20_000, legs=machine.legs)
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(
            [
                "x",
                "y",
                "z",
                "psi",
                "theta",
                "phi",
                "condition_number",
                "max_abs_force",
                "within_stroke",
                "near_singular",
            ]
        )
        for pose, c, q, w, s in zip(
            grid.reshape(-1, 6),
            result.condition_number.ravel(),
            result.max_abs_force.ravel(),
            result.within_stroke.ravel(),
            result.near_singular.ravel(),
            strict=True,
        ):
            writer.writerow(
                [*map(repr, map(float, pose)), repr(float(c)), repr(float(q)), int(w), int(s)]
            )
    reachable = result.within_stroke
    print(model)
    print(
        f"Workspace map: {grid[..., 0].size} poses, {reachable.mean():.1%} within stroke, "
        f"{(result.near_singular & reachable).mean():.1%} near-singular and within stroke"
    )
    if reachable.any():
        print(
            f"  condition number within stroke: {result.condition_number[reachable].min():.3g} to "
            f"{result.condition_number[reachable].max():.3g}; max |Q| up to "
            f"{result.max_abs_force[reachable].max():.3g} N"
        )
    print(f"Map: {out}")
    if args.plot:
        fig = plotting.plot_workspace(
            axes[0],
            axes[1],
            result.condition_number,
            xlabel=axes[2],
            ylabel=axes[3],
            mask=~reachable,
            title="condition number (blank: outside the stroke)",
        )
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0


def _design_summary(platform, check, report) -> dict:
    from ._io import platform_to_dict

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


def _optimise_command(args) -> int:
    import jax.numpy as jnp

    from . import plotting
    from ._design import DesignObjective, Optimiser, design_problem, optimise_design
    from ._io import platform_to_dict
    from ._layouts import initial_layout, layout_platform
    from ._paper import EXTERNAL_WRENCH
    from ._platform import paper_platform
    from ._sweeps import check_trajectory, sizing_report
    from ._trajectory import paper_track, trajectory_from_csv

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
        wrench = EXTERNAL_WRENCH if args.trajectory is None else np.zeros(6)
    problem = design_problem(
        platform,
        track,
        samples_per_interval=args.samples,
        external_wrench=wrench,
        gravity=args.gravity,
    )

    def radius_bounds(points, given):
        if given is not None:
            return tuple(given)
        r = np.linalg.norm(np.asarray(points)[:, :2], axis=-1)
        return (0.5 * float(r.min()), 1.25 * float(r.max()))

    def height_bounds(points):
        z = np.asarray(points)[:, 2]
        return (float(z.min()) - args.height_tolerance, float(z.max()) + args.height_tolerance)

    try:
        objective = DesignObjective(
            peak_force_weight=args.force_weight,
            stroke_margin=args.stroke_margin,
            min_spacing=args.min_spacing,
            base_radius=radius_bounds(platform.base_anchors, args.base_radius),
            platform_radius=radius_bounds(platform.platform_anchors, args.platform_radius),
            base_height=height_bounds(platform.base_anchors),
            platform_height=height_bounds(platform.platform_anchors),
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
    summaries, checks = {}, {}
    for key, design in [("before", start_platform), ("after", result.platform)]:
        check = check_trajectory(
            design,
            track,
            samples_per_interval=args.check_samples,
            external_wrench=wrench,
            gravity=args.gravity,
        )
        checks[key] = check
        summaries[key] = _design_summary(
            design, check, sizing_report(design, check.times, check.analysis)
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    platform_file = out / "optimised_platform.json"
    platform_file.write_text(json.dumps(platform_to_dict(result.platform), indent=2))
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
    rows = [
        ("worst condition number", "max_condition_number", "{:>12.4g}"),
        ("peak |Q| [N]", "peak_force", "{:>12.4g}"),
    ]
    print(f"Design on {name} (checked at {args.check_samples} samples per interval)")
    print(f"  {'':<26}{'before':>12}{'after':>12}")
    for label, key, fmt in rows:
        print(f"  {label:<26}" + "".join(fmt.format(summaries[k][key]) for k in summaries))
    for key in summaries:
        spans = summaries[key]["near_singular_intervals"]
        text = ", ".join(f"{a:.4g}-{b:.4g} s" for a, b in spans) or "none"
        print(f"  near-singular {key}: {text}")
    for key in summaries:
        used = " ".join(f"{u:>5.0%}" for u in summaries[key]["stroke_used"])
        print(f"  stroke used per leg {key:<6} {used}")
    print(f"Optimised platform: {platform_file}")
    if plot_path:
        print(f"Plot: {plot_path}")
    return 0


def _add_load_options(parser, wrench_help: str) -> None:
    """``--gravity`` and ``--wrench``, shared by the commands that solve for forces."""
    parser.add_argument("--gravity", type=float, default=9.80665, help="m/s^2 (0: off)")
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
