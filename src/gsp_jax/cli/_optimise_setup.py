"""The inputs of ``gsp-jax optimise``, one function each: the option checks, the machine (the
paper's platform by default), the default objective, the trajectory read and smoothed into a
spline (the paper's track by default), the default wrench, the workspace goal's terms, and
the run's description on stderr; each raises ``InputError`` on bad input and writes nothing.
"""

import sys
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ._inputs import (
    as_input_error,
    check_budget,
    check_option,
    check_out_folder,
    check_workspace_goal_options,
    input_files,
    load_command_machine,
    log_in_metres,
    read_inputs,
)

if TYPE_CHECKING:
    from ..trajectories._splines import Spline

#: The files ``optimise`` writes into ``--out`` (the platform alone with ``--no-plot``).
OPTIMISE_FILES = ("optimised_platform.json", "optimise.png", "optimise_history.png")


class Track(NamedTuple):
    """The trajectory optimised along: its spline, its name in messages, and the
    parametrisation of its orientation coordinates."""

    spline: "Spline"
    name: str
    parametrisation: str


def check_options(args) -> None:
    """Every option of ``optimise`` and the ``--out`` folder's files, before any work."""
    check_option(args, "count", "steps", "starts", "samples", "check_samples")
    check_budget("--steps", args.steps, args.steps, 100_000, "optimiser steps")
    check_budget("--starts", args.starts, args.starts, 64, "layouts optimised side by side")
    for name, most in (("samples", 1_000), ("check_samples", 10_000)):
        value = getattr(args, name)
        if value is not None:
            option = "--" + name.replace("_", "-")
            check_budget(option, value, value, most, "samples per knot interval")
    if args.workspace_n is not None:
        n = args.workspace_n
        check_budget("--workspace-n", n, n**3, 125_000, "positions of the workspace box")
    check_option(args, "positive", "learning_rate")
    check_option(args, "non-negative", "force_weight", "min_spacing", "stroke_margin")
    check_option(args, "non-negative", "height_tolerance", "base_radius", "platform_radius")
    check_option(args, "finite", "gravity", "wrench")
    check_workspace_goal_options(args)
    files = OPTIMISE_FILES if not args.no_plot else OPTIMISE_FILES[:1]
    check_out_folder("--out", args.out, files, input_files(args))


def start_machine(args):
    """The machine to start from and its model's description: the platform file with its legs
    and friction, else the paper's platform with massless, frictionless legs."""
    from .. import Machine, paper_platform

    if args.platform is None:
        return Machine(paper_platform()), "Model: massless, frictionless legs"
    return load_command_machine(args, uses=("legs", "friction"))


def start_objective(args, platform):
    """The default objective from the start's anchors and the weight and bound options; its
    complaints as bad input."""
    from .. import default_objective

    try:
        return default_objective(
            platform,
            peak_force_weight=args.force_weight,
            stroke_margin=args.stroke_margin,
            min_spacing=args.min_spacing,
            height_tolerance=args.height_tolerance,
            base_radius=args.base_radius,
            platform_radius=args.platform_radius,
        )
    except ValueError as err:
        raise as_input_error(err, args) from None


def read_log(args, platform):
    """``--trajectory``'s log, positions in metres (judged against the start ``platform``'s size,
    or converted with ``--units mm``), or None for the paper's track: read and judged before any
    work, as the options are."""
    from .. import read_trajectory

    if args.trajectory is None:
        return None
    log = read_inputs(
        read_trajectory,
        args.trajectory,
        degrees=args.degrees,
        quaternion_order=args.quaternion_order,
    )
    return log_in_metres(args, platform, log)


def read_track(args, log) -> Track:
    """The trajectory's spline: the paper's track (``log`` None), or the log's poses in its own
    coordinates (low-passed with ``--smooth``), a warning on stderr where printed decimals make
    its accelerations noise."""
    from .. import fit_spline, paper_track
    from ..sweeps._trajectory_forces import printed_noise
    from ..trajectories._smoothing import spline_poses

    if log is None:
        return Track(paper_track(), "the paper's track", "zxz")
    parametrisation, name = log.parametrisation, Path(args.trajectory).name
    # The poses' spline, in the log's own coordinates (smoothed if asked, angles
    # unwrapped, a quaternion's sign flips joined); logged rate columns are not used.
    # The peak-force term sees the spline's accelerations: say when they are noise.
    poses = read_inputs(spline_poses, log.times, log.poses, args.smooth, parametrisation)
    noise = printed_noise(log.times, log.poses, parametrisation, args.smooth, args.degrees)
    if noise.noisy:
        print(f"gsp-jax: warning: {noise.message}", file=sys.stderr)
    return Track(fit_spline(log.times, poses, boundary="natural"), name, parametrisation)


def default_wrench(args):
    """``--wrench``, else the paper's wrench on the paper's track, else none (zeros)."""
    from .. import PAPER_EXTERNAL_WRENCH

    if args.wrench is not None:
        return np.asarray(args.wrench, float)
    return PAPER_EXTERNAL_WRENCH if args.trajectory is None else np.zeros(6)


def with_workspace_goal(objective, args, workspace):
    """The objective with the workspace goal's weight and condition bound (defaults 1 and the
    near-singular threshold), or as it is without a goal."""
    import dataclasses

    from .. import NEAR_SINGULAR_CONDITION

    if workspace is None:
        return objective
    return dataclasses.replace(
        objective,
        workspace_weight=1.0 if args.workspace_weight is None else args.workspace_weight,
        workspace_condition=args.workspace_condition or NEAR_SINGULAR_CONDITION,
    )


def print_plan(args, layout, track: Track, problem, states) -> None:
    """The run's first line on stderr: the layout, its parameters, the trajectory, the steps,
    starts and states."""
    import jax.numpy as jnp

    num_params = sum(int(jnp.size(x)) for x in layout)
    print(
        f"gsp-jax optimise: {args.layout} layout ({num_params} parameters) on {track.name}, "
        f"{args.steps} steps, {args.starts} start(s), {len(problem.rho)} states"
        + (" placed by content" if states is not None else f" ({args.samples} per interval)")
        + ("" if args.trajectory is None else f", orientation as {track.parametrisation!r}"),
        file=sys.stderr,
    )


def print_objective(args, model: str, length: float, objective, platform, workspace) -> None:
    """The objective's terms, its bounds and buildability limits, and the workspace goal, on
    stderr."""
    from ..design._bounds import describe_bounds, describe_build_limits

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
