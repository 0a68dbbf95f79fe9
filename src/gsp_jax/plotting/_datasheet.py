"""A datasheet's travel as bars per axis, and its tilt limit as a polar curve."""

import numpy as np
from matplotlib.figure import Figure


def plot_datasheet(sheet, title: str | None = None) -> Figure:
    """Travel from home per axis (translations in mm, rotations in degrees, each bar from its
    low to its high end, labelled with the binding checks) and the largest tilt in every
    direction (polar, degrees against the tilt axis's azimuth), of a
    [`Datasheet`][gsp_jax.Datasheet]."""
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    grid = fig.add_gridspec(1, 3)
    panels = [
        (fig.add_subplot(grid[0, 0]), slice(0, 3), 1e3, "travel [mm]"),
        (fig.add_subplot(grid[0, 1]), slice(3, 6), 180 / np.pi, "travel [deg]"),
    ]
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    for ax, rows, scale, label in panels:
        travel = sheet.travel[rows] * scale
        labels = names[rows]
        positions = np.arange(len(labels))
        ax.barh(positions, travel[:, 1] - travel[:, 0], left=travel[:, 0], color="tab:blue")
        ax.axvline(0.0, color="black", linewidth=0.8)
        for k, (lo, hi) in enumerate(travel):
            low_check, high_check = sheet.limited_by[rows][k]
            ax.annotate(
                f"{low_check}",
                (lo, k),
                xytext=(-3, 0),
                textcoords="offset points",
                ha="right",
                va="center",
                fontsize=8,
            )
            ax.annotate(
                f"{high_check}",
                (hi, k),
                xytext=(3, 0),
                textcoords="offset points",
                ha="left",
                va="center",
                fontsize=8,
            )
        ax.set_yticks(positions, labels)
        ax.invert_yaxis()
        ax.set_xlabel(label)
        reach = np.max(np.abs(travel))
        ax.set_xlim(-1.45 * reach, 1.45 * reach)  # room for the checks' names
        ax.grid(axis="x", alpha=0.3)
    polar = fig.add_subplot(grid[0, 2], projection="polar")
    angles = np.append(sheet.tilt_directions, sheet.tilt_directions[0])
    tilt = np.rad2deg(np.append(sheet.max_tilt, sheet.max_tilt[0]))
    polar.plot(angles, tilt, color="tab:red")
    polar.fill(angles, tilt, color="tab:red", alpha=0.15)
    polar.set_rlabel_position(112.5)  # the radii's labels off the curve's usual corners
    polar.set_title("largest tilt [deg] by the tilt axis's azimuth", fontsize=10)
    if title:
        fig.suptitle(title)
    return fig
