"""Plots with matplotlib (object API only: no global backend or pyplot state is touched)."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ._kinematics import NEAR_SINGULAR_CONDITION

#: Points per drawn curve: a longer one is reduced to the extremes of as many buckets (what
#: a figure a few thousand pixels wide can show), so a spike between samples stays visible.
DRAWN_POINTS = 4000


def _envelope(x, y) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` reduced to at most :data:`DRAWN_POINTS` points: the first, smallest, largest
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


def _shade_near_singular(ax, x, near_singular) -> None:
    """Shade the stretches of x where near_singular holds."""
    from ._sweeps import runs

    for first, last in runs(near_singular):
        ax.axvspan(x[first], x[last], color="tab:red", alpha=0.15, lw=0)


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
) -> Figure:
    """Actuator forces (symmetric log axis) above the condition number (log axis).

    Curves longer than :data:`DRAWN_POINTS` are drawn by their extremes per bucket (min-max
    decimation, spikes kept); the shading uses every sample.

    Args:
        x: sample positions, shape ``(N,)`` (time, or a track parameter).
        forces: Q in N, shape ``(N, 6)``.
        condition_number: shape ``(N,)``, or ``(M,)`` at ``condition_x`` (e.g. a dense check
            between a log's rows); stretches above ``threshold`` are shaded in both panels.
        xlabel: label of the x axis.
        marks: optional x positions to mark with vertical lines (e.g. waypoints).
        title: optional figure title.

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
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_q, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    for leg in range(forces.shape[1]):
        ax_q.plot(*_envelope(x, forces[:, leg]), label=f"Q{leg + 1}")
    ax_q.set_yscale("symlog", linthresh=10.0)
    ax_q.set_ylabel("actuator force [N] (symlog)")
    ax_q.legend(ncols=6, fontsize="small", loc="upper left")
    ax_c.semilogy(*_envelope(x_c, cond), color="k")
    ax_c.axhline(threshold, color="tab:red", ls="--", lw=1, label=f"threshold {threshold:g}")
    ax_c.set_ylabel("condition number")
    ax_c.set_xlabel(xlabel)
    ax_c.legend(fontsize="small", loc="upper left")
    for ax in (ax_q, ax_c):
        _shade_near_singular(ax, x_c, ~(cond <= threshold))
        for mark in [] if marks is None else marks:
            ax.axvline(mark, color="0.6", lw=0.8, ls=":")
        ax.grid(True, which="major", alpha=0.3)
    if title:
        fig.suptitle(title)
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

    Args:
        times: ``(N,)`` sample times, s.
        before, after: :class:`gsp_jax.ForceAnalysis` of each design at ``times``.
        threshold: near-singular threshold drawn on the condition-number axis.
        labels: legend entries of the two designs.
        title: optional figure title.
    """
    t = np.asarray(times)
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_c, ax_q = fig.subplots(2, 1, sharex=True)
    for analysis, label, colour in zip(
        (before, after), labels, ("tab:red", "tab:blue"), strict=True
    ):
        ax_c.semilogy(t, np.asarray(analysis.condition_number), color=colour, label=label)
        peak = np.max(np.abs(np.asarray(analysis.forces)), axis=-1)
        ax_q.semilogy(t, peak, color=colour, label=label)
    ax_c.axhline(threshold, color="k", ls="--", lw=1, label=f"threshold {threshold:g}")
    ax_c.set_ylabel("condition number")
    ax_q.set_ylabel("max |Q_i| [N]")
    ax_q.set_xlabel("t [s]")
    for ax in (ax_c, ax_q):
        ax.legend(fontsize="small", loc="upper left")
        ax.grid(True, which="major", alpha=0.3)
    if title:
        fig.suptitle(title)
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
        designs: ``{label: (platform, analysis)}``, the :class:`gsp_jax.ForceAnalysis` of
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
                ax_top.annotate(str(i + 1), (x, y), fontsize=7, color=colour)
    ax_b.set_ylabel("base joint [deg]")
    ax_p.set_ylabel("platform joint [deg]")
    ax_c.set_ylabel("leg clearance [mm]")
    ax_c.set_xlabel("t [s]")
    for ax in (ax_b, ax_p, ax_c):
        ax.legend(fontsize="x-small", loc="best")
        ax.grid(True, alpha=0.3)
    ax_top.set_aspect("equal")
    ax_top.set_title("anchors from above (base -, platform :)", fontsize="small")
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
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


def plot_workspace(
    x,
    y,
    values,
    *,
    xlabel: str,
    ylabel: str,
    label: str = "condition number",
    log: bool = True,
    mask=None,
    title: str | None = None,
) -> Figure:
    """A heat map of ``values[i, j]`` at ``(x[i], y[j])``, log colour scale by default.

    ``mask`` (same shape, True where invalid, e.g. out of stroke) is left blank. Singular
    surfaces show as ridges of high condition number.
    """
    from matplotlib.colors import LogNorm

    values = np.asarray(values, float).copy()
    if mask is not None:
        values[np.asarray(mask, bool)] = np.nan
    fig = Figure(figsize=(6.5, 5), layout="constrained")
    ax = fig.subplots()
    finite = values[np.isfinite(values)]
    norm = (
        LogNorm(vmin=finite.min(), vmax=finite.max())
        if log and finite.size and finite.min() > 0
        else None
    )
    mesh = ax.pcolormesh(
        np.asarray(x), np.asarray(y), values.T, shading="nearest", norm=norm, cmap="viridis"
    )
    fig.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_aspect("auto")
    if title:
        ax.set_title(title)
    return fig


def plot_platform(
    platform, rho, *, title: str | None = None, parametrisation: str = "zxz"
) -> Figure:
    """A 3-D drawing of the platform at pose ``rho`` (m and rad, in ``parametrisation``):
    base, plate and the six legs, with the platform frame's axes (red x, green y, blue z)
    drawn at P, as long as half the plate's radius."""
    from ._kinematics import leg_vectors, split_pose

    p_world, R_world_platform = (np.asarray(x) for x in split_pose(rho, parametrisation))
    base = np.asarray(platform.base_anchors)
    tops = base + np.asarray(leg_vectors(platform, rho, parametrisation=parametrisation))
    plate_radius = np.max(np.linalg.norm(np.asarray(platform.platform_anchors), axis=-1))
    fig = Figure(figsize=(6, 6), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    for ring, color, name in [(base, "0.3", "base"), (tops, "tab:blue", "platform")]:
        closed = np.vstack([ring, ring[:1]])
        ax.plot(*closed.T, color=color, lw=2, label=name)
    for i in range(6):
        ax.plot(*np.stack([base[i], tops[i]]).T, color="tab:orange", lw=3)
        ax.text(*tops[i], f" B{i + 1}", fontsize=8)
        ax.text(*base[i], f" A{i + 1}", fontsize=8)
    for axis, color in zip(R_world_platform.T, ["r", "g", "b"], strict=True):
        ax.quiver(*p_world, *(0.5 * plate_radius * axis), color=color, lw=1.5)
    pts = np.vstack([base, tops])
    centre, half = pts.mean(0), (pts.max(0) - pts.min(0)).max() / 2
    ax.set(
        xlim=(centre[0] - half, centre[0] + half),
        ylim=(centre[1] - half, centre[1] + half),
        zlim=(centre[2] - half, centre[2] + half),
        xlabel="x [m]",
        ylabel="y [m]",
        zlabel="z [m]",
    )
    ax.set_box_aspect((1, 1, 1), zoom=0.85)  # room for the z label
    ax.legend(loc="upper left")
    if title:
        ax.set_title(title)
    return fig
