"""``gsp-jax calibrate``: the as-built anchors and leg offsets identified from measured poses
(Levenberg-Marquardt), written as a platform file with a ``calibration`` section and its
summary printed (or as JSON); a set of poses that leaves combinations unidentified is refused
unless ``--accept-unidentifiable``; `add_parser` adds the command and its options, `run`
executes it and returns the exit status.
"""

import json
import sys

import numpy as np

from ._inputs import (
    InputError,
    check_option,
    check_output,
    check_radians,
    check_tolerances,
    input_files,
    read_inputs,
)
from ._options import add_command, add_target_option, add_units_option


def add_parser(subparsers) -> None:
    """The ``calibrate`` command and its options."""
    calibration = add_command(
        subparsers,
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
    add_units_option(calibration, "the measurements' positions and (prismatic) leg readings")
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
    add_target_option(calibration)
    add_noise_options(calibration)
    calibration.set_defaults(run=run)


def add_noise_options(calibration) -> None:
    """The measurement noise (``--reading-std`` ...), ``--max-std`` and
    ``--accept-unidentifiable``."""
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


def check_options(args) -> None:
    """The options and the output path, before any work."""
    check_option(args, "finite", "target", "instrument_guess")
    check_option(args, "non-negative", "reading_std", "position_std", "orientation_std")
    check_option(args, "positive", "max_std")
    check_output("-o/--output", args.output, input_files(args))
    if str(args.output).lower().endswith(".toml"):
        raise InputError(
            f"-o/--output: {args.output}: the calibrated platform is written as JSON; name it "
            ".json (a .toml name would hold JSON that no reader takes as TOML)"
        )


def solve(args, machine, data):
    """`calibrate` on the measurements, angles in rad; its complaints as bad input."""
    from .. import calibrate

    guess = None
    if args.instrument_guess is not None:
        guess = np.asarray(args.instrument_guess, float)
        guess[3:] = np.deg2rad(guess[3:]) if args.degrees else guess[3:]
    try:
        return calibrate(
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


def check_result(args, data, result) -> None:
    """An unidentifiable result refused (unless ``--accept-unidentifiable``), with its summary
    on stderr; an unconverged solve and suspect rows warned of."""
    from .. import SUSPECT_SIGMA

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


def run(args) -> int:
    """The calibrated platform file written and the summary printed (or JSON with ``--json``)."""
    from .. import load_machine, read_measurements, write_platform_json

    check_options(args)
    data = read_inputs(read_measurements, args.measurements, degrees=args.degrees)
    machine = read_inputs(load_machine, args.platform)  # its sections go on to the output
    check_tolerances(
        args,
        machine.platform,
        lengths=("position_std",),
        angles=() if args.degrees else ("orientation_std",),
        readings=("reading_std",),
    )
    if args.instrument_guess is not None:  # judged before any work, as the files are
        from ..platform._plausible import reach_beyond

        beyond = reach_beyond(machine.platform, args.instrument_guess[:3])
        if beyond is not None:
            raise InputError(f"--instrument-guess: the translation's coordinates {beyond}: mm?")
        if not args.degrees:
            check_radians(
                "--instrument-guess rotation", float(np.linalg.norm(args.instrument_guess[3:]))
            )
    if args.units == "mm":  # positions and, for prismatic legs, readings: mm to m
        poses = data.poses.copy()
        poses[:, :3] *= 1e-3
        prismatic = machine.platform.actuation.coordinate_unit == "m"
        data = data._replace(poses=poses, readings=data.readings * (1e-3 if prismatic else 1.0))
    result = solve(args, machine, data)
    check_result(args, data, result)
    calibrated = machine._replace(platform=result.platform, calibration=result.section())
    out = write_platform_json(args.output, calibrated)
    if args.json:
        json.dump(result.to_dict() | {"output": str(out)}, sys.stdout, indent=2)
        print()
    else:
        print(result.summary)
        print(f"Calibrated platform: {out}")
    return 0
