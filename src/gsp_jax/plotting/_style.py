"""The plots' shared style: long curves decimated, scales, threshold lines, shading, legends."""

import numpy as np

#: Points per drawn curve: a longer one is reduced to the extremes of as many buckets (what
#: a figure a few thousand pixels wide can show), so a spike between samples stays visible.
DRAWN_POINTS = 4000


def envelope(x, y) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` reduced to at most `DRAWN_POINTS` points: the first, smallest, largest
    and last sample of each of equal buckets, in order (min-max decimation; NaN ignored).
    Bucket by bucket, so that a curve of millions of samples is never copied whole."""
    if len(x) <= DRAWN_POINTS:
        return x, y
    rows = envelope_rows(y)
    return x[rows], y[rows]


def envelope_rows(y, marked=None) -> np.ndarray:
    """The indices `envelope` keeps of a curve ``y`` (all of them up to `DRAWN_POINTS`): for a
    curve whose x is costly to hold whole (a dense check's times), to be computed there only.
    ``marked``: a mask over ``y`` whose stretches are drawn too (shaded near-singular ones):
    the first and last index of each are kept, so that a stretch inside one bucket keeps its
    width."""
    from ..sweeps._sweeps import runs

    n = len(y)
    if n <= DRAWN_POINTS:
        return np.arange(n)
    ends = [] if marked is None else [i for run in runs(marked) for i in run]
    edges = np.linspace(0, n, DRAWN_POINTS // 4 + 1).astype(int)
    rows = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        bucket = y[a:b]
        rows += [a, b - 1]
        if not np.isnan(bucket).all():
            rows += [a + int(np.nanargmin(bucket)), a + int(np.nanargmax(bucket))]
    return np.unique(rows + ends)


#: Ratio of the largest magnitude on an axis to a typical one above which the axis is
#: logarithmic (see `force_scale`): below it a linear axis shows the values better,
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


def force_scale(values, span: float = LOG_SPAN) -> str:
    """The y scale that shows ``values`` (forces, torques, ... any shape) readably.

    The largest magnitude is compared with the lower quartile of the nonzero magnitudes, so
    that a quarter of the samples may be small (near a sign change, or a leg that carries
    little) without making the axis logarithmic: ``"log"`` where all values are positive and
    the ratio exceeds ``span``, ``"symlog"`` where it does and they touch or cross zero (or
    are all negative), ``"linear"`` otherwise and for no finite values.
    """
    v = np.asarray(values, float)
    finite = np.isfinite(v)
    magnitude = v[finite & (v != 0)]  # the one copy: a long log's forces are large
    np.abs(magnitude, out=magnitude)
    if magnitude.size == 0 or magnitude.max() <= span * np.percentile(
        magnitude, 25, overwrite_input=True
    ):
        return "linear"
    return "log" if np.min(v, where=finite, initial=np.inf) > 0 else "symlog"


def condition_scale(values) -> str:
    """``"log"`` where the finite, positive ``values`` span more than a decade, else
    ``"linear"`` (a curve near 3 on a log axis from 1 to 1000 is a flat line)."""
    v = np.asarray(values, float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0 or v.min() <= 0:
        return "linear"
    return "log" if v.max() > 10 * v.min() else "linear"


def spans_a_decade(values) -> bool:
    """A logarithmic colour scale for ``values``: `condition_scale`'s rule."""
    return condition_scale(values) == "log"


def plain_log_ticks(axis) -> None:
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


def set_scale(ax, values, scale: str) -> str:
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
        plain_log_ticks(ax.yaxis)
        return " (log)"
    return ""


def threshold_line(ax, values, threshold: float, handles: list, colour: str = "tab:red"):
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


def shade_near_singular(ax, x, near_singular) -> bool:
    """Shade the stretches of x where near_singular holds; True if any was shaded."""
    from ..sweeps._sweeps import runs

    stretches = runs(near_singular)
    for first, last in stretches:
        ax.axvspan(x[first], x[last], color="tab:red", alpha=0.15, lw=0)
    return bool(stretches)


def shading_handle(threshold: float):
    """The legend entry of `shade_near_singular`'s shading."""
    from matplotlib.patches import Patch

    return Patch(
        facecolor="tab:red", alpha=0.15, label=f"near-singular (condition > {threshold:g})"
    )


def legend_above(ax, ncols: int, handles=None):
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
