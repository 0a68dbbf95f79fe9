"""The command line's inputs: option values, input files and output paths checked before any
work (a bad value costs milliseconds, never an overwritten input or a half-written file), the
platform file with its sections, and the signals that stop a command.
"""

import math
import os
import signal
import sys
import threading
from pathlib import Path

import numpy as np

from ..io._atomic import probe_folder


class InputError(Exception):
    """Bad input from the user: exit status 2, a message, no traceback."""


class Terminated(BaseException):
    """Raised by `main`'s SIGTERM handler. A BaseException, like KeyboardInterrupt, so
    that no ``except Exception`` swallows it while the stack unwinds through the atomic
    writers, which then remove their temporary files."""


def option_name(name: str) -> str:
    """The option of an ``args`` attribute, as the user typed it."""
    return "-o/--output" if name == "output" else "--" + name.replace("_", "-")


#: Rules for option values: a test of one number and the message when it fails.
RULES = {
    "finite": (math.isfinite, "must be finite"),
    "positive": (lambda v: math.isfinite(v) and v > 0, "must be a finite number > 0"),
    "non-negative": (lambda v: math.isfinite(v) and v >= 0, "must be a finite number >= 0"),
    "count": (lambda v: v >= 1, "must be >= 1"),
    "grid": (lambda v: v >= 2, "must be >= 2 (points per axis of a map)"),
    "condition": (lambda v: math.isfinite(v) and v > 1, "must be a condition number > 1"),
    "fraction": (lambda v: 0 <= v < 1, "must be a fraction in [0, 1)"),
}


def check_option(args, rule: str, *names: str) -> None:
    """Each option in ``names`` that was given obeys ``rule`` (every number of it)."""
    test, message = RULES[rule]
    for name in names:
        value = getattr(args, name, None)
        if value is None:
            continue
        values = value if isinstance(value, list) else [value]
        if not all(test(v) for v in values):
            shown = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)
            raise InputError(f"{option_name(name)}: {message}, got {shown}")


#: The most grid points a map command evaluates (``--n`` squared): 2,000 per axis; a
#: tolerance map, whose points each hold a 6x42 sensitivity, 500 (`MAX_TOLERANCE_POINTS`).
MAX_MAP_POINTS = 4_000_000
MAX_TOLERANCE_POINTS = 250_000


def available_memory() -> int:
    """Bytes of memory available to a new allocation (Linux's MemAvailable; elsewhere the
    physical memory), or 0 where neither can be read."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0


def check_budget(
    option: str, value, amount: float, most: float, what: str, *, bytes_each: float = 0.0
) -> None:
    """An amount of work set by ``option`` (``amount`` ``what``, e.g. grid points) checked
    before any work: refused beyond ``most`` (the command's sane maximum), or where
    ``amount * bytes_each`` exceeds half the memory available; the message names the option,
    the estimate and the limit."""
    shown = f"{option} {value}"
    if amount > most:
        raise InputError(
            f"{shown}: {amount:,.0f} {what}, more than this command's limit of {most:,.0f}; "
            "ask for less (a coarser grid, fewer steps), or split the work"
        )
    need, free = amount * bytes_each, available_memory()
    if bytes_each and free and need > free / 2:
        raise InputError(
            f"{shown}: {amount:,.0f} {what} need about {need / 2**30:.2g} GiB of memory, more "
            f"than half of the {free / 2**30:.2g} GiB available; ask for less"
        )


def check_range(args, *names: str) -> None:
    """Each ``MIN MAX`` option that was given is finite with MIN < MAX."""
    check_option(args, "finite", *names)
    for name in names:
        value = getattr(args, name, None)
        if value is not None and not value[0] < value[1]:
            raise InputError(
                f"{option_name(name)}: MIN must be < MAX, got {value[0]:g} {value[1]:g}"
            )


INPUT_LABELS = {
    "trajectory": "the input trajectory",
    "measurements": "the measurement CSV",
    "platform": "the --platform file",
    "legs": "the --legs file",
    "friction": "the --friction file",
    "drive": "the --drive file",
    "servo": "the --servo file",
}


def input_files(args) -> list[tuple[str, str]]:
    """The files the command reads, ``(label, path)``: no output may overwrite them."""
    return [
        (label, getattr(args, name))
        for name, label in INPUT_LABELS.items()
        if getattr(args, name, None) is not None
    ]


def same_file(a, b) -> bool:
    try:
        return os.path.samefile(a, b)  # links and other spellings of one file included
    except OSError:
        return Path(a).resolve() == Path(b).resolve()


def check_folder(option: str, folder: Path) -> None:
    """``folder`` exists or can be created, and files can be written in it."""
    existing = folder
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"{option}: cannot create the folder {folder}: {existing} is a file")
    try:
        probe_folder(existing)
    except OSError as err:
        raise InputError(
            f"{option}: cannot write in the folder {existing} ({err.strerror or err})"
        ) from None


def check_plot_format(option: str, path: Path) -> None:
    """matplotlib can write an image of ``path``'s suffix: listed by the canvas, and a blank
    figure renders (.pgf, for one, needs a LaTeX that may be missing)."""
    import io

    from matplotlib.figure import Figure

    supported = Figure().canvas.get_supported_filetypes()
    fmt = path.suffix[1:].lower()
    if fmt not in supported:
        given = f"'{path.suffix}'" if path.suffix else "no extension"
        raise InputError(
            f"{option}: {path}: {given} is no image format matplotlib writes; use one of "
            f"{', '.join('.' + s for s in sorted(supported))}"
        )
    try:
        Figure(figsize=(1, 1)).savefig(io.BytesIO(), format=fmt)
    except Exception as err:  # e.g. RuntimeError: 'xelatex' not found
        raise InputError(f"{option}: {path}: matplotlib cannot write .{fmt} here: {err}") from None


def check_output(option: str, path, inputs, *, plot: bool = False) -> Path:
    """An output file that can be written and overwrites no input: checked before any work."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{option}: {path} is a folder; give a file name")
    if path.exists() and not path.is_file():  # the atomic rename would replace the node itself
        raise InputError(f"{option}: {path} is not a regular file (a device or a pipe?)")
    for label, other in inputs:
        if same_file(path, other):
            raise InputError(
                f"{option}: {path} is {label}; writing it would destroy the input (choose "
                "another name)"
            )
    if plot:
        check_plot_format(option, path)
    check_folder(option, path.parent)
    return path


