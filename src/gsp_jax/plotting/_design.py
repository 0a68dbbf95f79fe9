"""Design plots: before and after, the optimiser's history, buildability."""

import numpy as np
from matplotlib.figure import Figure

from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION
from ._style import (
    condition_scale,
    envelope,
    force_scale,
    legend_above,
    series_style,
    set_scale,
    threshold_line,
)


def plot_design_comparison(
    times,
    before,
    after,
    *,
    threshold: float = NEAR_SINGULAR_CONDITION,
    labels: tuple[str, str] = ("before", "after"),
    title: str | None = None,
    force_unit: str = "N",
) -> Figure:
    """Condition number and peak |Q| (in ``force_unit``: N m for cranks) along a trajectory
    for two designs.

    Each axis is linear unless the two designs' values together span decades (the rules of
    `plot_forces_and_condition`), the threshold drawn only near the data.

    Args:
        times: ``(N,)`` sample times, s.
        before, after: [`ForceAnalysis`][gsp_jax.ForceAnalysis] of each design at ``times``.
        threshold: near-singular threshold of the condition number.
        labels: legend entries of the two designs.
        title: optional figure title.
    """
    t = np.asarray(times)
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_c, ax_q = fig.subplots(2, 1, sharex=True)
    conditions, peaks = [], []
    for analysis, label, colour in zip(
        (before, after), labels, ("tab:red", "tab:blue"), strict=True
    ):
        conditions.append(np.asarray(analysis.condition_number))
        peaks.append(np.max(np.abs(np.asarray(analysis.forces)), axis=-1))
        ax_c.plot(*envelope(t, conditions[-1]), color=colour, label=label)
        ax_q.plot(*envelope(t, peaks[-1]), color=colour, label=label)
    conditions, peaks = np.concatenate(conditions), np.concatenate(peaks)
    set_scale(ax_c, conditions, condition_scale(conditions))
    handles = ax_c.get_legend_handles_labels()[0]
    threshold_line(ax_c, conditions, threshold, handles, colour="k")
    note = set_scale(ax_q, peaks, force_scale(peaks))
    ax_c.set_ylabel("condition number")
    ax_q.set_ylabel(f"max |Q_i| [{force_unit}]" + note)
    ax_q.set_xlabel("t [s]")
    legend_above(ax_c, ncols=len(handles), handles=handles)  # one legend for both panels
    for ax in (ax_c, ax_q):
        ax.grid(True, which="major", alpha=0.3)
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig


def plot_design_history(
    history, *, chosen_start: int | None = None, title: str | None = None
) -> Figure:
    """The optimiser's progress: objective and worst condition number before each step, one
    curve per start, so that a start stuck near a singularity or diverging shows apart from
    the rest. The legend names them ``start 1`` .. ``start n`` (1-based; start 1 is the
    given layout, the others its perturbed copies).

    The objective (penalties included: a jump is a constraint briefly broken) is drawn on a
    linear axis unless it spans decades, the condition number on a logarithmic one where it
    spans more than a decade (a start may begin near a singularity, at 1e8, and end below 10).

    Args:
        history: `DesignResult.history` (a [`DesignTerms`][gsp_jax.DesignTerms]),
            ``objective`` and ``worst_condition`` of shape ``(steps, starts)``.
        chosen_start: 0-based index of the start whose design was kept
            (`DesignResult.best_start`, or the one ``gsp-jax optimise`` chose
            after its check), drawn thicker and marked ``(chosen)``.
        title: optional figure title.
    """
    objective = np.asarray(history.objective, float)
    condition = np.asarray(history.worst_condition, float)
    if objective.ndim == 1:  # one start, without its axis
        objective, condition = objective[:, None], condition[:, None]
    if objective.ndim != 2 or condition.shape != objective.shape:
        raise ValueError(
            "history: expected objective and worst_condition of shape (steps, starts), got "
            f"{objective.shape} and {condition.shape}"
        )
    steps, starts = objective.shape
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_o, ax_c = fig.subplots(2, 1, sharex=True)
    step = np.arange(steps)
    for start in range(starts):
        chosen = start == chosen_start
        style = series_style(start) | {"lw": 2.5 if chosen else 1.3}
        label = f"start {start + 1}" + (" (chosen)" if chosen else "")
        ax_o.plot(step, objective[:, start], **style, label=label)
        ax_c.plot(step, condition[:, start], **style, label=label)
    note = set_scale(ax_o, objective, force_scale(objective))
    set_scale(ax_c, condition, condition_scale(condition))  # a decade or less: linear
    from matplotlib.ticker import MaxNLocator

    ax_c.xaxis.set_major_locator(MaxNLocator(integer=True))  # steps, not 2.5 or 7.5
    ax_o.set_ylabel("objective (penalties included)" + note)
    ax_c.set_ylabel("worst condition number")
    ax_c.set_xlabel("optimiser step")
    for ax in (ax_o, ax_c):
        ax.grid(True, which="major", alpha=0.3)
    legend_above(ax_o, ncols=min(starts, 6))
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig


