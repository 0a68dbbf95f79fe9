"""``gsp-jax export``: the platform file's machine as a MuJoCo model (MJCF), assembled at home,
its actuators ``leg1`` … ``leg6`` driven by force (the library's Q as ctrl) or by position;
`add_parser` adds the command, `run` executes it."""

from pathlib import Path

from ._inputs import (
    InputError,
    check_output,
    check_pose_options,
    input_files,
    load_command_machine,
    read_inputs,
)
from ._options import add_command, add_pose_option


def add_parser(subparsers) -> None:
    """The ``export`` command and its options."""
    export = add_command(
        subparsers,
        "export",
        help="the machine as a MuJoCo model (MJCF), its legs' actuators leg1..leg6",
        description="A self-contained MJCF file: base, platform (a free body named platform "
        "with the file's mass, COM and inertia), six legs as the file describes them "
        "(prismatic: cylinder and piston on a universal joint and a slide; rotary: crank on the "
        "servo's hinge and rod on a ball), the loops closed at the platform's anchors, the "
        "stroke or crank limits as the actuated joints' ranges, a friction section's "
        "prismatic friction as damping and friction loss, gravity; keyframes home and each "
        "--pose. Parts without mass in the file are light and gravity-compensated, so the "
        "library's forces for the file hold the model.",
    )
    export.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    export.add_argument("--mjcf", required=True, metavar="OUT.xml", help="the MJCF file written")
    export.add_argument(
        "--actuators",
        choices=("force", "position"),
        default="force",
        help="force: ctrl is the actuator force Q [N] or torque [N m] (default); position: "
        "a servo on the leg length [m] or crank angle [rad] with stiffness --kp",
    )
    export.add_argument("--kp", type=float, help="position servos' stiffness, N/m or N m/rad")
    export.add_argument(
        "--gravity", type=float, default=None, help="m/s^2 along -z (default 9.80665)"
    )
    export.add_argument(
        "--timestep", type=float, default=1e-3, help="MuJoCo's time step, seconds (default 1e-3)"
    )
    add_pose_option(
        export,
        "--home",
        "the pose the model is built at, m and rad (Z-X-Z; default: every actuator mid-range)",
    )
    add_pose_option(
        export,
        "--pose",
        "a keyframe pose1, pose2, ... (repeatable), m and rad (Z-X-Z)",
        repeat=True,
    )
    export.set_defaults(run=run)


def run(args) -> int:
    """The MJCF file written and its contents summarised."""
    from .. import STANDARD_GRAVITY
    from ..mjcf import write_mjcf

    if args.actuators == "position" and args.kp is None:
        raise InputError("--kp: --actuators position needs the servos' stiffness")
    out = check_output("--mjcf", args.mjcf, input_files(args))
    machine, _ = load_command_machine(args, uses=("legs", "friction", "drive", "servo"))
    check_pose_options(args, machine.platform, "home", "pose")
    gravity = STANDARD_GRAVITY if args.gravity is None else args.gravity
    path = read_inputs(
        write_mjcf,
        Path(out),
        machine,
        home=args.home,
        poses=args.pose,
        actuators=args.actuators,
        kp=args.kp,
        gravity=gravity,
        timestep=args.timestep,
    )
    kind = machine.platform.actuation.name
    parts = "legs' masses from the file" if machine.legs is not None else "light legs"
    print(
        f"MJCF: {path} ({kind} legs, {parts}, {args.actuators} actuators leg1..leg6, "
        f"keyframes home{''.join(f', pose{k + 1}' for k in range(len(args.pose or [])))})"
    )
    return 0