def check_out_folder(option: str, folder, names, inputs) -> None:
    """An output folder that can be created or written, where the files ``names`` can be
    written without overwriting an input."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{option}: {folder} is a file; give a folder")
    check_folder(option, folder)
    for name in names:
        check_output(f"{option} (its {name})", folder / name, inputs)


def as_input_error(err: ValueError, args, renamed: dict | None = None) -> InputError:
    """A library function's complaint as bad input, the argument it names first (``"name:
    ..."``) replaced by the command's option for it: the option of that name, or of
    ``renamed[name]`` where the option's name differs."""
    message = str(err)
    name = message.split(":", 1)[0]
    option = (renamed or {}).get(name, name)
    if option in vars(args):
        message = option_name(option) + message[len(name) :]
    return InputError(message)


def read_inputs(fn, *args, **kwargs):
    """Call a reader; its ValueErrors and warnings become input errors and printed warnings."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            value = fn(*args, **kwargs)
        except ValueError as err:
            raise InputError(str(err)) from None
    for w in caught:
        print(f"gsp-jax: warning: {w.message}", file=sys.stderr)
    return value


SECTION_LABELS = {
    "legs": "legs with mass",
    "friction": "joint friction",
    "drive": "ball-screw drive",
    "servo": "servo motors",
}


def load_command_machine(args, uses=tuple(SECTION_LABELS)):
    """The platform file with its sections, each replaced by ``--legs/--friction/--drive
    FILE`` where given; a section the command does not use is reported, not dropped silently.
    Returns the machine and a one-line description of the model used."""
    from .. import load_machine, load_section

    machine = read_inputs(load_machine, args.platform)
    for name in SECTION_LABELS:
        path = getattr(args, name, None)
        if path is not None:
            machine = machine._replace(**{name: read_inputs(load_section, path, name)})
        if getattr(machine, name) is not None and name not in uses:
            print(
                f"gsp-jax: warning: {args.platform}: the {name} section is not used by "
                f"'gsp-jax {args.command}'",
                file=sys.stderr,
            )
    used = [SECTION_LABELS[n] for n in uses if getattr(machine, n) is not None]
    if machine.platform.actuation.moving_parts:
        used.append("cranks' inertia and rods' mass")
    if machine.calibration is not None:
        used.append("leg readings with the calibrated offsets")
    bare = "massless cranks and rods" if machine.platform.actuation.name == "rotary" else None
    return machine, "Model: " + (", ".join(used) if used else bare or "massless, frictionless legs")


def add_section_options(parser, names=tuple(SECTION_LABELS)) -> None:
    for name in names:
        parser.add_argument(
            f"--{name}",
            metavar="FILE",
            help=f"{SECTION_LABELS[name]}: a JSON/TOML object of its fields "
            f"(replaces the platform file's '{name}' section)",
        )


def check_parametrisation_option(args) -> None:
    """``--parametrisation`` names one a CSV can hold: every one but the matrix's nine
    entries."""
    from .. import PARAMETRISATIONS

    choices = [p for p in PARAMETRISATIONS if p != "matrix"]
    if args.parametrisation not in choices:
        raise InputError(
            f"--parametrisation: expected one of {', '.join(choices)}, got {args.parametrisation!r}"
        )


def check_workspace_options(args) -> None:
    """The grid options: one kind of map, finite values, ranges that are ranges, an
    orientation with as many coordinates as its parametrisation has, and radians that do not
    look like degrees."""
    from .. import pose_columns
    from ..trajectories._csv import TILT_COORDINATES

    check_parametrisation_option(args)
    check_option(args, "grid", "n")
    check_budget("--n", args.n, args.n**2, MAX_MAP_POINTS, "grid points", bytes_each=2e3)
    check_option(args, "finite", "z", "orientation", "position")
    check_option(args, "condition", "condition")
    check_option(args, "positive", "tilt")
    check_range(args, "x", "y")
    plane = [option_name(n) for n in ("x", "y", "z", "orientation") if getattr(args, n) is not None]
    if args.tilt is not None:
        if args.position is None:
            raise InputError("--tilt needs --position X Y Z")
        if plane:
            raise InputError(
                f"--tilt maps orientations at --position: {', '.join(plane)} do not apply"
            )
    else:
        if args.z is None or args.x is None or args.y is None:
            raise InputError("give --x MIN MAX --y MIN MAX --z Z (or --position X Y Z --tilt MAX)")
        if args.position is not None:
            raise InputError("--position is the centre of a --tilt map; give --tilt MAX too")
    names = pose_columns(args.parametrisation)[3:]
    if args.orientation is not None and len(args.orientation) != len(names):
        raise InputError(
            f"--orientation: {args.parametrisation!r} orientations have {len(names)} "
            f"coordinates ({', '.join(names)}), got {len(args.orientation)}"
        )
    if args.degrees and args.parametrisation == "quaternion" and args.orientation is not None:
        raise InputError("--degrees: a quaternion --orientation has no angles to convert")
    if args.degrees:
        return
    if args.tilt is not None:
        check_radians("--tilt", args.tilt)
    elif args.parametrisation != "quaternion":
        given = dict(zip(names, args.orientation or [0.0] * len(names), strict=True))
        for n in TILT_COORDINATES:
            if n in given:
                check_radians(f"--orientation {n.upper()}", given[n], refuse=False)


def check_radians(
    option: str, tilt: float, *, refuse: bool = True, advice: str = "use --degrees"
) -> None:
    """A tilt given in radians that looks like degrees: beyond a half turn it is none (refused,
    or only warned of with ``refuse=False``), beyond any real tilt (`MAX_PLAUSIBLE_TILT`)
    it is suspect (warned of); both name the option and end in ``advice``."""
    from .. import MAX_PLAUSIBLE_TILT

    if refuse and abs(tilt) > math.pi:
        raise InputError(
            f"{option}: {tilt:g} rad is more than a half turn (pi): were they degrees? {advice}"
        )
    if abs(tilt) > MAX_PLAUSIBLE_TILT:
        print(
            f"gsp-jax: warning: {option} {tilt:g} rad ({math.degrees(tilt):.0f} deg) is "
            f"beyond any real tilt ({MAX_PLAUSIBLE_TILT:g} rad): were they degrees? {advice}",
            file=sys.stderr,
        )


def check_pose_options(args, platform, *names: str) -> None:
    """The Z-X-Z pose options ``names`` (six numbers, m and rad; one pose or, repeated, a list)
    judged before any work: positions in mm refused (`reach_beyond`), a tilt θ that looks like
    degrees refused or warned (`check_radians`), ψ or φ beyond a full turn warned; each
    message names the option."""
    from ..platform._plausible import reach_beyond

    for name in names:
        given = getattr(args, name, None)
        if given is None:
            continue
        option = option_name(name)
        for pose in np.reshape(np.asarray(given, float), (-1, 6)):
            beyond = reach_beyond(platform, pose[:3])
            if beyond is not None:
                raise InputError(f"{option}: the position's coordinates {beyond}: are they in mm?")
            advice = "the option takes radians"
            check_radians(f"{option} theta", float(pose[4]), advice=advice)
            for k, angle in ((3, "psi"), (5, "phi")):
                if abs(pose[k]) > 2 * math.pi:
                    print(
                        f"gsp-jax: warning: {option} {angle} {pose[k]:g} rad "
                        f"({math.degrees(pose[k]):.0f} deg) is more than a full turn: were they "
                        f"degrees? {advice}",
                        file=sys.stderr,
                    )


def log_in_metres(args, platform, log):
    """The log with its positions (and their rates) in metres: converted from mm with
    ``--units mm``; without it, refused when they reach beyond `PLAUSIBLE_REACH_RATIO` times
    the platform's size from the base's origin (`reach_beyond`)."""
    if getattr(args, "units", None) == "mm":
        scale = np.r_[np.full(3, 1e-3), np.ones(log.poses.shape[1] - 3)]
        rates = {
            k: None if getattr(log, k) is None else getattr(log, k) * scale
            for k in ("velocities", "accelerations")
        }
        return log._replace(poses=log.poses * scale, **rates)
    from ..platform._plausible import reach_beyond

    beyond = reach_beyond(platform, np.linalg.norm(log.poses[:, :3], axis=-1))
    if beyond is not None:
        raise InputError(
            f"{args.trajectory}: its positions {beyond}: is the log in mm? "
            + (
                "give --units mm (positions and their rates in mm; angles stay as they are)"
                if hasattr(args, "units")
                else "convert its x, y, z to metres"
            )
        )
    return log


def check_tolerances(args, platform, lengths=(), angles=(), readings=()) -> None:
    """Tolerance, noise and margin options refused beyond the plausible
    (`gsp_jax.platform._plausible.tolerance_beyond`): ``lengths`` (m) against the machine's
    size, ``angles`` (rad) as they are, ``readings`` in the actuation's unit (m against the
    stroke's span, or rad); the message names the option and its unit."""
    from ..platform._plausible import tolerance_beyond

    for names, kind in ((lengths, "length"), (angles, "angle"), (readings, "reading")):
        for name in names:
            value = getattr(args, name, None)
            beyond = None if value is None else tolerance_beyond(platform, value, kind)
            if beyond is not None:
                raise InputError(f"{option_name(name)}: {beyond}")


