"""Plots with matplotlib (object API only: no global backend or pyplot state is touched).

Each ``plot_*`` function returns a ``matplotlib.figure.Figure``; [`save`][gsp_jax.plotting.save]
writes one atomically.
"""

from ._datasheet import plot_datasheet as plot_datasheet
from ._design import plot_buildability as plot_buildability
from ._design import plot_design_comparison as plot_design_comparison
from ._design import plot_design_history as plot_design_history
from ._forces import DRIVE_PANELS as DRIVE_PANELS
from ._forces import plot_forces_and_condition as plot_forces_and_condition
from ._platform import plot_platform as plot_platform
from ._save import save as save
from ._style import DRAWN_POINTS as DRAWN_POINTS
from ._style import LOG_SPAN as LOG_SPAN
from ._style import MAP_LOG_SPAN as MAP_LOG_SPAN
from ._style import SERIES_COLOURS as SERIES_COLOURS
from ._style import SERIES_LINESTYLES as SERIES_LINESTYLES
from ._style import THRESHOLD_MARGIN as THRESHOLD_MARGIN
from ._style import series_style as series_style
from ._workspace import plot_workspace as plot_workspace
from ._workspace import plot_workspace_maps as plot_workspace_maps

__all__ = [
    "DRAWN_POINTS",
    "DRIVE_PANELS",
    "LOG_SPAN",
    "MAP_LOG_SPAN",
    "SERIES_COLOURS",
    "SERIES_LINESTYLES",
    "THRESHOLD_MARGIN",
    "plot_buildability",
    "plot_datasheet",
    "plot_design_comparison",
    "plot_design_history",
    "plot_forces_and_condition",
    "plot_platform",
    "plot_workspace",
    "plot_workspace_maps",
    "save",
    "series_style",
]
