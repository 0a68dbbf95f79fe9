"""``gsp-jax optimise``: the anchors moved away from singularity along a trajectory (optax,
several starts side by side, optionally enlarging a workspace goal), the best start checked
independently and written to ``--out`` only if better, with its comparison printed (or as JSON);
`add_parser` adds the command and its options, `run` executes it and returns the exit status
(1 where no design was better). The run itself is one library call,
[`design_study`][gsp_jax.design_study]; reading the inputs and writing and printing its
result are in ``_optimise_setup`` and ``_optimise_report``.
"""

from ..design._study import CHECK_STATES, MAX_CHECK_SAMPLES, MAX_SAMPLES, OBJECTIVE_STATES
from ._inputs import WORKSPACE_BOX_POINTS, add_section_options, workspace_goal_poses
from ._optimise_report import print_results, verdict, write_design
from ._optimise_setup import (
    check_options,
    default_wrench,
    print_objective,
    print_plan,
    read_log,
    read_track,
    start_machine,
    start_objective,
    with_workspace_goal,
)
from ._options import (
    add_command,
    add_load_options,
    add_quaternion_order_option,
    add_units_option,
)


def add_parser(subparsers) -> None:
    """The ``optimise`` command and its options."""
    optimise = add_command(
        subparsers,
        "optimise",
        help="move the anchors away from singularity along a trajectory (optax)",
    )
    add_start_options(optimise)
    add_optimiser_options(optimise)
    add_bound_options(optimise)
    add_workspace_goal_options(optimise)
    add_load_options(
        optimise,
        "external wrench at P, world frame: force N, moment N m (default: the paper's on its "
        "track, else 0)",
    )
    optimise.add_argument("--json", action="store_true", help="print the results as JSON")
    optimise.add_argument("--out", default="gsp-jax-out", help="folder for the plot and platform")
    optimise.add_argument("--no-plot", action="store_true", help="skip the PNG")
    optimise.set_defaults(run=run)


def add_start_options(optimise) -> None:
    """What moves, the platform it starts from, and the trajectory."""
    optimise.add_argument(
        "--layout",
        default="free",
        choices=["free", "symmetric", "semi-regular", "cubic"],
        help="what moves: free (all 36 anchor coordinates), symmetric (two legs' anchors, "
        "repeated at 120 degrees), semi-regular (anchor pairs on two circles) or cubic",
    )
    optimise.add_argument("--platform", help="platform file (default: the paper's platform)")
    add_section_options(optimise, ("legs", "friction"))
    optimise.add_argument(
        "--trajectory",
        help="trajectory CSV, any orientation columns 'forces' reads (default: the paper's track)",
    )
    optimise.add_argument(
        "--degrees",
        action="store_true",
        help="angles in the CSV and --workspace-tilt are degrees",
    )
    add_quaternion_order_option(optimise)
    add_units_option(optimise, "the --trajectory log's positions")
    optimise.add_argument(
        "--smooth",
        type=float,
        metavar="HZ",
        help="zero-phase low-pass of the CSV's poses at HZ before the spline (as for 'forces')",
    )


def add_optimiser_options(optimise) -> None:
    """The optimiser's steps, starts and learning rate, the states sampled, the force weight."""
    optimise.add_argument("--steps", type=int, default=300, help="optimiser (Adam) steps")
    optimise.add_argument(
        "--starts",
        type=int,
        default=4,
        help="layouts optimised side by side: the start and perturbations of it",
    )
    optimise.add_argument("--seed", type=int, default=0, help="seeds the extra starts")
    optimise.add_argument(
        "--learning-rate",
        type=float,
        default=0.0125,
        help="first step, as a fraction of the start's characteristic length L (RMS radius "
        "of its platform anchors) for lengths, rad for angles (default: 0.0125)",
    )
    optimise.add_argument(
        "--samples",
        type=int,
        help=f"samples per knot interval in the objective (default: {OBJECTIVE_STATES} states "
        f"placed by the trajectory's content, half evenly in time and half where it bends, "
        f"at most {MAX_SAMPLES} per interval on average)",
    )
    optimise.add_argument(
        "--check-samples",
        type=int,
        help="samples per knot interval of the independent check before and after (default: "
        f"about {CHECK_STATES} states in all, at least 1 and at most {MAX_CHECK_SAMPLES})",
    )
    optimise.add_argument(
        "--force-weight",
        type=float,
        default=0.1,
        help="weight of the peak-force term (a smooth max of log |Q_i|, Q in N)",
    )


