"""Workspace maps: heat maps of condition numbers and flags over a grid."""

import numpy as np
from matplotlib.figure import Figure

from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION
from ._style import MAP_LOG_SPAN, force_scale, plain_log_ticks, spans_a_decade


def _heat_map(fig, ax, x, y, values, *, label: str, log, mask=None):
    """``values[i, j]`` at ``(x[i], y[j])`` on ``ax``, with its colour bar; ``mask`` (True:
    invalid) left blank. ``log``: a logarithmic colour scale, True or False, or a function
    choosing it from the values drawn. Returns those values (masked ones NaN)."""
    from matplotlib.colors import LogNorm

    values = np.asarray(values, float).copy()
    if mask is not None:
        values[np.asarray(mask, bool)] = np.nan
    if callable(log):
        log = log(values)
    finite = values[np.isfinite(values)]
    norm = (
        LogNorm(vmin=finite.min(), vmax=finite.max())
        if log and finite.size and finite.min() > 0 and finite.max() > finite.min()
        else None
    )
    mesh = ax.pcolormesh(
        np.asarray(x), np.asarray(y), values.T, shading="nearest", norm=norm, cmap="viridis"
    )
    bar = fig.colorbar(mesh, ax=ax, label=label)
    if norm is not None:
        plain_log_ticks(bar.ax.yaxis)
    ax.set_aspect("auto")
    return values


def plot_workspace(
    x,
    y,
    values,
    *,
    xlabel: str,
    ylabel: str,
    label: str = "condition number",
    log: bool | None = None,
    mask=None,
    title: str | None = None,
) -> Figure:
    """A heat map of ``values[i, j]`` at ``(x[i], y[j])``.

    ``log``: a logarithmic colour scale; default (None): where the values span more than a
    decade (`condition_scale`), as a linear one shows a narrow range with round
    ticks. ``mask`` (same shape, True where invalid, e.g. out of stroke) is left blank.
    Singular surfaces show as ridges of high condition number.
    """
    fig = Figure(figsize=(6.5, 5), layout="constrained")
    ax = fig.subplots()
    if log is None:
        log = spans_a_decade
    _heat_map(fig, ax, x, y, values, label=label, log=log, mask=mask)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig


def plot_workspace_maps(
    x,
    y,
    condition_number,
    max_force,
    *,
    xlabel: str,
    ylabel: str,
    mask=None,
    threshold: float = NEAR_SINGULAR_CONDITION,
    title: str | None = None,
    force_unit: str = "N",
) -> Figure:
    """The condition number and the largest |Q_i| over a grid, side by side: where a pose
    is well conditioned and what holding the platform there costs.

    The condition number's colours are logarithmic where it spans more than a decade, with
    the contour of ``threshold`` where the map crosses it; the force's where it spans more
    than `MAP_LOG_SPAN`; otherwise linear.

    Args:
        x, y: the grid's axes, ``(n,)`` and ``(m,)`` (m, or rad/deg for orientations).
        condition_number, max_force: ``(n, m)``, ``[i, j]`` at ``(x[i], y[j])``; the
            force in ``force_unit`` (`WorkspaceMap.max_abs_force`; N m for cranks).
        xlabel, ylabel: the axes' labels, with units.
        mask: ``(n, m)``, True where the pose is not reachable (e.g. out of stroke): blank.
        threshold: near-singular bound of the condition number.
        title: optional figure title, e.g. the coordinates the grid holds fixed.
    """
    fig = Figure(figsize=(11, 4.8), layout="constrained")
    ax_c, ax_q = fig.subplots(1, 2, sharey=True)
    cond = _heat_map(
        fig, ax_c, x, y, condition_number, label="condition number", log=spans_a_decade, mask=mask
    )
    finite = cond[np.isfinite(cond)]
    condition_title = "condition number"
    if finite.size and finite.min() < threshold < finite.max():
        ax_c.contour(np.asarray(x), np.asarray(y), cond.T, levels=[threshold], colors="tab:red")
        condition_title += f" (red line: {threshold:g})"  # a legend box would hide cells
    _heat_map(
        fig,
        ax_q,
        x,
        y,
        np.abs(np.asarray(max_force, float)),
        label=f"max |Q_i| [{force_unit}]",
        log=lambda forces: force_scale(forces, span=MAP_LOG_SPAN) == "log",
        mask=mask,
    )
    ax_c.set_title(condition_title, fontsize="medium")
    kind = "force" if force_unit == "N" else "torque"
    ax_q.set_title(f"largest actuator {kind} at rest", fontsize="medium")
    for ax in (ax_c, ax_q):
        ax.set_xlabel(xlabel)
    ax_c.set_ylabel(ylabel)
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig
