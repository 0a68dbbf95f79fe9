"""The ``gsp-jax`` command line: actuator forces, workspace maps, design optimisation,
calibration and tolerance analysis of a Gough–Stewart platform described by a platform file.

Exit status: 0 success, 1 failure, 2 bad usage or input (a message naming the option, file,
row, column or key; nothing written), 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
Every option is checked, and every output path tried for writability, before any work, so
a bad value costs milliseconds and never an overwritten input or a half-written file.
"""

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

from ._compile_cache import CACHE_ENV, cache_dir, default_cache_dir, use_compile_cache
from ._inputs import (
    WORKSPACE_BOX_POINTS,
    InputError,
    Terminated,
    add_section_options,
    check_option,
    check_out_folder,
    check_output,
    check_parametrisation_option,
    check_workspace_goal_options,
    check_workspace_options,
    input_files,
    load_command_machine,
    on_sigterm,
    read_inputs,
    terminate,
    workspace_goal_poses,
)


def _paper_command(args) -> int:
    from .. import format_paper_report, load_section, paper_report

    if not args.no_plot:
        check_out_folder("--out", args.out, ["paper_track.png"], input_files(args))
    legs = None if args.legs is None else read_inputs(load_section, args.legs, "legs")
    data = paper_report(Path(args.out), plot=not args.no_plot, legs=legs)
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        print()
    else:
        print(format_paper_report(data))
    return 0


def _forces_command(args) -> int:
    from .. import (
        plotting,
        read_trajectory,
        sizing_report,
        trajectory_forces,
        write_forces_csv,
    )

    check_option(args, "finite", "gravity", "wrench")
    check_option(args, "count", "dense")
    check_option(args, "positive", "smooth")
    inputs = input_files(args)
    check_output("-o/--output", args.output, inputs)
    if args.plot is not None:
        check_output(
            "--plot", args.plot, [*inputs, ("the -o/--output file", args.output)], plot=True
        )
    log = read_inputs(read_trajectory, args.trajectory, degrees=args.degrees)
    times, poses, velocities, accelerations = log[:4]
    if log.parametrisation != "zxz":
        print(
            f"gsp-jax: {args.trajectory}: orientation read as {', '.join(log.columns[3:])} "
            f"({log.parametrisation!r})",
            file=sys.stderr,
        )
    machine, model = load_command_machine(args)
    platform = machine.platform
    try:
        result = trajectory_forces(
            platform,
            times,
            poses,
            samples_per_interval=args.dense,
            cutoff_hz=args.smooth,
            velocities=velocities,
            accelerations=accelerations,
            printed_degrees=args.degrees,
            external_wrench=None if args.wrench is None else np.asarray(args.wrench, float),
            gravity=args.gravity,
            friction=machine.friction,
            legs=machine.legs,
            parametrisation=log.parametrisation,
        )
    except ValueError as err:  # the filter's own checks: cutoff below Nyquist, uniform rows
        if args.smooth is None or not str(err).startswith(("cutoff_hz", "times")):
            raise
        raise InputError(f"--smooth {args.smooth:g} on {args.trajectory}: {err}") from None
    for line in result.warnings:
        print(f"gsp-jax: warning: {line}", file=sys.stderr)
    analysis, check = result.analysis, result.check
    path = write_forces_csv(args.output, times, analysis, machine.drive)
    print(model)
    print(sizing_report(platform, times, analysis, machine.drive))
    print(f"Forces: {path}")
    if args.plot:
        drive = None  # with a drive, its torque, speed and current in panels of their own
        if machine.drive is not None:
            from .. import drive_requirements

            drive = drive_requirements(
                machine.drive, analysis.forces, analysis.leg_velocities, analysis.leg_accelerations
            )
        fig = plotting.plot_forces_and_condition(
            times,
            analysis.forces,
            check.condition_number,
            condition_x=check.times,
            marks=None,
            title=f"{Path(args.trajectory).name}: actuator forces and condition number",
            drive=drive,
        )
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0


def _map_grid(args):
    """The poses of a map's grid options (checked by ``check_workspace_options``) and its
    axes ``(first, second, first label, second label)``."""
    from .. import coordinates_from_rotation, plane_grid, tilt_grid

    to_rad = np.deg2rad if args.degrees else np.asarray
    parametrisation = args.parametrisation
    if args.tilt is not None:
        grid, psi, theta = tilt_grid(
            args.position, float(to_rad(args.tilt)), args.n, parametrisation=parametrisation
        )
        return grid, (
            np.rad2deg(psi),
            np.rad2deg(theta),
            "tilt azimuth psi [deg]",
            "tilt theta [deg]",
        )
    if args.orientation is None:  # level: the identity's coordinates
        orientation = np.asarray(coordinates_from_rotation(np.eye(3), parametrisation))
    elif parametrisation == "quaternion":
        orientation = np.asarray(args.orientation, float)
    else:
        orientation = to_rad(np.asarray(args.orientation, float))
    grid, x, y = plane_grid(orientation, args.x, args.y, args.z, args.n)
    return grid, (x, y, "x [m]", "y [m]")


#: Greek letters of the Z-X-Z angles in a plot's title.
_GREEK = {"psi": "ψ", "theta": "θ", "phi": "φ"}


