"""``gsp-jax clamp``: a trajectory's poses brought within reach, each to the nearest reachable
pose (the way back from home, then along the edge), written in the input's own pose columns
with ``clamped`` and ``limited_by`` columns; `add_parser` adds the command, `run` executes it."""

import csv
from pathlib import Path

import numpy as np

from ._inputs import (
    InputError,
    check_option,
    check_output,
    input_files,
    load_command_machine,
    log_in_metres,
    read_inputs,
)
from ._options import (
    add_command,
    add_margin_option,
    add_quaternion_order_option,
    add_units_option,
)


def add_parser(subparsers) -> None:
    """The ``clamp`` command and its options."""
    clamp = add_command(
        subparsers,
        "clamp",
        help="bring a trajectory's poses within reach (the nearest reachable pose)",
        description="Each pose of the trajectory the machine cannot reach (stroke or crank "
        "limits, a rod's reach, joint cones, leg clearance, singularity) is replaced by the "
        "nearest reachable pose (in |dp|^2 + l^2 |dphi|^2, l the characteristic length: from "
        "the way back to the home pose, every reading mid-range, along the edge); "
        "reachable poses are kept as they are. The output has the input's t and pose columns "
        "(the same parametrisation, degrees if --degrees, mm if --units mm), then clamped (0/1) "
        "and limited_by (the check that binds: stroke, unreachable, joint, clearance, "
        "singular).",
    )
    clamp.add_argument("trajectory", help="CSV with header t,x,y,z and the orientation columns")
    clamp.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    clamp.add_argument("-o", "--output", required=True, help="output CSV")
    clamp.add_argument("--degrees", action="store_true", help="angles in the CSV are degrees")
    add_quaternion_order_option(clamp)
    add_units_option(clamp, "the log's positions (the output's are in the same unit)")
    add_margin_option(clamp)
    clamp.set_defaults(run=run)


def run(args) -> int:
    """The clamped trajectory written and a one-line summary printed."""
    from .. import nearest_reachable, read_trajectory
    from ..io._atomic import replacing

    check_option(args, "fraction", "margin")
    out = check_output("-o/--output", args.output, input_files(args))
    log = read_inputs(
        read_trajectory,
        args.trajectory,
        degrees=args.degrees,
        quaternion_order=args.quaternion_order,
    )
    machine, _ = load_command_machine(args, uses=())
    given = log.poses  # in the file's length unit
    log = log_in_metres(args, machine.platform, log)
    if log.parametrisation == "quaternion" and args.degrees:
        raise InputError("--degrees: a quaternion has no angles")
    result = read_inputs(
        nearest_reachable,
        machine.platform,
        log.poses,
        args.margin,
        parametrisation=log.parametrisation,
    )
    poses = np.array(result.poses)
    if args.degrees:
        poses[:, 3:] = np.rad2deg(poses[:, 3:])
    status = np.asarray(result.status)
    if args.units == "mm":  # the input's own unit; poses kept as they are, as they were given
        poses[:, :3] *= 1e3
        poses[status == 0, :3] = given[status == 0, :3]
    if np.any(status == 2):
        raise InputError(
            f"{args.platform}: the home pose itself fails the checks: nothing to clamp towards"
        )
    names = result.limited_by_names
    with replacing(Path(out), newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["t", *log.columns, "clamped", "limited_by"])
        for t, pose, s, name in zip(log.times, poses, status, names, strict=True):
            writer.writerow([repr(float(t)), *(repr(float(v)) for v in pose), int(s == 1), name])
    clamped = int(np.sum(status == 1))
    print(
        f"Clamped {clamped} of {len(status)} poses ({clamped / len(status):.1%}) to the nearest "
        f"reachable pose (margin {args.margin:g}); {out}"
    )
    return 0
