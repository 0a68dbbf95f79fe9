"""A 3-D drawing of the platform at a pose."""

import numpy as np
from matplotlib.figure import Figure


def plot_platform(
    platform, rho, *, title: str | None = None, parametrisation: str = "zxz"
) -> Figure:
    """A 3-D drawing of the platform at pose ``rho`` (m and rad, in ``parametrisation``):
    base, plate and the six legs, with the platform frame's axes (red x, green y, blue z)
    drawn at P, as long as half the plate's radius.

    The axes are a cube (equal scales, so that the machine is not distorted) around the
    anchors and the frame's tips, so that nothing drawn leaves them at any scale."""
    from ..kinematics._kinematics import leg_vectors, split_pose

    p_world, R_world_platform = (np.asarray(x) for x in split_pose(rho, parametrisation))
    base = np.asarray(platform.base_anchors)
    tops = base + np.asarray(leg_vectors(platform, rho, parametrisation=parametrisation))
    plate_radius = np.max(np.linalg.norm(np.asarray(platform.platform_anchors), axis=-1))
    triad = 0.5 * plate_radius * R_world_platform.T  # rows: the frame's axes, world frame
    fig = Figure(figsize=(6, 6), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    for ring, color, name in [(base, "0.3", "base"), (tops, "tab:blue", "platform")]:
        closed = np.vstack([ring, ring[:1]])
        ax.plot(*closed.T, color=color, lw=2, label=name)
    for i in range(6):
        leg_label = "legs A_i B_i" if i == 0 else None
        ax.plot(*np.stack([base[i], tops[i]]).T, color="tab:orange", lw=3, label=leg_label)
        ax.text(*tops[i], f" B{i + 1}", fontsize=8)
        ax.text(*base[i], f" A{i + 1}", fontsize=8)
    for axis, color, name in zip(triad, ["r", "g", "b"], "xyz", strict=True):
        ax.quiver(*p_world, *axis, color=color, lw=1.5, label=f"platform {name} axis")
    pts = np.vstack([base, tops, p_world[None, :] + triad])
    lo, hi = pts.min(0), pts.max(0)
    centre, half = (lo + hi) / 2, 1.05 * (hi - lo).max() / 2  # 5 %: the arrow heads' width
    ax.set(
        xlim=(centre[0] - half, centre[0] + half),
        ylim=(centre[1] - half, centre[1] + half),
        zlim=(centre[2] - half, centre[2] + half),
        xlabel="x [m]",
        ylabel="y [m]",
        zlabel="z [m]",
    )
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # default: labels running into each other
        axis.set_major_locator(MaxNLocator(5))
    ax.set_box_aspect((1, 1, 1), zoom=0.85)  # room for the z label
    ax.legend(loc="upper left")
    if title:
        ax.set_title(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig
