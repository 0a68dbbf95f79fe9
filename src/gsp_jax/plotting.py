"""Plots with matplotlib (object API only: no global backend or pyplot state is touched)."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ._kinematics import NEAR_SINGULAR_CONDITION

#: Points per drawn curve: a longer one is reduced to the extremes of as many buckets (what
#: a figure a few thousand pixels wide can show), so a spike between samples stays visible.
DRAWN_POINTS = 4000


def _envelope(x, y) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` reduced to at most `DRAWN_POINTS` points: the first, smallest, largest
    and last sample of each of equal buckets, in order (min-max decimation; NaN ignored).
    Bucket by bucket, so that a curve of millions of samples is never copied whole."""
    n = len(x)
    if n <= DRAWN_POINTS:
        return x, y
    edges = np.linspace(0, n, DRAWN_POINTS // 4 + 1).astype(int)
    rows = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        bucket = y[a:b]
        rows += [a, b - 1]
        if not np.isnan(bucket).all():
            rows += [a + int(np.nanargmin(bucket)), a + int(np.nanargmax(bucket))]
    rows = np.unique(rows)
    return x[rows], y[rows]


#: Ratio of the largest magnitude on an axis to a typical one above which the axis is
#: logarithmic (see `_force_scale`): below it a linear axis shows the values better,
#: with round ticks, where a log axis over a narrow range labels two odd numbers.
LOG_SPAN = 1e3

#: `LOG_SPAN` of a colour scale: a few colours resolve less than an axis does, so that
#: two decades already bury the structure of a map under its peaks.
MAP_LOG_SPAN = 1e2

#: A threshold line is drawn if it lies within this factor of the data's range; further off
#: it would stretch the axis over empty space, and the legend says where it is instead.
THRESHOLD_MARGIN = 2.0

#: Colours of curves that must be told apart (legs, starts): tab10 without red, which marks
#: near-singular stretches and thresholds.
SERIES_COLOURS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
)
#: Line styles cycled with `SERIES_COLOURS` (4 against 9: 36 distinct pairs), so that
#: overlapping curves stay apart in grey print and for colour-blind readers too.
SERIES_LINESTYLES = ("-", "--", "-.", ":")


def series_style(i: int) -> dict:
    """Colour and line style of the ``i``-th curve (0-based) of a family, e.g. leg ``i + 1``:
    every pair distinct for the first 36, the same in every plot of this module."""
    return {
        "color": SERIES_COLOURS[i % len(SERIES_COLOURS)],
        "ls": SERIES_LINESTYLES[i % len(SERIES_LINESTYLES)],
    }


def _force_scale(values, span: float = LOG_SPAN) -> str:
    """The y scale that shows ``values`` (forces, torques, ... any shape) readably.

    The largest magnitude is compared with the lower quartile of the nonzero magnitudes, so
    that a quarter of the samples may be small (near a sign change, or a leg that carries
    little) without making the axis logarithmic: ``"log"`` where all values are positive and
    the ratio exceeds ``span``, ``"symlog"`` where it does and they touch or cross zero (or
    are all negative), ``"linear"`` otherwise and for no finite values.
    """
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    magnitude = np.abs(v[v != 0])
    if magnitude.size == 0 or magnitude.max() <= span * np.percentile(magnitude, 25):
        return "linear"
    return "log" if v.min() > 0 else "symlog"


def _condition_scale(values) -> str:
    """``"log"`` where the finite, positive ``values`` span more than a decade, else
    ``"linear"`` (a curve near 3 on a log axis from 1 to 1000 is a flat line)."""
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0 or v.min() <= 0:
        return "linear"
    return "log" if v.max() > 10 * v.min() else "linear"


def _spans_a_decade(values) -> bool:
    """A logarithmic colour scale for ``values``: `_condition_scale`'s rule."""
    return _condition_scale(values) == "log"


def _plain_log_ticks(axis) -> None:
    """Label ``axis`` (a log axis) with plain numbers, 3, 20, 500, where its view lies
    within [1e-3, 1e4], and with powers of ten beyond: ``3×10⁰`` or ``2.89446×10⁰`` reads
    worse than ``3``. Which ticks get a label is still matplotlib's choice (every one on an
    axis of a decade or less, the decades on a long one)."""
    from matplotlib.ticker import LogFormatterSciNotation

    class PlainWhereShort(LogFormatterSciNotation):
        def __call__(self, x, pos=None):
            label = super().__call__(x, pos)
            lo, hi = sorted(abs(v) for v in self.axis.get_view_interval())
            return f"{x:g}" if label and lo >= 1e-3 and hi < 1e4 else label

    axis.set_major_formatter(PlainWhereShort(base=10))
    axis.set_minor_formatter(PlainWhereShort(base=10, labelOnlyBase=False))


