"""``gsp-jax paper``: the paper's example (§7) re-run, its report printed (or as JSON) and its
track plotted into ``--out``; `add_parser` adds the command and its options, `run` executes it
and returns the exit status.
"""

import json
import sys
from pathlib import Path

from ._inputs import check_out_folder, input_files, read_inputs
from ._options import add_command


def add_parser(subparsers) -> None:
    """The ``paper`` command and its options."""
    paper = add_command(subparsers, "paper", help="reproduce the paper's example (§7)")
    paper.add_argument("--json", action="store_true", help="print the results as JSON")
    paper.add_argument("--out", default="gsp-jax-out", help="folder for the plot (paper_track.png)")
    paper.add_argument("--no-plot", action="store_true", help="skip the PNG")
    paper.add_argument(
        "--legs", metavar="FILE", help="legs for the Table 3 re-run with legs (JSON/TOML object)"
    )
    paper.set_defaults(run=run)


def run(args) -> int:
    """The paper's report, printed; its plot written unless ``--no-plot``."""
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