def add_bound_options(optimise) -> None:
    """The design's bounds: spacing, stroke margin, height, the anchors' radii."""
    optimise.add_argument(
        "--min-spacing",
        type=float,
        help="least distance between two anchors of one body, m (default: half the start's)",
    )
    optimise.add_argument(
        "--stroke-margin",
        type=float,
        help="least distance of a leg reading from its stroke limits, m (default: 1%% of the "
        "start's least stroke)",
    )
    optimise.add_argument(
        "--height-tolerance",
        type=float,
        help="anchors stay within this of their start's z range, m (default: 5%% of L)",
    )
    for body in ("base", "platform"):
        optimise.add_argument(
            f"--{body}-radius",
            type=float,
            nargs=2,
            metavar=("MIN", "MAX"),
            help=f"bounds on each {body} anchor's distance from its body's z axis, m (default: "
            "set from the start's anchors and printed on stderr)",
        )


def add_workspace_goal_options(optimise) -> None:
    """The ``workspace goal`` group: the box of poses, its tilt and points, weight and bound."""
    workspace_goal = optimise.add_argument_group(
        "workspace goal",
        "enlarge the part of a box of poses that the design reaches with every constraint met "
        "and a condition number within a bound (the trajectory must stay inside every bound)",
    )
    workspace_goal.add_argument(
        "--workspace-box",
        type=float,
        nargs=6,
        metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
        help="positions of P, m, world frame (MIN = MAX: one value on that axis)",
    )
    workspace_goal.add_argument(
        "--workspace-tilt",
        type=float,
        help="each position also tilted by this towards 6 azimuths, rad (deg with --degrees); "
        "default 0: level only",
    )
    workspace_goal.add_argument(
        "--workspace-n",
        type=int,
        help=f"positions per axis of the box (default {WORKSPACE_BOX_POINTS})",
    )
    workspace_goal.add_argument(
        "--workspace-weight",
        type=float,
        help="weight of -log(good fraction) in the objective (default 1: doubling the good "
        "part is worth halving the worst condition number)",
    )
    workspace_goal.add_argument(
        "--workspace-condition",
        type=float,
        help="a good pose's homogenised condition number is at most this (default 1000, the "
        "near-singular threshold)",
    )


def run(args) -> int:
    """The design optimised, checked, written if better and reported; 1 if no better."""
    from .. import Optimiser, characteristic_length
    from ..design._study import design_study

    check_options(args)
    machine, model = start_machine(args)
    platform = machine.platform
    log = read_log(args, platform)
    objective = start_objective(args, platform)
    track = read_track(args, log)
    workspace = workspace_goal_poses(args, track.parametrisation)
    objective = with_workspace_goal(objective, args, workspace)

    def on_start(problem, layout, states):
        print_plan(args, layout, track, problem, states)
        length = float(characteristic_length(platform))
        print_objective(args, model, length, objective, platform, workspace)

    study = design_study(
        platform,
        track.spline,
        objective,
        Optimiser(learning_rate=args.learning_rate, steps=args.steps),
        layout=args.layout,
        starts=args.starts,
        seed=args.seed,
        samples_per_interval=args.samples,
        check_samples_per_interval=args.check_samples,
        external_wrench=default_wrench(args),
        gravity=args.gravity,
        legs=machine.legs,
        friction=machine.friction,
        workspace=workspace,
        parametrisation=track.parametrisation,
        progress=True,
        on_start=on_start,
    )
    files = write_design(args, machine, study.choice, study.result, track.name)
    print_results(args, study, files, track.name)
    return verdict(study)