def plot_buildability(
    times,
    designs: dict,
    *,
    title: str | None = None,
) -> Figure:
    """Joint angles and leg clearance along a trajectory for several designs, against the
    limits each design's platform sets, and each design's anchor polygons seen from above.

    Args:
        times: ``(N,)`` sample times, s.
        designs: ``{label: (platform, analysis)}``, the [`ForceAnalysis`][gsp_jax.ForceAnalysis] of
            each platform at ``times``.
        title: optional figure title.

    Angles are drawn in degrees (the largest over the six legs at each time), the clearance
    in mm; a limit the platform does not set (π, or a leg diameter of 0) is not drawn.
    """
    t = np.asarray(times)
    fig = Figure(figsize=(11, 6.5), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=(2.2, 1))
    ax_b = fig.add_subplot(grid[0, 0])
    ax_p = fig.add_subplot(grid[1, 0], sharex=ax_b)
    ax_c = fig.add_subplot(grid[2, 0], sharex=ax_b)
    ax_top = fig.add_subplot(grid[:, 1])
    colours = ("tab:red", "tab:blue", "tab:green", "tab:purple")
    drawn = set()

    def bound_line(ax, value, label, colour, name):
        """One dashed line per distinct limit: black where every design shares it, else in
        the colour of the design it belongs to."""
        shared = all(
            np.allclose(np.asarray(getattr(p, name)), np.asarray(getattr(first, name)))
            for p, _ in designs.values()
        )
        key = (ax, round(value, 9), None if shared else colour)
        if key not in drawn:
            drawn.add(key)
            ax.axhline(value, color="k" if shared else colour, ls="--", lw=1, label=label)

    first = next(iter(designs.values()))[0]

    for (label, (platform, analysis)), colour in zip(designs.items(), colours, strict=False):
        for ax, field, limit in [
            (ax_b, "base_joint_angles", "base_joint_limit"),
            (ax_p, "platform_joint_angles", "platform_joint_limit"),
        ]:
            angles = np.rad2deg(np.max(np.asarray(getattr(analysis, field)), axis=-1))
            ax.plot(*envelope(t, angles), color=colour, label=label)
            bound = np.rad2deg(float(np.min(np.asarray(getattr(platform, limit)))))
            if bound < 180:
                bound_line(ax, bound, f"limit {bound:.4g} deg", colour, limit)
        clearance = 1e3 * np.asarray(analysis.leg_clearance)
        ax_c.plot(*envelope(t, clearance), color=colour, label=label)
        diameter = 1e3 * float(np.asarray(platform.leg_diameter))
        if diameter > 0:
            bound_line(ax_c, diameter, f"leg diameter {diameter:.4g} mm", colour, "leg_diameter")
        for points, style in [(platform.base_anchors, "-"), (platform.platform_anchors, ":")]:
            xy = np.asarray(points)[:, :2]
            closed = np.vstack([xy, xy[:1]])
            ax_top.plot(closed[:, 0], closed[:, 1], style, color=colour, marker="o", ms=3)
            for i, (x, y) in enumerate(xy):
                ax_top.annotate(
                    str(i + 1),
                    (x, y),
                    fontsize=8,
                    color=colour,
                    xytext=(3, 3),
                    textcoords="offset points",
                )
    ax_b.set_ylabel("base joint [deg]")
    ax_p.set_ylabel("platform joint [deg]")
    ax_c.set_ylabel("leg clearance [mm]")
    ax_c.set_xlabel("t [s]")
    # The designs once, above the panels (their colours hold in the view from above too);
    # each panel's legend has only its limits.
    design_handles = [line for line in ax_b.lines if line.get_label() in designs]
    for ax in (ax_b, ax_p, ax_c):
        if ax is not ax_c:
            ax.tick_params(labelbottom=False)  # shared with the clearance's axis
        limits = [line for line in ax.lines if line.get_linestyle() == "--"]
        if limits:  # kept as an artist: the designs' legend takes the axes' legend's place
            ax.add_artist(ax.legend(handles=limits, fontsize="x-small", loc="best"))
        ax.grid(True, alpha=0.3)
    legend_above(ax_b, ncols=len(design_handles), handles=design_handles)
    ax_top.set_aspect("equal")
    ax_top.set_title("anchors from above (solid: base, dotted: platform)", fontsize="small")
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig
