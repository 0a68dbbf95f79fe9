"""Platform files (JSON or TOML) and result files (CSV).

A platform file holds one object whose keys are the :class:`Platform` field names:
``base_anchors`` and ``platform_anchors`` (six ``[x, y, z]`` rows each, metres; required) and,
optionally, ``mass`` (kg), ``inertia`` (3x3, kg m², about the centre of mass, platform frame),
``com`` (``[x, y, z]``, m, platform frame), ``leg_min``, ``leg_max`` (m, one number or six).
"""

import csv
import json
import tomllib
from pathlib import Path

import numpy as np

from ._platform import _FIELDS, Platform

REQUIRED = ("base_anchors", "platform_anchors")


def load_platform(path) -> Platform:
    """Read and validate a platform file (``.json`` or ``.toml``).

    Raises ``ValueError`` naming the file and the field for an unreadable file, an unknown or
    missing key, or a bad value (wrong shape, five legs, non-positive-definite inertia, ...).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read ({err})") from None
    try:
        data = tomllib.loads(text) if path.suffix.lower() == ".toml" else json.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as err:
        raise ValueError(
            f"{path}: not valid {'TOML' if path.suffix == '.toml' else 'JSON'}: {err}"
        ) from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected an object with the keys {', '.join(_FIELDS)}")
    unknown = sorted(set(data) - set(_FIELDS))
    if unknown:
        raise ValueError(
            f"{path}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_FIELDS)}"
        )
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise ValueError(f"{path}: missing required key(s) {', '.join(missing)}")
    values = {}
    for key, value in data.items():
        try:
            values[key] = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{path}: Platform.{key}: not a numeric array: {value!r}") from None
    try:
        return Platform(values.pop("base_anchors"), values.pop("platform_anchors"), **values)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def platform_to_dict(platform: Platform) -> dict:
    """The platform-file object of a platform (lists of floats)."""
    return {name: np.asarray(getattr(platform, name)).tolist() for name in _FIELDS}


def write_forces_csv(path, times, analysis) -> Path:
    """Write ``t, Q1..Q6, condition_number, near_singular`` (0/1), one row per time."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    forces = np.asarray(analysis.forces)
    cond = np.asarray(analysis.condition_number)
    flag = np.asarray(analysis.near_singular)
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(
            ["t", *[f"Q{i + 1}" for i in range(6)], "condition_number", "near_singular"]
        )
        for k, t in enumerate(np.asarray(times)):
            writer.writerow(
                [
                    repr(float(t)),
                    *map(repr, map(float, forces[k])),
                    repr(float(cond[k])),
                    int(flag[k]),
                ]
            )
    return path
