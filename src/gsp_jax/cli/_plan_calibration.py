"""``gsp-jax plan-calibration``: the poses to measure for a calibration, chosen from random
candidates around a centre pose by an observability index, written to a CSV with the plan's
summary printed; `add_parser` adds the command and its options, `run` executes it and returns
the exit status.
"""

import numpy as np

from ._inputs import (
    InputError,
    as_input_error,
    check_budget,
    check_option,
    check_output,
    check_parametrisation_option,
    check_radians,
    input_files,
    read_inputs,
)
from ._options import add_command, add_target_option


def add_parser(subparsers) -> None:
    """The ``plan-calibration`` command and its options."""
    plan = add_command(
        subparsers,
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
    add_target_option(plan)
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
    plan.set_defaults(run=run)


def check_options(args) -> None:
    """The options (an index, a ``--center`` of the parametrisation's size, ...) and the output
    path, before any work."""
    from .. import OBSERVABILITY_INDICES, pose_size

    if args.index not in OBSERVABILITY_INDICES:
        raise InputError(
            f"--index: expected one of {', '.join(OBSERVABILITY_INDICES)}, got {args.index!r}"
        )

    check_option(args, "count", "n", "candidates")
    # Each candidate holds its 6x48 Jacobian and 48x48 information matrix.
    check_budget(
        "--candidates", args.candidates, args.candidates, 1e6, "candidates", bytes_each=2.1e4
    )
    if args.n > args.candidates:
        raise InputError(f"--n: {args.n} poses chosen among --candidates {args.candidates}")
    check_option(args, "positive", "translation", "rotation")
    if args.rotation is not None and not args.degrees:
        check_radians("--rotation", args.rotation)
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


def plan(args, platform):
    """`plan_calibration` with ``--center`` and ``--rotation`` in rad; its complaints as bad
    input."""
    import jax

    from .. import plan_calibration
    from ..calibration._plan import check_pose_count

    renamed = {"n_poses": "n", "num_candidates": "candidates"}
    try:  # before the key is made (a compiled program)
        check_pose_count(platform, args.n, args.positions_only, args.instrument, args.target)
    except ValueError as err:
        raise as_input_error(err, args, renamed) from None

    center, rotation = args.center, args.rotation
    if args.degrees and center is not None and args.parametrisation != "quaternion":
        center = [*center[:3], *np.deg2rad(center[3:])]
    if args.degrees and rotation is not None:
        rotation = float(np.deg2rad(rotation))
    options = {} if rotation is None else {"rotation": rotation}
    try:
        return plan_calibration(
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
        raise as_input_error(err, args, renamed) from None


def run(args) -> int:
    """The poses' CSV written and the plan's summary printed."""
    from .. import load_platform, write_poses_csv

    check_options(args)
    platform = read_inputs(load_platform, args.platform)
    result = plan(args, platform)
    out = write_poses_csv(args.output, result.poses, args.parametrisation)
    print(result.summary)
    print(f"Poses: {out} (measure each, then add the measured pose and q1 .. q6)")
    return 0
