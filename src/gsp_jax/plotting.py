"""Plots with matplotlib (object API only: no global backend or pyplot state is touched)."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ._kinematics import NEAR_SINGULAR_CONDITION


def _shade_near_singular(ax, x, near_singular) -> None:
    """Shade the stretches of x where near_singular holds."""
    near = np.asarray(near_singular, bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], near.astype(int), [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(x[start], x[min(stop, len(x) - 1)], color="tab:red", alpha=0.15, lw=0)


def plot_forces_and_condition(
    x,
    forces,
    condition_number,
    *,
    threshold: float = NEAR_SINGULAR_CONDITION,
    xlabel: str = "t [s]",
    marks=None,
    title: str | None = None,
) -> Figure:
    """Actuator forces (symmetric log axis) above the condition number (log axis).

    Args:
        x: sample positions, shape ``(N,)`` (time, or a track parameter).
        forces: Q in N, shape ``(N, 6)``.
        condition_number: shape ``(N,)``; stretches above ``threshold`` are shaded in both.
        xlabel: label of the x axis.
        marks: optional x positions to mark with vertical lines (e.g. waypoints).
        title: optional figure title.

    Returns:
        a matplotlib ``Figure``; save it with ``fig.savefig(path)``.
    """
    x, forces, cond = np.asarray(x), np.asarray(forces), np.asarray(condition_number)
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_q, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    for leg in range(forces.shape[1]):
        ax_q.plot(x, forces[:, leg], label=f"Q{leg + 1}")
    ax_q.set_yscale("symlog", linthresh=10.0)
    ax_q.set_ylabel("actuator force [N] (symlog)")
    ax_q.legend(ncols=6, fontsize="small", loc="upper left")
    ax_c.semilogy(x, cond, color="k")
    ax_c.axhline(threshold, color="tab:red", ls="--", lw=1, label=f"threshold {threshold:g}")
    ax_c.set_ylabel("condition number")
    ax_c.set_xlabel(xlabel)
    ax_c.legend(fontsize="small", loc="upper left")
    for ax in (ax_q, ax_c):
        _shade_near_singular(ax, x, ~(cond <= threshold))
        for mark in [] if marks is None else marks:
            ax.axvline(mark, color="0.6", lw=0.8, ls=":")
        ax.grid(True, which="major", alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


def save(fig: Figure, path) -> Path:
    """Write a figure to ``path`` (PNG by its suffix), creating folders; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