def _set_scale(ax, values, scale: str) -> str:
    """Set ``ax``'s y scale; symlog is linear within ±10^k, the power of ten at or below the
    median magnitude (that of the ordinary values, the spikes outside it). Returns the note
    for the axis label (the symlog's on a line of its own): ``""`` for linear."""
    if scale == "symlog":
        from matplotlib.ticker import FixedLocator

        v = np.abs(np.asarray(values, float).ravel())
        v = v[np.isfinite(v) & (v > 0)]
        linthresh = 10.0 ** np.floor(np.log10(np.median(v)))
        # A label per decade of both signs overlaps on a short panel: one every `stride`
        # decades, about three a side, and each half of the linear range as tall as a
        # stride, so that 0 and ±linthresh are as far apart as the labels beyond them.
        decades = np.log10(v.max() / linthresh)
        stride = max(1, int(np.ceil(decades / 3)))
        ax.set_yscale("symlog", linthresh=linthresh, linscale=stride)
        powers = linthresh * 10.0 ** (stride * np.arange(int(decades // stride) + 2))
        ax.yaxis.set_major_locator(FixedLocator([*-powers[::-1], 0.0, *powers]))
        return f"\n(symlog, linear within ±{linthresh:g})"
    if scale == "log":
        ax.set_yscale("log")
        _plain_log_ticks(ax.yaxis)
        return " (log)"
    return ""


def _threshold_line(ax, values, threshold: float, handles: list, colour: str = "tab:red"):
    """The threshold as a dashed line where it lies within `THRESHOLD_MARGIN` of the
    range of ``values``; otherwise only a legend entry saying it is above (or below) the
    axis, so that it never stretches the axis away from the data. Appends the handle."""
    from matplotlib.lines import Line2D

    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    lo, hi = (v.min(), v.max()) if v.size else (threshold, threshold)
    style = {"color": colour, "ls": "--", "lw": 1}
    if lo / THRESHOLD_MARGIN <= threshold <= hi * THRESHOLD_MARGIN:
        handles.append(ax.axhline(threshold, **style, label=f"threshold {threshold:g}"))
    else:
        where = "above" if threshold > hi else "below"
        handles.append(Line2D([], [], **style, label=f"threshold {threshold:g} ({where} the axis)"))


def _shade_near_singular(ax, x, near_singular) -> bool:
    """Shade the stretches of x where near_singular holds; True if any was shaded."""
    from ._sweeps import runs

    stretches = runs(near_singular)
    for first, last in stretches:
        ax.axvspan(x[first], x[last], color="tab:red", alpha=0.15, lw=0)
    return bool(stretches)


def _shading_handle(threshold: float):
    """The legend entry of `_shade_near_singular`'s shading."""
    from matplotlib.patches import Patch

    return Patch(
        facecolor="tab:red", alpha=0.15, label=f"near-singular (condition > {threshold:g})"
    )


def _legend_above(ax, ncols: int, handles=None):
    """``ax``'s legend (of ``handles``, default its labelled artists) in a row above it, out
    of the data's way, where the constrained layout makes room for it; returns it."""
    return ax.legend(
        **({} if handles is None else {"handles": handles}),
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        ncols=ncols,
        fontsize="small",
        handlelength=3,
        frameon=False,
    )


#: The drive panels of `plot_forces_and_condition`: field of
#: [`DriveRequirements`][gsp_jax.DriveRequirements], factor to the unit drawn, axis label.
DRIVE_PANELS = (
    ("torque", 1.0, "motor torque [N·m]"),
    ("speed", 60 / (2 * np.pi), "motor speed [rpm]"),
    ("current", 1.0, "motor current [A]"),
)


def plot_forces_and_condition(
    x,
    forces,
    condition_number,
    *,
    threshold: float = NEAR_SINGULAR_CONDITION,
    xlabel: str = "t [s]",
    marks=None,
    title: str | None = None,
    condition_x=None,
    drive=None,
) -> Figure:
    """Actuator forces above the condition number, and with a ``drive`` each motor's torque,
    speed and current between them; one colour and line style per leg throughout, in one
    legend at the top.

    Each axis is linear unless its values span decades (`_force_scale`; the condition
    number: more than one, `_condition_scale`), so that the ticks are round numbers.
    The threshold is drawn only near the data (`_threshold_line`). Curves longer than
    `DRAWN_POINTS` are drawn by their extremes per bucket (min-max decimation, spikes
    kept); the shading uses every sample.

    Args:
        x: sample positions, shape ``(N,)`` (time, or a track parameter).
        forces: Q in N, shape ``(N, 6)``.
        condition_number: shape ``(N,)``, or ``(M,)`` at ``condition_x`` (e.g. a dense check
            between a log's rows); stretches above ``threshold`` are shaded in every panel.
        threshold: the near-singular bound of the condition number.
        xlabel: label of the x axis.
        marks: optional x positions to mark with vertical lines (e.g. waypoints).
        title: optional figure title.
        condition_x: positions of the condition numbers, ``(M,)`` (default ``x``).
        drive: optional [`DriveRequirements`][gsp_jax.DriveRequirements] at ``x`` (each field ``(N,
            6)``): adds panels of motor torque (N·m), speed (rpm: as motor data sheets give it; the
            CSV's ``omega`` is rad/s) and current (A).

    Returns:
        a matplotlib ``Figure``; save it with ``fig.savefig(path)``.
    """
    x, forces, cond = np.asarray(x), np.asarray(forces), np.asarray(condition_number)
    x_c = x if condition_x is None else np.asarray(condition_x)
    if len(x_c) != len(cond):
        raise ValueError(
            f"condition_number: expected {len(x_c)} values (one per "
            f"{'x' if condition_x is None else 'condition_x'}), got {len(cond)}"
        )
    panels = [(forces, "actuator force Q [N]")]
    if drive is not None:
        for field, factor, label in DRIVE_PANELS:
            values = np.asarray(getattr(drive, field))
            if values.shape != forces.shape:
                raise ValueError(
                    f"drive.{field}: expected {forces.shape} (like the forces), got {values.shape}"
                )
            panels.append((factor * values, label))
    height = 6.0 if drive is None else 10.5
    fig = Figure(figsize=(8, height), layout="constrained")
    axes = fig.subplots(
        len(panels) + 1, 1, sharex=True, height_ratios=[2] + [1.3] * (len(panels) - 1) + [1]
    )
    for ax, (values, label) in zip(axes[:-1], panels, strict=False):
        for leg in range(values.shape[1]):
            ax.plot(*_envelope(x, values[:, leg]), **series_style(leg), label=f"leg {leg + 1}")
        ax.set_ylabel(label + _set_scale(ax, values, _force_scale(values)))
    ax_c = axes[-1]
    handles = ax_c.plot(*_envelope(x_c, cond), color="k", label="condition number")
    _set_scale(ax_c, cond, _condition_scale(cond))
    _threshold_line(ax_c, cond, threshold, handles)
    ax_c.set_ylabel("condition number")
    ax_c.set_xlabel(xlabel)
    near_singular = ~(cond <= threshold)  # NaN too
    for ax in axes:
        shaded = _shade_near_singular(ax, x_c, near_singular)
        for mark in [] if marks is None else marks:
            ax.axvline(mark, color="0.6", lw=0.8, ls=":")
        ax.grid(True, which="major", alpha=0.3)
    if shaded:
        handles.append(_shading_handle(threshold))
    _legend_above(ax_c, ncols=len(handles), handles=handles)
    _legend_above(axes[0], ncols=forces.shape[1])
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig


def plot_design_comparison(
    times,
    before,
    after,
    *,
    threshold: float = NEAR_SINGULAR_CONDITION,
    labels: tuple[str, str] = ("before", "after"),
    title: str | None = None,
) -> Figure:
    """Condition number and peak |Q| along a trajectory for two designs.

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
        ax_c.plot(*_envelope(t, conditions[-1]), color=colour, label=label)
        ax_q.plot(*_envelope(t, peaks[-1]), color=colour, label=label)
    conditions, peaks = np.concatenate(conditions), np.concatenate(peaks)
    _set_scale(ax_c, conditions, _condition_scale(conditions))
    handles = ax_c.get_legend_handles_labels()[0]
    _threshold_line(ax_c, conditions, threshold, handles, colour="k")
    note = _set_scale(ax_q, peaks, _force_scale(peaks))
    ax_c.set_ylabel("condition number")
    ax_q.set_ylabel("max |Q_i| [N]" + note)
    ax_q.set_xlabel("t [s]")
    _legend_above(ax_c, ncols=len(handles), handles=handles)  # one legend for both panels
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
    note = _set_scale(ax_o, objective, _force_scale(objective))
    _set_scale(ax_c, condition, _condition_scale(condition))  # a decade or less: linear
    from matplotlib.ticker import MaxNLocator

    ax_c.xaxis.set_major_locator(MaxNLocator(integer=True))  # steps, not 2.5 or 7.5
    ax_o.set_ylabel("objective (penalties included)" + note)
    ax_c.set_ylabel("worst condition number")
    ax_c.set_xlabel("optimiser step")
    for ax in (ax_o, ax_c):
        ax.grid(True, which="major", alpha=0.3)
    _legend_above(ax_o, ncols=min(starts, 6))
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
            ax.plot(*_envelope(t, angles), color=colour, label=label)
            bound = np.rad2deg(float(np.min(np.asarray(getattr(platform, limit)))))
            if bound < 180:
                bound_line(ax, bound, f"limit {bound:.4g} deg", colour, limit)
        clearance = 1e3 * np.asarray(analysis.leg_clearance)
        ax_c.plot(*_envelope(t, clearance), color=colour, label=label)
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
    _legend_above(ax_b, ncols=len(design_handles), handles=design_handles)
    ax_top.set_aspect("equal")
    ax_top.set_title("anchors from above (solid: base, dotted: platform)", fontsize="small")
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig


def save(fig: Figure, path) -> Path:
    """Write a figure to ``path`` (format by its suffix: PNG, PDF, SVG, ...; PNG without one),
    creating folders; returns the path. Atomic, like the result files: the image is written
    to a temporary file beside ``path`` and renamed onto it, so a failure or Ctrl-C part-way
    leaves neither a truncated image nor the temporary file."""
    from ._io import replacing

    path = Path(path)
    fmt = path.suffix[1:].lower() or "png"  # the temporary file's name has no say
    with replacing(path, binary=True) as f:
        fig.savefig(f, format=fmt, dpi=120)
    return path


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
        _plain_log_ticks(bar.ax.yaxis)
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
    decade (`_condition_scale`), as a linear one shows a narrow range with round
    ticks. ``mask`` (same shape, True where invalid, e.g. out of stroke) is left blank.
    Singular surfaces show as ridges of high condition number.
    """
    fig = Figure(figsize=(6.5, 5), layout="constrained")
    ax = fig.subplots()
    if log is None:
        log = _spans_a_decade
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
) -> Figure:
    """The condition number and the largest |Q_i| over a grid, side by side: where a pose
    is well conditioned and what holding the platform there costs.

    The condition number's colours are logarithmic where it spans more than a decade, with
    the contour of ``threshold`` where the map crosses it; the force's where it spans more
    than `MAP_LOG_SPAN`; otherwise linear.

    Args:
        x, y: the grid's axes, ``(n,)`` and ``(m,)`` (m, or rad/deg for orientations).
        condition_number, max_force: ``(n, m)``, ``[i, j]`` at ``(x[i], y[j])``; the
            force in N (`WorkspaceMap.max_abs_force`).
        xlabel, ylabel: the axes' labels, with units.
        mask: ``(n, m)``, True where the pose is not reachable (e.g. out of stroke): blank.
        threshold: near-singular bound of the condition number.
        title: optional figure title, e.g. the coordinates the grid holds fixed.
    """
    fig = Figure(figsize=(11, 4.8), layout="constrained")
    ax_c, ax_q = fig.subplots(1, 2, sharey=True)
    cond = _heat_map(
        fig, ax_c, x, y, condition_number, label="condition number", log=_spans_a_decade, mask=mask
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
        label="max |Q_i| [N]",
        log=lambda forces: _force_scale(forces, span=MAP_LOG_SPAN) == "log",
        mask=mask,
    )
    ax_c.set_title(condition_title, fontsize="medium")
    ax_q.set_title("largest actuator force at rest", fontsize="medium")
    for ax in (ax_c, ax_q):
        ax.set_xlabel(xlabel)
    ax_c.set_ylabel(ylabel)
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig


def plot_platform(
    platform, rho, *, title: str | None = None, parametrisation: str = "zxz"
) -> Figure:
    """A 3-D drawing of the platform at pose ``rho`` (m and rad, in ``parametrisation``):
    base, plate and the six legs, with the platform frame's axes (red x, green y, blue z)
    drawn at P, as long as half the plate's radius.

    The axes are a cube (equal scales, so that the machine is not distorted) around the
    anchors and the frame's tips, so that nothing drawn leaves them at any scale."""
    from ._kinematics import leg_vectors, split_pose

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