def terminate(signum, frame):
    raise Terminated


def on_sigterm(handler):
    """Install ``handler`` for SIGTERM and return the one it replaces (None: nothing done,
    as signals can only be handled in the main thread)."""
    if handler is None or threading.current_thread() is not threading.main_thread():
        return None
    previous = signal.signal(signal.SIGTERM, handler)
    return signal.SIG_DFL if previous is None else previous


#: Default positions per axis of ``optimise --workspace-box``.
WORKSPACE_BOX_POINTS = 5
WORKSPACE_GOAL_OPTIONS = (
    "workspace_tilt",
    "workspace_n",
    "workspace_weight",
    "workspace_condition",
)


def check_workspace_goal_options(args) -> None:
    """The workspace-goal options of ``optimise``, before any work: none without
    ``--workspace-box``, a box whose MINs are not above its MAXs, a count, a weight and a tilt
    below 90° (rad, or deg with ``--degrees``), a condition number above 1."""
    if args.workspace_box is None:
        given = [option_name(n) for n in WORKSPACE_GOAL_OPTIONS if getattr(args, n) is not None]
        if given:
            raise InputError(f"{', '.join(given)}: set the workspace with --workspace-box first")
        return
    check_option(args, "finite", "workspace_box")
    check_option(args, "non-negative", "workspace_tilt", "workspace_weight")
    check_option(args, "count", "workspace_n")
    box = args.workspace_box
    for k, axis in enumerate("XYZ"):
        if box[2 * k] > box[2 * k + 1]:
            raise InputError(
                f"--workspace-box: {axis}MIN {box[2 * k]:g} is above {axis}MAX {box[2 * k + 1]:g}"
            )
    check_option(args, "condition", "workspace_condition")
    if not _workspace_tilt(args) < math.pi / 2:
        raise InputError(
            f"--workspace-tilt: {args.workspace_tilt:g} is a tilt of 90 deg or more"
            + ("" if args.degrees else " (rad; were they degrees? use --degrees)")
        )


def _workspace_tilt(args) -> float:
    """``--workspace-tilt`` in rad (0 where not given)."""
    tilt = args.workspace_tilt or 0.0
    return math.radians(tilt) if args.degrees else tilt


def workspace_goal_poses(args, parametrisation: str):
    """The pose set of ``optimise --workspace-box`` (None without it), from
    [`workspace_box`][gsp_jax.workspace_box]: positions as given (m, world frame), the tilt in rad
    (in degrees with ``--degrees``); the options checked by `check_workspace_goal_options`."""
    from .. import workspace_box

    if args.workspace_box is None:
        return None
    box = args.workspace_box
    return workspace_box(
        box[0:2],
        box[2:4],
        box[4:6],
        _workspace_tilt(args),
        args.workspace_n or WORKSPACE_BOX_POINTS,
        parametrisation=parametrisation,
    )
