"""Sweeps over trajectories, workspaces and designs; drive sizing from the forces."""

from ._grids import plane_grid as plane_grid
from ._grids import tilt_grid as tilt_grid
from ._grids import workspace_box as workspace_box
from ._sizing import DriveSizing as DriveSizing
from ._sizing import ServoSizing as ServoSizing
from ._sizing import SizingReport as SizingReport
from ._sizing import sizing_report as sizing_report
from ._sweeps import TrajectoryCheck as TrajectoryCheck
from ._sweeps import WorkspaceMap as WorkspaceMap
from ._sweeps import check_trajectory as check_trajectory
from ._sweeps import orientation_grid as orientation_grid
from ._sweeps import platform_sweep as platform_sweep
from ._sweeps import position_grid as position_grid
from ._sweeps import stack_platforms as stack_platforms
from ._sweeps import sweep as sweep
from ._sweeps import workspace_map as workspace_map
from ._trajectory_forces import TrajectoryForces as TrajectoryForces
from ._trajectory_forces import trajectory_forces as trajectory_forces
