"""The ``gsp-jax`` command line: actuator forces, workspace maps, design optimisation,
calibration and tolerance analysis of a Gough–Stewart platform described by a platform file.

`build_parser` assembles the top-level options and each command's parser (one module per
command, each with its ``add_parser`` and ``run``); `main` parses, runs the command and maps
its outcome to the exit status: 0 success, 1 failure, 2 bad usage or input (a message naming
the option, file, row, column or key; nothing written), 130 interrupted (Ctrl-C), 143
terminated (SIGTERM). Every option is checked, and every output path tried for writability,
before any work, so a bad value costs milliseconds and never an overwritten input or a
half-written file.
"""

import argparse
import os
import sys

from ._calibrate import add_parser as add_calibrate
from ._clamp import add_parser as add_clamp
from ._compile_cache import CACHE_ENV, cache_dir, default_cache_dir, use_compile_cache
from ._datasheet import add_parser as add_datasheet
from ._export import add_parser as add_export
from ._forces import add_parser as add_forces
from ._inputs import InputError, Terminated, on_sigterm, terminate
from ._optimise import add_parser as add_optimise
from ._options import DESCRIPTION, EPILOG, TopHelpFormatter
from ._paper import add_parser as add_paper
from ._plan_calibration import add_parser as add_plan_calibration
from ._tolerance import add_parser as add_tolerance
from ._workspace import add_parser as add_workspace

#: The commands' ``add_parser``, in the order of the help.
COMMANDS = (
    add_paper,
    add_forces,
    add_workspace,
    add_calibrate,
    add_plan_calibration,
    add_tolerance,
    add_optimise,
    add_datasheet,
    add_clamp,
    add_export,
)


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser (also the source of the documentation's CLI reference)."""
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="gsp-jax", description=DESCRIPTION, epilog=EPILOG, formatter_class=TopHelpFormatter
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
    for add_command_parser in COMMANDS:
        add_command_parser(subparsers)
    return parser


def main(argv=None) -> int:
    """Parse ``argv`` (default: ``sys.argv[1:]``), run the command, return the exit status."""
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
