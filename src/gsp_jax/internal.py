"""What the project's own tests and benchmarks reach inside the library for; no stability
guarantees (as ``equinox.internal``). Users: the names exported from ``gsp_jax`` and its
public subpackages are the API.

Module handles (``batching``, ``compile_cache``, ``entrywise``, ``buckets``,
``trajectory_reading``) are here for tests that set a module's constants or replace a
function while they run (``monkeypatch.setattr``); the other names are functions and
constants of the modules that define them.
"""

from ._batching import _buckets as buckets
from ._batching import _entrywise as entrywise
from ._batching import _map as batching
from ._batching._buckets import bucket_size as bucket_size
from ._batching._chunks import map_chunks as map_chunks
from ._batching._map import BLOCK as BLOCK
from ._batching._map import ENTRYWISE_BLOCK as ENTRYWISE_BLOCK
from ._batching._map import entrywise_threshold as entrywise_threshold
from ._batching._map import evaluator as evaluator
from ._batching._map import kernel as kernel
from ._batching._map import map_states as map_states
from ._batching._memory import release_freed_memory as release_freed_memory
from ._batching._pieces import kept_positions as kept_positions
from ._batching._pieces import piece_layout as piece_layout
from ._batching._pieces import piece_rows as piece_rows
from ._checks import describe_states as describe_states
from ._linalg import descending as descending
from ._linalg import frobenius_condition as frobenius_condition
from ._linalg import singular_values as singular_values
from ._linalg import solve as solve
from .calibration._identifiability import gauge_basis as gauge_basis
from .cli import _compile_cache as compile_cache
from .cli._compile_cache import CACHE_ENV as CACHE_ENV
from .cli._compile_cache import cache_dir as cache_dir
from .cli._compile_cache import default_cache_dir as default_cache_dir
from .cli._maps import map_fixed as map_fixed
from .design._bounds import least_spacing as least_spacing
from .design._design import run_steps as run_steps
from .design._report import choose_design as choose_design
from .design._report import constraint_report as constraint_report
from .design._report import verdict as verdict
from .design._terms import evaluate_program as evaluate_program
from .forces._analysis import analysis_of_row as analysis_of_row
from .forces._analysis import row_program as analysis_row_program
from .forces._forces import row_program as forces_row_program
from .forces._solve import state_forces as state_forces
from .forces._solve import twist_state_forces as twist_state_forces
from .io._result_files import BUILD_COLUMNS as BUILD_COLUMNS
from .io._result_files import WORKSPACE_COLUMNS as WORKSPACE_COLUMNS
from .kinematics._buildability import LEG_PAIRS as LEG_PAIRS
from .kinematics._buildability import segment_distances_sq as segment_distances_sq
from .paper._example import ACCELERATION_WORLD as ACCELERATION_WORLD
from .paper._example import EPSILON_BODY as EPSILON_BODY
from .paper._example import OMEGA_BODY as OMEGA_BODY
from .platform._platform import FIELDS as FIELDS
from .platform._platform import SHAPES as SHAPES
from .plotting._style import condition_scale as condition_scale
from .plotting._style import envelope as envelope
from .plotting._style import force_scale as force_scale
from .reach._nearest import REFINE_STEPS as REFINE_STEPS
from .sweeps._workspace_goal import log_good_fraction as log_good_fraction
from .trajectories import _csv as trajectory_reading