def map_fixed(args) -> str:
    """What a map's grid holds fixed, for its plot's title, in the units given: the height
    and orientation of a position map (``z = 0.2 m, ψ = 0, θ = 0.3, φ = 0 rad fixed``), the
    position of an orientation map."""
    from .. import coordinates_from_rotation, pose_columns

    if args.tilt is not None:
        x, y, z = args.position
        return f"x, y, z = {x:.4g}, {y:.4g}, {z:.4g} m fixed, tilts without twist about z"
    names = [_GREEK.get(n, n) for n in pose_columns(args.parametrisation)[3:]]
    unit = "" if args.parametrisation == "quaternion" else " deg" if args.degrees else " rad"
    if args.orientation is None:  # level: the identity's coordinates (zeros but a quaternion's)
        values = np.asarray(coordinates_from_rotation(np.eye(3), args.parametrisation))
        values = np.rad2deg(values) if unit == " deg" else values
    else:
        values = np.asarray(args.orientation, float)
    coordinates = ", ".join(
        f"{name} = {value + 0.0:.4g}" for name, value in zip(names, values, strict=True)
    )
    return f"z = {args.z:.4g} m, {coordinates}{unit} fixed"


def _workspace_command(args) -> int:
    from .. import plotting, workspace_map, write_workspace_csv

    check_workspace_options(args)
    inputs = input_files(args)
    check_output("-o/--output", args.output, inputs)
    if args.plot is not None:
        check_output(
            "--plot", args.plot, [*inputs, ("the -o/--output file", args.output)], plot=True
        )
    machine, model = load_command_machine(args, uses=("legs",))  # at rest: no friction, no drive
    parametrisation = args.parametrisation
    grid, axes = _map_grid(args)
    size = grid[..., 0].size
    result = workspace_map(
        machine.platform,
        grid,
        progress=size > 20_000,
        legs=machine.legs,
        parametrisation=parametrisation,
        condition_limit=args.condition,
    )
    out = write_workspace_csv(args.output, grid, result)
    print(model)
    print(result.summary)
    print(f"Map: {out}")
    if args.plot:
        fig = plotting.plot_workspace_maps(
            axes[0],
            axes[1],
            result.condition_number,
            result.max_abs_force,
            xlabel=axes[2],
            ylabel=axes[3],
            mask=~result.within_stroke,
            threshold=result.condition_limit,
            title=f"{map_fixed(args)} (blank: outside the stroke)",
        )
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0


OPTIMISE_FILES = ("optimised_platform.json", "optimise.png", "optimise_history.png")
#: Default state budgets of ``optimise``: the objective's states, placed by the trajectory's
#: content, and the independent check's, spread over its knot intervals.
OBJECTIVE_STATES, MAX_SAMPLES = 1000, 40
CHECK_STATES, MAX_CHECK_SAMPLES = 20_000, 200


