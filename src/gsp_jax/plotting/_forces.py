"""Forces and condition numbers along a trajectory, with the drive's panels."""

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
    shade_near_singular,
    shading_handle,
    threshold_line,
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
    force_unit: str = "N",
) -> Figure:
    """Actuator forces above the condition number, and with a ``drive`` each motor's torque,
    speed and current between them; one colour and line style per leg throughout, in one
    legend at the top.

    Each axis is linear unless its values span decades (`force_scale`; the condition
    number: more than one, `condition_scale`), so that the ticks are round numbers.
    The threshold is drawn only near the data (`threshold_line`). Curves longer than
    `DRAWN_POINTS` are drawn by their extremes per bucket (min-max decimation, spikes
    kept); the shading uses every sample.

    Args:
        x: sample positions, shape ``(N,)`` (time, or a track parameter).
        forces: Q in ``force_unit`` (N; a crank's torque, N m), shape ``(N, 6)``.
        condition_number: shape ``(N,)``, or ``(M,)`` at ``condition_x`` (e.g. a dense check
            between a log's rows); stretches above ``threshold`` are shaded in every panel.
        threshold: the near-singular bound of the condition number.
        xlabel: label of the x axis.
        marks: optional x positions to mark with vertical lines (e.g. waypoints).
        title: optional figure title.
        condition_x: positions of the condition numbers, ``(M,)`` (default ``x``).
        force_unit: the actuation's (`Actuation.force_unit`), for the label.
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
    kind = "force" if force_unit == "N" else "torque"
    panels = [(forces, f"actuator {kind} Q [{force_unit}]")]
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
            ax.plot(*envelope(x, values[:, leg]), **series_style(leg), label=f"leg {leg + 1}")
        ax.set_ylabel(label + set_scale(ax, values, force_scale(values)))
    ax_c = axes[-1]
    handles = ax_c.plot(*envelope(x_c, cond), color="k", label="condition number")
    set_scale(ax_c, cond, condition_scale(cond))
    threshold_line(ax_c, cond, threshold, handles)
    ax_c.set_ylabel("condition number")
    ax_c.set_xlabel(xlabel)
    near_singular = ~(cond <= threshold)  # NaN too
    for ax in axes:
        shaded = shade_near_singular(ax, x_c, near_singular)
        for mark in [] if marks is None else marks:
            ax.axvline(mark, color="0.6", lw=0.8, ls=":")
        ax.grid(True, which="major", alpha=0.3)
    if shaded:
        handles.append(shading_handle(threshold))
    legend_above(ax_c, ncols=len(handles), handles=handles)
    legend_above(axes[0], ncols=forces.shape[1])
    if title:
        fig.suptitle(title, wrap=True)  # a long title in lines, not cut at the edges
    return fig
