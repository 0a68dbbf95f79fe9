"""``gsp-jax workspace``: the condition number and forces at rest over a grid of poses, written
to a CSV with the good fraction's summary printed, optionally a heat map; `add_parser` adds the
command and its options, `run` executes it and returns the exit status.
"""

from ._inputs import add_section_options, load_command_machine
from ._maps import check_map_options, map_fixed, map_grid
from ._options import add_command, add_grid_options


def add_parser(subparsers) -> None:
    """The ``workspace`` command and its options."""
    workspace = add_command(subparsers, "workspace", help="condition number and forces over a grid")
    workspace.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    workspace.add_argument("-o", "--output", required=True, help="output CSV")
    workspace.add_argument("--plot", help="heat map image (.png, .pdf, .svg, ...)")
    add_grid_options(workspace, 81)
    workspace.add_argument(
        "--condition",
        type=float,
        help="a good pose is reachable with its homogenised condition number at most this "
        "(default 1000, the near-singular threshold); the summary gives the good fraction",
    )
    add_section_options(workspace, ("legs",))
    workspace.set_defaults(run=run)


def run(args) -> int:
    """The map's CSV written and its summary printed; the heat map with ``--plot``."""
    from .. import plotting, workspace_map, write_workspace_csv

    check_map_options(args)
    machine, model = load_command_machine(args, uses=("legs",))  # at rest: no friction, no drive
    parametrisation = args.parametrisation
    grid, axes = map_grid(args)
    size = grid[..., 0].size
    result = workspace_map(
        machine.platform,
        grid,
        progress=size > 20_000,
        legs=machine.legs,
        parametrisation=parametrisation,
        condition_limit=args.condition,
    )
    out = write_workspace_csv(args.output, grid, result)
    print(model)
    print(result.summary)
    print(f"Map: {out}")
    if args.plot:
        fig = plotting.plot_workspace_maps(
            axes[0],
            axes[1],
            result.condition_number,
            result.max_abs_force,
            xlabel=axes[2],
            ylabel=axes[3],
            mask=~result.within_stroke,
            threshold=result.condition_limit,
            title=f"{map_fixed(args)} (blank: outside the stroke)",
            force_unit=result.force_unit,
        )
        print(f"Plot: {plotting.save(fig, args.plot)}")
    return 0