def samples_per_interval(given, intervals: int, budget: int, most: int) -> int:
    """``given``, or about ``budget`` states over ``intervals``, between 1 and ``most`` each."""
    if given is not None:
        return given
    return max(1, min(most, -(-budget // intervals)))


def _calibrate_command(args) -> int:
    from .. import SUSPECT_SIGMA, calibrate, load_machine, read_measurements, write_platform_json

    check_option(args, "finite", "target", "instrument_guess")
    check_option(args, "non-negative", "reading_std", "position_std", "orientation_std")
    check_option(args, "positive", "max_std")
    check_output("-o/--output", args.output, input_files(args))
    data = read_inputs(read_measurements, args.measurements, degrees=args.degrees)
    machine = read_inputs(load_machine, args.platform)  # its sections go on to the output
    guess = None
    if args.instrument_guess is not None:
        guess = np.asarray(args.instrument_guess, float)
        guess[3:] = np.deg2rad(guess[3:]) if args.degrees else guess[3:]
    try:
        result = calibrate(
            machine.platform,
            data.poses,
            data.readings,
            parametrisation=data.parametrisation,
            instrument=args.instrument,
            instrument_guess=guess,
            target_platform=args.target,
            reading_std=args.reading_std,
            position_std=args.position_std,
            orientation_std=None
            if args.orientation_std is None
            else float(np.deg2rad(args.orientation_std) if args.degrees else args.orientation_std),
            max_std=args.max_std,
        )
    except ValueError as err:
        raise InputError(f"{args.measurements}: {err}") from None
    if not result.identifiable and not args.accept_unidentifiable:
        print(result.summary, file=sys.stderr)
        raise InputError(
            f"{args.measurements}: these {len(data.poses)} poses leave "
            f"{len(result.unidentifiable)} parameter combination(s) unidentified (above); "
            "nothing written. Measure more varied poses (gsp-jax plan-calibration), or write "
            "the partial result, those combinations held at the nominal, with "
            "--accept-unidentifiable"
        )
    if not result.converged:
        print(
            "gsp-jax: warning: the least-squares solve did not converge; the estimate is "
            "its last step",
            file=sys.stderr,
        )
    if len(result.suspect_poses):
        rows = ", ".join(str(data.lines[k]) for k in result.suspect_poses[:10])
        print(
            f"gsp-jax: warning: {args.measurements}: row(s) {rows}: a residual beyond "
            f"{SUSPECT_SIGMA:g} standard deviations of the others' noise (a bad "
            "measurement?); it pulls the fit: remove the row and calibrate again",
            file=sys.stderr,
        )
    calibrated = machine._replace(platform=result.platform, calibration=result.section())
    out = write_platform_json(args.output, calibrated)
    if args.json:
        json.dump(result.to_dict() | {"output": str(out)}, sys.stdout, indent=2)
        print()
    else:
        print(result.summary)
        print(f"Calibrated platform: {out}")
    return 0


def _plan_calibration_command(args) -> int:
    import jax

    from .. import (
        OBSERVABILITY_INDICES,
        load_platform,
        plan_calibration,
        pose_size,
        write_poses_csv,
    )

    if args.index not in OBSERVABILITY_INDICES:
        raise InputError(
            f"--index: expected one of {', '.join(OBSERVABILITY_INDICES)}, got {args.index!r}"
        )

    check_option(args, "count", "n", "candidates")
    check_option(args, "positive", "translation", "rotation")
    check_option(args, "condition", "condition")
    check_option(args, "finite", "center")
    check_parametrisation_option(args)
    size = pose_size(args.parametrisation)
    if args.center is not None and len(args.center) != size:
        raise InputError(
            f"--center: a {args.parametrisation!r} pose has {size} coordinates, got "
            f"{len(args.center)}"
        )
    check_output("-o/--output", args.output, input_files(args))
    platform = read_inputs(load_platform, args.platform)
    center, rotation = args.center, args.rotation
    if args.degrees and center is not None and args.parametrisation != "quaternion":
        center = [*center[:3], *np.deg2rad(center[3:])]
    if args.degrees and rotation is not None:
        rotation = float(np.deg2rad(rotation))
    options = {} if rotation is None else {"rotation": rotation}
    try:
        plan = plan_calibration(
            platform,
            args.n,
            index=args.index,
            center=None if center is None else np.asarray(center, float),
            translation=args.translation,
            num_candidates=args.candidates,
            key=jax.random.key(args.seed),
            positions_only=args.positions_only,
            instrument=args.instrument,
            target_platform=args.target,
            parametrisation=args.parametrisation,
            condition_limit=args.condition,
            **options,
        )
    except ValueError as err:
        raise InputError(str(err)) from None
    out = write_poses_csv(args.output, plan.poses, args.parametrisation)
    print(plan.summary)
    print(f"Poses: {out} (measure each, then add the measured pose and q1 .. q6)")
    return 0


def _tolerance_command(args) -> int:
    from .. import (
        default_tolerance_grid,
        load_platform,
        plotting,
        tolerance_map,
        write_tolerance_csv,
    )

    check_option(args, "non-negative", "anchor_tol", "leg_tol")
    grid_given = [args.x, args.y, args.z, args.position, args.tilt, args.orientation]
    if all(v is None for v in grid_given):  # the default grid, from the platform
        platform = read_inputs(load_platform, args.platform)
        try:
            x, y, args.z = default_tolerance_grid(platform, args.parametrisation)
            args.x, args.y = list(x), list(y)  # as argparse gives them
        except ValueError as err:
            raise InputError(f"{args.platform}: {err}; or give --x --y --z") from None
        print(
            f"gsp-jax: grid: level, at the mid-stroke height z = {args.z:.4g} m, x and y "
            f"within ±{args.x[1]:.3g} m (give --x --y --z for another)",
            file=sys.stderr,
        )
    check_workspace_options(args)
    inputs = input_files(args)
    check_output("-o/--output", args.output, inputs)
    if args.plot is not None:
        check_output(
            "--plot", args.plot, [*inputs, ("the -o/--output file", args.output)], plot=True
        )
    machine, model = load_command_machine(args, uses=("legs",))
    grid, axes = _map_grid(args)
    options = {} if args.condition is None else {"threshold": args.condition}
    result = tolerance_map(
        machine.platform,
        grid,
        anchor_tol=args.anchor_tol,
        leg_tol=args.leg_tol,
        parametrisation=args.parametrisation,
        legs=machine.legs,
        **options,
    )
    out = write_tolerance_csv(args.output, grid, result, args.parametrisation)
    print(model)
    print(
        f"Tolerances: anchors ±{args.anchor_tol * 1e3:g} mm per coordinate, encoders "
        f"±{args.leg_tol * 1e6:g} µm (each uniform within its band for the RMS)"
    )
    print(result.summary)
    print(f"Map: {out}")
    if args.plot:
        fig = plotting.plot_workspace(
            axes[0],
            axes[1],
            result.worst_position_error * 1e6,
            xlabel=axes[2],
            ylabel=axes[3],
            label="worst-case position error [µm]",
            log=False,
            mask=result.near_singular | ~result.within_stroke,
            title=f"worst-case position error\n{map_fixed(args)}\n"
            "(blank: outside the stroke or near-singular)",
        )
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0


def _optimise_command(args) -> int:
    import dataclasses

    import jax.numpy as jnp

    from .. import (
        NEAR_SINGULAR_CONDITION,
        PAPER_EXTERNAL_WRENCH,
        Machine,
        Optimiser,
        characteristic_length,
        default_objective,
        design_problem,
        fit_spline,
        format_design_comparison,
        initial_layout,
        optimise_design,
        paper_platform,
        paper_track,
        plotting,
        read_trajectory,
        write_platform_json,
    )
    from ..design._bounds import describe_bounds, describe_build_limits
    from ..design._report import choose_design, format_terms
    from ..sweeps._trajectory_forces import printed_noise
    from ..trajectories._smoothing import spline_poses

    check_option(args, "count", "steps", "starts", "samples", "check_samples")
    check_option(args, "positive", "learning_rate")
    check_option(args, "non-negative", "force_weight", "min_spacing", "stroke_margin")
    check_option(args, "non-negative", "height_tolerance", "base_radius", "platform_radius")
    check_option(args, "finite", "gravity", "wrench")
    check_workspace_goal_options(args)
    files = OPTIMISE_FILES if not args.no_plot else OPTIMISE_FILES[:1]
    check_out_folder("--out", args.out, files, input_files(args))
    if args.platform is None:
        machine, model = Machine(paper_platform()), "Model: massless, frictionless legs"
    else:
        machine, model = load_command_machine(args, uses=("legs", "friction"))
    platform = machine.platform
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
    if args.trajectory is None:
        track, name, parametrisation = paper_track(), "the paper's track", "zxz"
    else:
        log = read_inputs(read_trajectory, args.trajectory, degrees=args.degrees)
        parametrisation, name = log.parametrisation, Path(args.trajectory).name
        # The poses' spline, in the log's own coordinates (smoothed if asked, angles
        # unwrapped, a quaternion's sign flips joined); logged rate columns are not used.
        # The peak-force term sees the spline's accelerations: say when they are noise.
        poses = read_inputs(spline_poses, log.times, log.poses, args.smooth, parametrisation)
        noise = printed_noise(log.times, log.poses, parametrisation, args.smooth, args.degrees)
        if noise.noisy:
            print(f"gsp-jax: warning: {noise.message}", file=sys.stderr)
        track = fit_spline(log.times, poses, boundary="natural")
    if args.wrench is not None:
        wrench = np.asarray(args.wrench, float)
    else:
        wrench = PAPER_EXTERNAL_WRENCH if args.trajectory is None else np.zeros(6)
    intervals = len(track.knots) - 1
    # The objective's states: --samples per interval, or about OBJECTIVE_STATES placed by
    # the trajectory's content (as many for a 10,000-row log as for a 1,000-row one), never
    # more than MAX_SAMPLES per interval (the paper's 5-interval track: 200).
    states = None if args.samples is not None else min(OBJECTIVE_STATES, MAX_SAMPLES * intervals)
    check_samples = samples_per_interval(
        args.check_samples, intervals, CHECK_STATES, MAX_CHECK_SAMPLES
    )
    workspace = workspace_goal_poses(args, parametrisation)
    if workspace is not None:
        objective = dataclasses.replace(
            objective,
            workspace_weight=1.0 if args.workspace_weight is None else args.workspace_weight,
            workspace_condition=args.workspace_condition or NEAR_SINGULAR_CONDITION,
        )
    problem = design_problem(
        platform,
        track,
        samples_per_interval=args.samples,
        states=states,
        external_wrench=wrench,
        gravity=args.gravity,
        legs=machine.legs,
        friction=machine.friction,
        workspace=workspace,
        parametrisation=parametrisation,
    )
    layout = initial_layout(args.layout, platform, problem.home_z)
    num_params = sum(int(jnp.size(x)) for x in layout)
    print(
        f"gsp-jax optimise: {args.layout} layout ({num_params} parameters) on {name}, "
        f"{args.steps} steps, {args.starts} start(s), {len(problem.rho)} states"
        + (" placed by content" if states is not None else f" ({args.samples} per interval)")
        + ("" if args.trajectory is None else f", orientation as {parametrisation!r}"),
        file=sys.stderr,
    )
    length = float(characteristic_length(platform))
    print(
        f"  objective: condition number, peak |Q| (weight {args.force_weight:g}); forces "
        f"with the {model[len('Model: ') :]}",
        file=sys.stderr,
    )
    print(
        f"  bounds from the start (L = {length:.4g} m; steps {args.learning_rate:g} L):\n"
        + describe_bounds(objective)
        + "\n  buildability, from the platform file:\n"
        + describe_build_limits(platform, objective),
        file=sys.stderr,
    )
    if workspace is not None:
        print(
            f"  workspace goal: {len(workspace)} poses of --workspace-box, good where reachable "
            f"with every constraint met and the condition number <= "
            f"{objective.workspace_condition:g}; weight {objective.workspace_weight:g}",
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
        length_scale=length,
    )
    choice = choose_design(
        result,
        problem,
        objective,
        track,
        samples_per_interval=check_samples,
        external_wrench=wrench,
        gravity=args.gravity,
        legs=machine.legs,
        friction=machine.friction,
        parametrisation=parametrisation,
    )
    summaries, checks, improved, why = (
        choice.summaries,
        choice.checks,
        choice.improved,
        choice.verdict,
    )
    terms, constraints = choice.terms, choice.constraints
    out = Path(args.out)
    platform_file = plot_path = history_path = None
    if improved:
        # The design with the file's sections (legs, friction, drive) kept as they were.
        # The calibration's record (its anchors' deviations) is of the old anchors: dropped;
        # the leg offsets stay with the platform, as the stroke was judged with them.
        design = machine._replace(platform=choice.platform, calibration=None)
        platform_file = str(write_platform_json(out / "optimised_platform.json", design))
    if improved and not args.no_plot:
        fig = plotting.plot_design_comparison(
            checks["before"].times,
            checks["before"].analysis,
            checks["after"].analysis,
            labels=("start", "optimised"),
            title=f"{args.layout} layout on {name}: before and after optimisation",
        )
        plot_path = str(plotting.save(fig, out / "optimise.png"))
    if improved and not args.no_plot:  # a failed run writes nothing, as every command
        fig = plotting.plot_design_history(
            result.history,
            chosen_start=choice.start,
            title=f"{args.layout} layout on {name}: the optimiser's {args.starts} start(s)",
        )
        history_path = str(plotting.save(fig, out / "optimise_history.png"))
    data = {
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
        "improved": improved,
        "verdict": why,
        **summaries,
        "terms": terms,
        "constraints": constraints,
        "optimiser_reported": {
            "max_condition_number": terms["worst_condition"]["final"],
            "peak_force": terms["peak_force"]["final"],
            "objective_start": terms["objective"]["start"],
            "objective_final": terms["objective"]["final"],
        },
        "platform_file": platform_file,
        "plot": plot_path,
        "history_plot": history_path,
    }
    if args.json:
        json.dump(data, sys.stdout, indent=2)
        print()
    else:
        print(format_design_comparison(summaries, name, check_samples))
        print(format_terms(terms, constraints))
        if platform_file:
            print(f"Optimised platform: {platform_file}")
        if plot_path:
            print(f"Plot: {plot_path}")
        if history_path:
            print(f"Optimiser history: {history_path}")
    if workspace is not None:
        good = [summaries[k]["workspace_good_fraction"] for k in ("before", "after")]
        if good[1] < good[0]:
            print(
                f"gsp-jax optimise: note: the good workspace shrank, {good[0]:.1%} -> "
                f"{good[1]:.1%}, traded for the other terms: raise --workspace-weight (now "
                f"{objective.workspace_weight:g}) to favour it",
                file=sys.stderr,
            )
    if not improved:
        print(f"gsp-jax optimise: no better design: {why}; nothing written", file=sys.stderr)
        return 1
    return 0


def _add_grid_options(parser, points: int) -> None:
    """The options of a map's grid: a position map (``--x --y --z``, ``--orientation``) or
    an orientation map (``--position --tilt``)."""
    for axis in "xy":
        parser.add_argument(
            f"--{axis}",
            type=float,
            nargs=2,
            metavar=("MIN", "MAX"),
            help=f"range of P's {axis} on a position map, m, world frame",
        )
    parser.add_argument("--z", type=float, help="height of the position grid, m")
    parser.add_argument(
        "--orientation",
        type=float,
        nargs="+",
        metavar="C",
        help="orientation of a position map in --parametrisation: PSI THETA PHI for zxz, "
        "ROLL PITCH YAW for xyz, QW QX QY QZ, ...; rad, or degrees with --degrees "
        "(default: level)",
    )
    parser.add_argument(
        "--parametrisation",
        default="zxz",
        help="of --orientation and of the poses in the output CSV: zxz (the paper's, the "
        "default), xyz, zyx, quaternion or rotvec",
    )
    parser.add_argument(
        "--position",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="P of an orientation map, m, world frame",
    )
    parser.add_argument(
        "--tilt",
        type=float,
        help="max tilt of an orientation map at --position, rad (degrees with --degrees)",
    )
    parser.add_argument("--degrees", action="store_true", help="angles given in degrees")
    parser.add_argument("--n", type=int, default=points, help="grid points per axis (>= 2)")


def _add_target_option(parser) -> None:
    """``--target``, the measured point on the plate, shared by ``calibrate`` and
    ``plan-calibration``."""
    parser.add_argument(
        "--target",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="positions only: the measured target on the plate, platform frame, m "
        "(default 0 0 0, the plate centre)",
    )


def _add_load_options(parser, wrench_help: str) -> None:
    """``--gravity`` and ``--wrench``, shared by the commands that solve for forces."""
    from .. import STANDARD_GRAVITY

    parser.add_argument(
        "--gravity",
        type=float,
        default=STANDARD_GRAVITY,
        help="gravitational acceleration along -z of the world frame, m/s^2 (0: off)",
    )
    parser.add_argument(
        "--wrench",
        type=float,
        nargs=6,
        metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"),
        help=wrench_help if "default" in wrench_help else f"{wrench_help} (default: none)",
    )


class _HelpFormatter(argparse.HelpFormatter):
    """argparse's help with each option's default appended where it has one worth saying (not
    ``None``, not a flag's ``False``) and its help does not already give it."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        unset = default is None or default is False or default is argparse.SUPPRESS
        if action.option_strings and "default" not in text and not unset:
            shown = " ".join(map(str, default)) if isinstance(default, list) else default
            text += f" (default: {shown})"
        return text


class _TopHelpFormatter(argparse.RawDescriptionHelpFormatter, _HelpFormatter):
    """The top-level help: its description and examples keep their line breaks."""


DESCRIPTION = """\
Actuator forces, singularity maps, design optimisation, calibration and tolerance analysis
of a Gough-Stewart platform (hexapod), on JAX. SI units throughout (m, rad, N, s) unless an
option says otherwise; angles in degrees only with --degrees. Run 'gsp-jax COMMAND --help'
for a command's options.

Exit status: 0 success, 1 failure, 2 bad usage or input (nothing written), 130 interrupted,
143 terminated.
"""

EPILOG = """\
examples:
  gsp-jax paper                                   the paper's example (section 7)
  gsp-jax forces log.csv --platform hexapod.toml -o forces.csv --plot forces.png
  gsp-jax workspace --platform hexapod.toml -o map.csv --x -0.1 0.1 --y -0.1 0.1 --z 0.2
  gsp-jax optimise --platform hexapod.toml --trajectory log.csv --layout symmetric
"""


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser (also the source of the documentation's CLI reference)."""
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="gsp-jax", description=DESCRIPTION, epilog=EPILOG, formatter_class=_TopHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument(
        "--cache-dir",
        metavar="DIR",
        help="folder of the persistent compilation cache, from which every run after the "
        "first reads its compiled programs back instead of compiling them (default: "
        f"${CACHE_ENV} if set, else {default_cache_dir()})",
    )
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help=f"compile without the persistent cache (as does an empty ${CACHE_ENV})",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    class commands:  # every command with the formatter, and its summary as its description
        @staticmethod
        def add_parser(name, **kwargs):
            kwargs.setdefault("description", kwargs.get("help"))
            return subparsers.add_parser(name, formatter_class=_HelpFormatter, **kwargs)

    paper = commands.add_parser("paper", help="reproduce the paper's example (§7)")
    paper.add_argument("--json", action="store_true", help="print the results as JSON")
    paper.add_argument("--out", default="gsp-jax-out", help="folder for the plot (paper_track.png)")
    paper.add_argument("--no-plot", action="store_true", help="skip the PNG")
    paper.add_argument(
        "--legs", metavar="FILE", help="legs for the Table 3 re-run with legs (JSON/TOML object)"
    )
    paper.set_defaults(run=_paper_command)

    forces = commands.add_parser("forces", help="actuator forces along a trajectory CSV")
    forces.add_argument(
        "trajectory",
        help="CSV with header t,x,y,z and the orientation as psi,theta,phi (Z-X-Z), "
        "roll,pitch,yaw (about fixed X,Y,Z), qw,qx,qy,qz or rx,ry,rz (rotation vector); "
        "optional rates: x_dot..<c>_dot, x_ddot..<c>_ddot, each group all or none",
    )
    forces.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    forces.add_argument(
        "-o",
        "--output",
        required=True,
        help="output CSV: t, Q1..Q6, condition_number, near_singular, within_stroke, joints_ok, "
        "legs_clear, max_base_joint_angle, max_platform_joint_angle, leg_clearance (and with a "
        "drive tau1..6, omega1..6, I1..6)",
    )
    forces.add_argument(
        "--plot", help="image of forces and condition number (.png, .pdf, .svg, ...)"
    )
    forces.add_argument("--degrees", action="store_true", help="angles in the CSV are degrees")
    _add_load_options(forces, "external wrench at P, world frame: force N, moment N m")
    add_section_options(forces)
    forces.add_argument(
        "--dense",
        type=int,
        default=20,
        help="samples per interval for the singularity check between rows (>= 1)",
    )
    forces.add_argument(
        "--smooth",
        type=float,
        metavar="HZ",
        help="zero-phase low-pass of the poses at HZ before the derivatives (Butterworth, "
        "sosfiltfilt): for logged data printed to a few decimals",
    )
    forces.set_defaults(run=_forces_command)

    workspace = commands.add_parser("workspace", help="condition number and forces over a grid")
    workspace.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    workspace.add_argument("-o", "--output", required=True, help="output CSV")
    workspace.add_argument("--plot", help="heat map image (.png, .pdf, .svg, ...)")
    _add_grid_options(workspace, 81)
    workspace.add_argument(
        "--condition",
        type=float,
        help="a good pose is reachable with its homogenised condition number at most this "
        "(default 1000, the near-singular threshold); the summary gives the good fraction",
    )
    add_section_options(workspace, ("legs",))
    workspace.set_defaults(run=_workspace_command)

    calibration = commands.add_parser(
        "calibrate",
        help="identify the as-built anchors and leg offsets from measured poses",
        description="Levenberg-Marquardt on the inverse-kinematic residual (full poses) or the "
        "forward-kinematic one (positions only); writes a platform file with the identified "
        "anchors and a 'calibration' section (leg_offsets and the standard deviations), "
        "which 'forces', 'workspace' and the library honour: the stroke limits then bound the "
        "readings.",
    )
    calibration.add_argument(
        "measurements",
        help="CSV with header x,y,z (m), optionally the orientation (psi,theta,phi | "
        "roll,pitch,yaw | qw,qx,qy,qz | rx,ry,rz; none: positions only) and q1..q6, the leg "
        "readings (m); the pose as measured in the base frame (or the instrument's)",
    )
    calibration.add_argument("--platform", required=True, help="the nominal platform file")
    calibration.add_argument(
        "-o", "--output", required=True, help="the calibrated platform file (.json)"
    )
    calibration.add_argument("--json", action="store_true", help="print the results as JSON")
    calibration.add_argument("--degrees", action="store_true", help="angles in degrees")
    calibration.add_argument(
        "--instrument",
        action="store_true",
        help="also identify the instrument's frame relative to the base (6 parameters; the "
        "base anchors' net shift and turn are then fixed at the nominal)",
    )
    calibration.add_argument(
        "--instrument-guess",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
        help="the instrument's frame in the base frame: translation (m) and rotation vector "
        "(rad, or degrees with --degrees); the start of --instrument, else its known value",
    )
    _add_target_option(calibration)
    for name, what in [
        ("reading", "each leg reading, m"),
        ("position", "each measured position coordinate, m"),
        ("orientation", "each measured angle, rad (degrees with --degrees)"),
    ]:
        calibration.add_argument(
            f"--{name}-std",
            type=float,
            help=f"measurement noise (standard deviation) of {what}: given, each pose's "
            "residuals are weighted by their covariance (pose noise moves a pose's six "
            "together), for better estimates and honest standard deviations",
        )
    calibration.add_argument(
        "--max-std",
        type=float,
        help="largest standard deviation of an identified combination, m (default 1%% of "
        "the platform's anchor radius): weaker ones are held at the nominal and reported",
    )
    calibration.add_argument(
        "--accept-unidentifiable",
        action="store_true",
        help="write the result even where the poses leave parameter combinations unseen "
        "(held at the nominal); without it such a set is refused",
    )
    calibration.set_defaults(run=_calibrate_command)

    plan = commands.add_parser(
        "plan-calibration",
        help="choose the poses to measure for a calibration (observability index)",
    )
    plan.add_argument("--platform", required=True, help="the nominal platform file")
    plan.add_argument("--n", type=int, default=30, help="how many poses")
    plan.add_argument("-o", "--output", required=True, help="output CSV of the poses")
    plan.add_argument(
        "--index",
        default="noise_amplification",
        help="the observability index maximised: determinant (O1), inverse_condition (O2), "
        "min_singular_value (O3), noise_amplification (O4, the default) or inverse_sum (O5)",
    )
    plan.add_argument(
        "--center",
        type=float,
        nargs="+",
        metavar="C",
        help="centre pose of the candidates in --parametrisation, m and rad (degrees with "
        "--degrees) (default: level, "
        "mid-stroke, above the base centre)",
    )
    plan.add_argument(
        "--translation",
        type=float,
        help="half-width of the candidates' box in x, y, z, m (default half the platform's "
        "anchor radius)",
    )
    plan.add_argument(
        "--rotation", type=float, help="half-width in each angle, rad (default 20 degrees)"
    )
    plan.add_argument("--candidates", type=int, default=2000, help="candidates drawn")
    plan.add_argument("--seed", type=int, default=0, help="seed of the candidates")
    plan.add_argument(
        "--positions-only",
        action="store_true",
        help="the instrument measures positions of the target only",
    )
    plan.add_argument("--instrument", action="store_true", help="plan for --instrument too")
    _add_target_option(plan)
    plan.add_argument("--parametrisation", default="zxz", help="of --center and the CSV")
    plan.add_argument(
        "--degrees",
        action="store_true",
        help="--center's angles and --rotation in degrees (the CSV stays in radians)",
    )
    plan.add_argument(
        "--condition",
        type=float,
        default=1000.0,
        help="largest condition number of a candidate",
    )
    plan.set_defaults(run=_plan_calibration_command)

    tolerance = commands.add_parser(
        "tolerance",
        help="worst-case and RMS pose error over a grid, given anchor and encoder tolerances",
        description="First-order worst-case and RMS pose error, and the worst change of the "
        "forces at rest, over a grid of commanded poses, given tolerances on the anchors and "
        "the encoder offsets. Without --x/--y/--z or --position/--tilt the grid is level, at "
        "mid-stroke, with x and y within half the platform's anchor radius (said on stderr).",
    )
    tolerance.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    tolerance.add_argument(
        "--anchor-tol",
        type=float,
        required=True,
        help="half-width of every anchor coordinate's tolerance, m (e.g. 5e-5 for ±0.05 mm)",
    )
    tolerance.add_argument(
        "--leg-tol",
        type=float,
        required=True,
        help="half-width of every encoder offset's tolerance, m (e.g. 1e-6 for ±1 µm)",
    )
    tolerance.add_argument(
        "-o",
        "--output",
        required=True,
        help="output CSV: the pose, worst_x..worst_rz, worst_position_error, "
        "rms_position_error, worst_rotation_error, rms_rotation_error (m, rad), "
        "worst_force_change (N), condition_number, near_singular, within_stroke",
    )
    tolerance.add_argument("--plot", help="heat map of the worst-case position error")
    _add_grid_options(tolerance, 21)  # without any: level, mid-stroke, ±half the anchor radius
    tolerance.add_argument(
        "--condition",
        type=float,
        help="poses above this condition number are flagged near-singular and left out of "
        "the summary (default 1000)",
    )
    add_section_options(tolerance, ("legs",))
    tolerance.set_defaults(run=_tolerance_command)

    optimise = commands.add_parser(
        "optimise", help="move the anchors away from singularity along a trajectory (optax)"
    )
    optimise.add_argument(
        "--layout",
        default="free",
        choices=["free", "symmetric", "semi-regular", "cubic"],
        help="what moves: free (all 36 anchor coordinates), symmetric (two legs' anchors, "
        "repeated at 120 degrees), semi-regular (anchor pairs on two circles) or cubic",
    )
    optimise.add_argument("--platform", help="platform file (default: the paper's platform)")
    add_section_options(optimise, ("legs", "friction"))
    optimise.add_argument(
        "--trajectory",
        help="trajectory CSV, any orientation columns 'forces' reads (default: the paper's track)",
    )
    optimise.add_argument(
        "--degrees",
        action="store_true",
        help="angles in the CSV and --workspace-tilt are degrees",
    )
    optimise.add_argument(
        "--smooth",
        type=float,
        metavar="HZ",
        help="zero-phase low-pass of the CSV's poses at HZ before the spline (as for 'forces')",
    )
    optimise.add_argument("--steps", type=int, default=300, help="optimiser (Adam) steps")
    optimise.add_argument(
        "--starts",
        type=int,
        default=4,
        help="layouts optimised side by side: the start and perturbations of it",
    )
    optimise.add_argument("--seed", type=int, default=0, help="seeds the extra starts")
    optimise.add_argument(
        "--learning-rate",
        type=float,
        default=0.0125,
        help="first step, as a fraction of the start's characteristic length L (RMS radius "
        "of its platform anchors) for lengths, rad for angles (default: 0.0125)",
    )
    optimise.add_argument(
        "--samples",
        type=int,
        help=f"samples per knot interval in the objective (default: {OBJECTIVE_STATES} states "
        f"placed by the trajectory's content, half evenly in time and half where it bends, "
        f"at most {MAX_SAMPLES} per interval on average)",
    )
    optimise.add_argument(
        "--check-samples",
        type=int,
        help="samples per knot interval of the independent check before and after (default: "
        f"about {CHECK_STATES} states in all, at least 1 and at most {MAX_CHECK_SAMPLES})",
    )
    optimise.add_argument(
        "--force-weight",
        type=float,
        default=0.1,
        help="weight of the peak-force term (a smooth max of log |Q_i|, Q in N)",
    )
    optimise.add_argument(
        "--min-spacing",
        type=float,
        help="least distance between two anchors of one body, m (default: half the start's)",
    )
    optimise.add_argument(
        "--stroke-margin",
        type=float,
        help="least distance of a leg reading from its stroke limits, m (default: 1%% of the "
        "start's least stroke)",
    )
    optimise.add_argument(
        "--height-tolerance",
        type=float,
        help="anchors stay within this of their start's z range, m (default: 5%% of L)",
    )
    for body in ("base", "platform"):
        optimise.add_argument(
            f"--{body}-radius",
            type=float,
            nargs=2,
            metavar=("MIN", "MAX"),
            help=f"bounds on each {body} anchor's distance from its body's z axis, m (default: "
            "set from the start's anchors and printed on stderr)",
        )
    workspace_goal = optimise.add_argument_group(
        "workspace goal",
        "enlarge the part of a box of poses that the design reaches with every constraint met "
        "and a condition number within a bound (the trajectory must stay inside every bound)",
    )
    workspace_goal.add_argument(
        "--workspace-box",
        type=float,
        nargs=6,
        metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
        help="positions of P, m, world frame (MIN = MAX: one value on that axis)",
    )
    workspace_goal.add_argument(
        "--workspace-tilt",
        type=float,
        help="each position also tilted by this towards 6 azimuths, rad (deg with --degrees); "
        "default 0: level only",
    )
    workspace_goal.add_argument(
        "--workspace-n",
        type=int,
        help=f"positions per axis of the box (default {WORKSPACE_BOX_POINTS})",
    )
    workspace_goal.add_argument(
        "--workspace-weight",
        type=float,
        help="weight of -log(good fraction) in the objective (default 1: doubling the good "
        "part is worth halving the worst condition number)",
    )
    workspace_goal.add_argument(
        "--workspace-condition",
        type=float,
        help="a good pose's homogenised condition number is at most this (default 1000, the "
        "near-singular threshold)",
    )
    _add_load_options(
        optimise,
        "external wrench at P, world frame: force N, moment N m (default: the paper's on its "
        "track, else 0)",
    )
    optimise.add_argument("--json", action="store_true", help="print the results as JSON")
    optimise.add_argument("--out", default="gsp-jax-out", help="folder for the plot and platform")
    optimise.add_argument("--no-plot", action="store_true", help="skip the PNG")
    optimise.set_defaults(run=_optimise_command)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)

    previous = on_sigterm(terminate)
    try:
        import jax

        jax.config.update("jax_enable_x64", True)  # near-singular poses need float64
        use_compile_cache(cache_dir(args.cache_dir, args.no_cache))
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
    except KeyboardInterrupt:
        print("gsp-jax: interrupted", file=sys.stderr)
        return 130  # 128 + SIGINT, as a shell reports it
    except Terminated:
        print("gsp-jax: terminated", file=sys.stderr)
        return 143  # 128 + SIGTERM
    finally:
        on_sigterm(previous)


if __name__ == "__main__":
    sys.exit(main())
