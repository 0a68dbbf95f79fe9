"""Platform files (JSON, TOML) and the CSV files the library writes."""

from ._platform_files import Machine as Machine
from ._platform_files import load_machine as load_machine
from ._platform_files import load_platform as load_platform
from ._platform_files import load_section as load_section
from ._platform_files import machine_to_dict as machine_to_dict
from ._platform_files import platform_to_dict as platform_to_dict
from ._platform_files import write_platform_json as write_platform_json
from ._result_files import write_forces_csv as write_forces_csv
from ._result_files import write_tolerance_csv as write_tolerance_csv
from ._result_files import write_workspace_csv as write_workspace_csv
