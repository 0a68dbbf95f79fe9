"""``gsp-jax tolerance``: the first-order worst-case and RMS pose error, and the worst change of
the forces at rest, over a grid of commanded poses given anchor and encoder tolerances (without
grid options, a default grid from the platform, said on stderr), written to a CSV with its
summary printed, optionally a heat map; `add_parser` adds the command and its options, `run`
executes it and returns the exit status.
"""

import sys

from ._inputs import (
    MAX_TOLERANCE_POINTS,
    InputError,
    add_section_options,
    check_budget,
    check_option,
    check_tolerances,
    load_command_machine,
    read_inputs,
)
from ._maps import check_map_options, map_fixed, map_grid
from ._options import add_command, add_grid_options


def add_parser(subparsers) -> None:
    """The ``tolerance`` command and its options."""
    tolerance = add_command(
        subparsers,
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
        help="half-width of every encoder offset's tolerance, in the actuator's unit: m for "
        "prismatic legs (e.g. 1e-6 for ±1 µm), rad for cranks (e.g. 0.005 for a servo's zero)",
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
    add_grid_options(tolerance, 21)  # without any: level, mid-stroke, ±half the anchor radius
    tolerance.add_argument(
        "--condition",
        type=float,
        help="poses above this condition number are flagged near-singular and left out of "
        "the summary (default 1000)",
    )
    add_section_options(tolerance, ("legs",))
    tolerance.set_defaults(run=run)


def default_grid(args) -> None:
    """Without any grid option, the platform's default grid set on ``args`` (``--x --y --z``,
    as argparse gives them) and said on stderr."""
    from .. import default_tolerance_grid, load_platform

    grid_given = [args.x, args.y, args.z, args.position, args.tilt, args.orientation]
    if not all(v is None for v in grid_given):
        return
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


def plot(args, axes, result) -> None:
    """The heat map of the worst-case position error, saved to ``--plot``."""
    from .. import plotting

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


def run(args) -> int:
    """The tolerance map's CSV written and its summary printed; the heat map with ``--plot``."""
    from .. import tolerance_map, write_tolerance_csv

    check_option(args, "non-negative", "anchor_tol", "leg_tol")
    check_budget("--n", args.n, args.n**2, MAX_TOLERANCE_POINTS, "grid points", bytes_each=8e4)
    default_grid(args)
    check_map_options(args)
    machine, model = load_command_machine(args, uses=("legs",))
    check_tolerances(args, machine.platform, lengths=("anchor_tol",), readings=("leg_tol",))
    grid, axes = map_grid(args)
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
    encoders = (
        f"±{args.leg_tol * 1e6:g} µm"
        if machine.platform.actuation.coordinate_unit == "m"
        else f"±{args.leg_tol:g} {machine.platform.actuation.coordinate_unit}"
    )
    print(
        f"Tolerances: anchors ±{args.anchor_tol * 1e3:g} mm per coordinate, encoders "
        f"{encoders} (each uniform within its band for the RMS)"
    )
    print(result.summary)
    print(f"Map: {out}")
    if args.plot:
        plot(args, axes, result)
    return 0
