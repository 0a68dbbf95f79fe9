"""The grid of a map command (``workspace``, ``tolerance``): `check_map_options` checks its
grid options and output paths before any work, `map_grid` turns the checked options into the
poses and the plot's axes, and `map_fixed` says what the grid holds fixed, for the plot's title,
in the units given.
"""

import numpy as np

from ._inputs import check_output, check_workspace_options, input_files


def check_map_options(args) -> None:
    """The grid options (``check_workspace_options``) and the output paths of a map command
    (``-o/--output``, ``--plot``), before any work."""
    check_workspace_options(args)
    inputs = input_files(args)
    check_output("-o/--output", args.output, inputs)
    if args.plot is not None:
        check_output(
            "--plot", args.plot, [*inputs, ("the -o/--output file", args.output)], plot=True
        )


def map_grid(args):
    """The poses of a map's grid options (checked by ``check_workspace_options``) and its
    axes ``(first, second, first label, second label)``."""
    from .. import coordinates_from_rotation, plane_grid, tilt_grid

    to_rad = np.deg2rad if args.degrees else np.asarray
    parametrisation = args.parametrisation
    if args.tilt is not None:
        grid, psi, theta = tilt_grid(
            args.position, float(to_rad(args.tilt)), args.n, parametrisation=parametrisation
        )
        return grid, (
            np.rad2deg(psi),
            np.rad2deg(theta),
            "tilt azimuth psi [deg]",
            "tilt theta [deg]",
        )
    if args.orientation is None:  # level: the identity's coordinates
        orientation = np.asarray(coordinates_from_rotation(np.eye(3), parametrisation))
    elif parametrisation == "quaternion":
        orientation = np.asarray(args.orientation, float)
    else:
        orientation = to_rad(np.asarray(args.orientation, float))
    grid, x, y = plane_grid(orientation, args.x, args.y, args.z, args.n)
    return grid, (x, y, "x [m]", "y [m]")


#: Greek letters of the Z-X-Z angles in a plot's title.
_GREEK = {"psi": "ψ", "theta": "θ", "phi": "φ"}


def map_fixed(args) -> str:
    """What a map's grid holds fixed, for its plot's title, in the units given: the height
    and orientation of a position map (``z = 0.2 m, ψ = 0, θ = 0.3, φ = 0 rad fixed``), the
    position of an orientation map."""
    from .. import coordinates_from_rotation, pose_columns

    if args.tilt is not None:
        x, y, z = args.position
        return f"x, y, z = {x:.4g}, {y:.4g}, {z:.4g} m fixed, tilts without twist about z"
    names = [_GREEK.get(n, n) for n in pose_columns(args.parametrisation)[3:]]
    unit = "" if args.parametrisation == "quaternion" else " deg" if args.degrees else " rad"
    if args.orientation is None:  # level: the identity's coordinates (zeros but a quaternion's)
        values = np.asarray(coordinates_from_rotation(np.eye(3), args.parametrisation))
        values = np.rad2deg(values) if unit == " deg" else values
    else:
        values = np.asarray(args.orientation, float)
    coordinates = ", ".join(
        f"{name} = {value + 0.0:.4g}" for name, value in zip(names, values, strict=True)
    )
    return f"z = {args.z:.4g} m, {coordinates}{unit} fixed"
