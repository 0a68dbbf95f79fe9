"""``gsp-jax forces``: the actuator forces along a trajectory CSV, written to a CSV with the
singularity check's flags, their sizing summary printed, optionally a plot; `add_parser` adds
the command and its options, `run` executes it and returns the exit status.
"""

import sys
from pathlib import Path

import numpy as np

from ._inputs import (
    InputError,
    add_section_options,
    check_budget,
    check_option,
    check_output,
    input_files,
    load_command_machine,
    log_in_metres,
    read_inputs,
)
from ._options import (
    add_command,
    add_load_options,
    add_quaternion_order_option,
    add_units_option,
)


def add_parser(subparsers) -> None:
    """The ``forces`` command and its options."""
    forces = add_command(subparsers, "forces", help="actuator forces along a trajectory CSV")
    forces.add_argument(
        "trajectory",
        help="CSV with header t,x,y,z and the orientation as psi,theta,phi (Z-X-Z), "
        "roll,pitch,yaw (about fixed X,Y,Z), qw,qx,qy,qz or rx,ry,rz (rotation vector); "
        "optional rates: x_dot..<c>_dot, x_ddot..<c>_ddot, each group all or none",
    )
    forces.add_argument("--platform", required=True, help="platform file (.json or .toml)")
    forces.add_argument(
        "-o",
        "--output",
        required=True,
        help="output CSV: t, Q1..Q6, condition_number, near_singular, within_stroke, joints_ok, "
        "legs_clear, max_base_joint_angle, max_platform_joint_angle, leg_clearance (and with a "
        "drive tau1..6, omega1..6, I1..6)",
    )
    forces.add_argument(
        "--plot", help="image of forces and condition number (.png, .pdf, .svg, ...)"
    )
    forces.add_argument("--degrees", action="store_true", help="angles in the CSV are degrees")
    add_quaternion_order_option(forces)
    add_units_option(forces)
    add_load_options(forces, "external wrench at P, world frame: force N, moment N m")
    add_section_options(forces)
    forces.add_argument(
        "--dense",
        type=int,
        default=20,
        help="samples per interval for the singularity check between rows (>= 1)",
    )
    forces.add_argument(
        "--smooth",
        type=float,
        metavar="HZ",
        help="zero-phase low-pass of the poses at HZ before the derivatives (Butterworth, "
        "sosfiltfilt): for logged data printed to a few decimals",
    )
    forces.set_defaults(run=run)


def check_options(args) -> None:
    """The options and output paths, before any work."""
    check_option(args, "finite", "gravity", "wrench")
    check_option(args, "count", "dense")
    check_option(args, "positive", "smooth")
    inputs = input_files(args)
    check_output("-o/--output", args.output, inputs)
    if args.plot is not None:
        check_output(
            "--plot", args.plot, [*inputs, ("the -o/--output file", args.output)], plot=True
        )


def solve(args, machine, log):
    """`trajectory_forces` on the log; the low-pass filter's own complaints (cutoff above
    Nyquist, rows not uniform in time) as bad ``--smooth`` input."""
    from .. import trajectory_forces

    times, poses, velocities, accelerations = log[:4]
    try:
        return trajectory_forces(
            machine.platform,
            times,
            poses,
            samples_per_interval=args.dense,
            cutoff_hz=args.smooth,
            velocities=velocities,
            accelerations=accelerations,
            printed_degrees=args.degrees,
            external_wrench=None if args.wrench is None else np.asarray(args.wrench, float),
            gravity=args.gravity,
            friction=machine.friction,
            legs=machine.legs,
            parametrisation=log.parametrisation,
        )
    except ValueError as err:  # the filter's own checks: cutoff below Nyquist, uniform rows
        if args.smooth is None or not str(err).startswith(("cutoff_hz", "times")):
            raise
        raise InputError(f"--smooth {args.smooth:g} on {args.trajectory}: {err}") from None


def plot(args, machine, times, result) -> None:
    """The forces and condition number (and with a drive, its torque, speed and current),
    saved to ``--plot``."""
    from .. import NEAR_SINGULAR_CONDITION, plotting
    from ..plotting._style import envelope_rows

    analysis, check = result.analysis, result.check
    # The dense curve's drawn points only, with the ends of its near-singular stretches (which
    # the plot shades): its times are computed there, never held whole.
    cond = check.condition_number
    drawn = envelope_rows(cond, marked=~(cond <= NEAR_SINGULAR_CONDITION))
    drive = None  # with a drive, its torque, speed and current in panels of their own
    if machine.drive is not None:
        from .. import drive_requirements

        drive = drive_requirements(
            machine.drive, analysis.forces, analysis.leg_velocities, analysis.leg_accelerations
        )
    fig = plotting.plot_forces_and_condition(
        times,
        analysis.forces,
        cond[drawn],
        condition_x=check.times_at(drawn),
        marks=None,
        title=f"{Path(args.trajectory).name}: actuator forces and condition number",
        drive=drive,
        force_unit=machine.platform.actuation.force_unit,
    )
    print(f"Plot: {plotting.save(fig, args.plot)}")


def run(args) -> int:
    """The forces CSV written and its sizing summary printed; the plot with ``--plot``."""
    from .. import read_trajectory, sizing_report, write_forces_csv

    check_options(args)
    log = read_inputs(
        read_trajectory,
        args.trajectory,
        degrees=args.degrees,
        quaternion_order=args.quaternion_order,
    )
    times = log[0]
    check_budget("--dense", args.dense, len(times) * args.dense, 5e7, "singularity-check samples")
    if log.parametrisation != "zxz":
        print(
            f"gsp-jax: {args.trajectory}: orientation read as {', '.join(log.columns[3:])} "
            f"({log.parametrisation!r})",
            file=sys.stderr,
        )
    machine, model = load_command_machine(args)
    log = log_in_metres(args, machine.platform, log)
    result = solve(args, machine, log)
    for line in result.warnings:
        print(f"gsp-jax: warning: {line}", file=sys.stderr)
    analysis = result.analysis
    path = write_forces_csv(args.output, times, analysis, machine.drive)
    print(model)
    print(sizing_report(machine.platform, times, analysis, machine.drive, machine.servo))
    print(f"Forces: {path}")
    if args.plot:
        plot(args, machine, times, result)
    return 0
