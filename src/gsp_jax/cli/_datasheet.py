"""``gsp-jax datasheet``: what the machine can do, from its geometry — travel per axis from
home with the check binding each end, the largest tilt in every direction and the
translational workspace's volume — and from its actuators' ratings (load, stiffness,
resolution, speed), printed, and with ``--json``/``--plot`` written; `add_parser`
adds the command, `run` executes it."""

import json
from pathlib import Path

from ._inputs import (
    InputError,
    check_option,
    check_output,
    check_pose_options,
    input_files,
    load_command_machine,
    read_inputs,
)
from ._options import add_command, add_margin_option, add_pose_option


def add_parser(subparsers) -> None:
    """The ``datasheet`` command and its options."""
    sheet = add_command(
        subparsers,
        "datasheet",
        help="travel, tilt and workspace volume from the geometry (the machine's datasheet)",
        description="From the home pose (every actuator mid-range, by forward kinematics, or "
        "--home), the travel along x, y, z (world frame) and about the world X, Y, Z axes "
        "through the pivot (roll, pitch, yaw), each alone, with the check that binds each end "
        "(stroke or crank limits, a rod's reach, joints, clearance, singularity); the largest "
        "tilt in every direction; the translational workspace's volume at home orientation. "
        "Where the platform file rates its actuators (force_limit or torque_limit, "
        "speed_limit, leg_stiffness or crank_stiffness, encoder_resolution; or a drive's "
        "peak_torque and max_speed, a servo's stall torque and no-load speed), also the load "
        "capacity at the pivot, the stiffness, resolution and speed per axis.",
    )
    sheet.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    sheet.add_argument(
        "--pivot",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="centre of the rotations, platform frame, m (default: its origin)",
    )
    add_pose_option(
        sheet, "--home", "the home pose, m and rad (Z-X-Z; default: every actuator mid-range)"
    )
    add_margin_option(sheet)
    sheet.add_argument("--json", metavar="OUT.json", help="write the datasheet as JSON")
    sheet.add_argument("--plot", metavar="OUT.png", help="travel bars and the tilt limit")
    sheet.set_defaults(run=run)


def run(args) -> int:
    """The datasheet printed; its JSON and plot written where asked."""
    from .. import datasheet, plotting
    from ..io._atomic import replacing

    check_option(args, "fraction", "margin")
    outputs = [("--json", args.json), ("--plot", args.plot)]
    for option, path in outputs:
        if path is not None:
            check_output(option, path, input_files(args), plot=option == "--plot")
    machine, _ = load_command_machine(args, uses=("legs", "drive", "servo"))
    check_pose_options(args, machine.platform, "home")
    if args.pivot is not None:
        from ..platform._plausible import reach_beyond

        beyond = reach_beyond(machine.platform, args.pivot)
        if beyond is not None:
            raise InputError(f"--pivot: its coordinates {beyond}: are they in mm?")
    sheet = read_inputs(
        datasheet,
        machine.platform,
        home=args.home,
        pivot=args.pivot,
        margin=args.margin,
        ratings=machine.ratings,
        legs=machine.legs,
    )
    print(sheet.summary())
    if args.json:
        with replacing(Path(args.json)) as f:
            f.write(json.dumps(sheet.to_dict(), indent=2))
        print(f"Datasheet: {args.json}")
    if args.plot:
        fig = plotting.plot_datasheet(sheet, title=f"{Path(args.platform).name}: datasheet")
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0
