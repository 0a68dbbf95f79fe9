"""The command line's shared help and options: the top-level description and examples, the help
formatter that appends each option's default, `add_command` (a command's parser with that
formatter and its summary as its description), and the option groups that several commands
share (a map's grid, the calibration target, the loads); each adds its options to a parser and
checks nothing (the checks are in ``_inputs``).
"""

import argparse


class HelpFormatter(argparse.HelpFormatter):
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


class TopHelpFormatter(argparse.RawDescriptionHelpFormatter, HelpFormatter):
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


def add_command(subparsers, name: str, **kwargs) -> argparse.ArgumentParser:
    """The parser of command ``name``, with `HelpFormatter` and, unless given, its summary
    (``help``) as its description."""
    kwargs.setdefault("description", kwargs.get("help"))
    return subparsers.add_parser(name, formatter_class=HelpFormatter, **kwargs)


def add_margin_option(parser) -> None:
    """``--margin``: the share of each limit's range the reachability checks keep clear."""
    parser.add_argument(
        "--margin",
        type=float,
        default=0.0,
        help="shrink every limit by this fraction of its range (default 0)",
    )


def add_units_option(parser, what: str = "the log's positions and their rates") -> None:
    """``--units m|mm``: the length unit of ``what`` in the input files (default m)."""
    parser.add_argument(
        "--units",
        choices=("m", "mm"),
        default=None,
        help=f"{what}: m (the default) or mm; without it, values far beyond the platform's size "
        "are refused as likely mm",
    )


def add_quaternion_order_option(parser) -> None:
    """``--quaternion-order``: what a quaternion log's four columns hold, in file order."""
    parser.add_argument(
        "--quaternion-order",
        choices=("wxyz", "xyzw"),
        default=None,
        help="what a quaternion log's four columns hold in the order they stand in the file: "
        "wxyz (scalar first) or xyzw (scalar last, as ROS writes it), whatever the header calls "
        "them; without it they are read by name, and a log whose qw behaves like a vector part "
        "is refused",
    )


def add_pose_option(parser, flag: str, help: str, *, repeat: bool = False) -> None:
    """A Z-X-Z pose option (six numbers, m and rad), given once or, ``repeat``, any times."""
    parser.add_argument(
        flag,
        type=float,
        nargs=6,
        action="append" if repeat else "store",
        metavar=("X", "Y", "Z", "PSI", "THETA", "PHI"),
        help=help,
    )


def add_grid_options(parser, points: int) -> None:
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


def add_target_option(parser) -> None:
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


def add_load_options(parser, wrench_help: str) -> None:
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
