"""Platform files (JSON, TOML) and the CSV files the library writes."""

from ._io import CalibrationSection as CalibrationSection
from ._io import Machine as Machine
from ._io import load_machine as load_machine
from ._io import load_platform as load_platform
from ._io import load_section as load_section
from ._io import machine_to_dict as machine_to_dict
from ._io import platform_to_dict as platform_to_dict
from ._io import write_forces_csv as write_forces_csv
from ._io import write_platform_json as write_platform_json
from ._io import write_tolerance_csv as write_tolerance_csv
from ._io import write_workspace_csv as write_workspace_csv
