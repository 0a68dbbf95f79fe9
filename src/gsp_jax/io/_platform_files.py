"""Platform files (JSON or TOML): read with every value checked, written atomically.

A platform file holds one object whose keys are the [`Platform`][gsp_jax.Platform] field names:
``base_anchors`` and ``platform_anchors`` (six ``[x, y, z]`` rows each, metres; required) and,
optionally, ``mass`` (kg), ``inertia`` (3x3, kg m², about the centre of mass, platform frame),
``com`` (``[x, y, z]``, m, platform frame), ``leg_min``, ``leg_max`` (m, one number or six),
``base_joint_limit``, ``platform_joint_limit`` (rad, one number or six), ``base_joint_axes``
(world frame), ``platform_joint_axes`` (platform frame) and ``leg_diameter`` (m): what the
machine needs to be built, see [`layout_check`][gsp_jax.layout_check].
It may also hold the sections ``legs`` ([`Legs`][gsp_jax.Legs] fields), ``friction``
([`JointFriction`][gsp_jax.JointFriction] fields) and ``drive``
([`BallScrewDrive`][gsp_jax.BallScrewDrive] fields, all required but ``peak_torque`` and
``max_speed``), each an object (a TOML table) of
numbers or six numbers per field, SI units. A section can also stand alone in its own file, one
object of its fields. A ``calibration`` section ([`CalibrationSection`][gsp_jax.CalibrationSection],
written by ``gsp-jax calibrate``) holds the leg encoders' offsets, which the platform takes as
``Platform.leg_offsets``, and how well they and the anchors are known. The actuators' ratings
(``force_limit`` or, for cranks, ``torque_limit``; ``speed_limit``; ``leg_stiffness`` or
``crank_stiffness``; ``encoder_resolution``: a number or six, > 0, the actuation's units) become
``Machine.ratings`` ([`ActuatorRatings`][gsp_jax.ActuatorRatings]), what the datasheet rates.
Numbers must be numbers: a boolean (``true`` would read as 1), a string or a null is refused,
naming the file and the key."""

import json
import tomllib
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..actuation._ratings import RATING_KEYS, ActuatorRatings, actuator_ratings, ratings_to_keys
from ..actuation._rotary import Rotary
from ..dynamics._drives import BallScrewDrive, check_drive
from ..dynamics._servo import Servo, check_servo
from ..legs._friction import JointFriction
from ..legs._legs import Legs
from ..platform._calibration_section import CalibrationSection
from ..platform._platform import FIELDS, Platform
from ._atomic import replacing
from ._units import check_scale, declared_unit, to_metres

REQUIRED = ("base_anchors", "platform_anchors")
SECTIONS = {"legs": Legs, "friction": JointFriction, "drive": BallScrewDrive, "servo": Servo}
#: The sections that model prismatic legs and the one that models a crank's motor.
PRISMATIC_SECTIONS = ("legs", "friction", "drive")
ROTARY_SECTIONS = ("servo",)
#: The platform fields a file gives at its top level; ``leg_offsets`` comes from the
#: ``calibration`` section, with its standard deviations.
FILE_FIELDS = tuple(f for f in FIELDS if f != "leg_offsets")
#: How a leg is driven (the file's ``actuation`` key) and the keys each kind adds or refuses.
ACTUATIONS = ("prismatic", "rotary")
ROTARY_KEYS = (
    "crank_axes",
    "crank_zero",
    "crank_length",
    "rod_length",
    "crank_limits",
    "crank_inertia",
    "rod_mass",
    "crank_branch",
)
ROTARY_REQUIRED = ("crank_axes", "crank_zero", "crank_length", "rod_length")
PRISMATIC_ONLY = ("leg_min", "leg_max")


_CALIBRATION_SHAPES = {
    "leg_offsets": (6,),
    "leg_offset_std": (6,),
    "base_anchor_std": (6, 3),
    "platform_anchor_std": (6, 3),
    "residual_rms": (),
    "poses": (),
    "instrument_frame": (6,),
}


def _calibration(path: Path, data) -> CalibrationSection:
    """Validate a ``calibration`` section: known keys, shapes, finite values, standard
    deviations and the residual >= 0, a whole positive pose count."""
    allowed = ", ".join(_CALIBRATION_SHAPES)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: calibration: expected an object with the keys {allowed}")
    unknown = sorted(set(data) - set(_CALIBRATION_SHAPES))
    if unknown:
        raise ValueError(
            f"{path}: calibration: unknown key(s) {', '.join(unknown)}; allowed: {allowed}"
        )
    if "leg_offsets" not in data:
        raise ValueError(f"{path}: calibration: missing required key leg_offsets")
    values = {}
    for key, value in data.items():
        arr = _numeric(path, f"calibration.{key}", value, "not a number")
        shape = _CALIBRATION_SHAPES[key]
        if arr.shape != shape or not np.all(np.isfinite(arr)):
            raise ValueError(
                f"{path}: calibration.{key}: expected finite values of shape {shape}, got {value!r}"
            )
        if key not in ("leg_offsets", "instrument_frame") and np.any(arr < 0):
            raise ValueError(f"{path}: calibration.{key}: must be >= 0, got {value!r}")
        values[key] = arr
    if "poses" in values:
        if values["poses"] != np.round(values["poses"]) or values["poses"] < 1:
            raise ValueError(f"{path}: calibration.poses: a whole number >= 1")
        values["poses"] = int(values["poses"])
    if "residual_rms" in values:
        values["residual_rms"] = float(values["residual_rms"])
    return CalibrationSection(**values)


class Machine(NamedTuple):
    """A platform with what a platform file may add to it (None where absent)."""

    platform: Platform
    legs: Legs | None = None
    friction: JointFriction | None = None
    drive: BallScrewDrive | None = None
    calibration: CalibrationSection | None = None
    servo: Servo | None = None
    ratings: ActuatorRatings | None = None


def _read_object(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte-order mark is no error
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read ({err})") from None
    try:
        data = tomllib.loads(text) if path.suffix.lower() == ".toml" else json.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as err:
        raise ValueError(
            f"{path}: not valid {'TOML' if path.suffix.lower() == '.toml' else 'JSON'}: {err}"
        ) from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected an object (a table of keys and values)")
    return data


def _non_number(value):
    """The first item of a nested list that is not an int or float (booleans and strings
    included: NumPy would read ``True`` as 1.0 and ``"3"`` as 3.0), or None."""
    if isinstance(value, list | tuple):
        for item in value:
            bad = _non_number(item)
            if bad is not None:
                return bad
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        return (value,)
    return None


def _numeric(path: Path, label: str, value, what: str) -> np.ndarray:
    """``value`` as a float array, refusing booleans, strings and nulls by name."""
    bad = _non_number(value)
    if bad is not None:
        item = bad[0]
        kinds = {bool: "a boolean", str: "a string", type(None): "no value", dict: "a table"}
        kind = kinds.get(type(item), type(item).__name__)
        shown = json.dumps(item, default=str)
        raise ValueError(f"{path}: {label}: {what}: {shown} ({kind}) where a number is expected")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # ragged lists
        raise ValueError(f"{path}: {label}: {what}: {value!r}") from None


def _section(path: Path, name: str, data) -> NamedTuple:
    """Validate one section: known fields, finite scalars or six values, physical ranges."""
    cls = SECTIONS[name]
    if not isinstance(data, dict):
        raise ValueError(
            f"{path}: {name}: expected an object with the keys {', '.join(cls._fields)}"
        )
    allowed = ", ".join(cls._fields)
    unknown = sorted(set(data) - set(cls._fields))
    if unknown:
        raise ValueError(f"{path}: {name}: unknown key(s) {', '.join(unknown)}; allowed: {allowed}")
    missing = [k for k in cls._fields if k not in data and k not in cls._field_defaults]
    if missing:
        raise ValueError(f"{path}: {name}: missing required key(s) {', '.join(missing)}")
    values = {}
    for key, value in data.items():
        arr = _numeric(path, f"{name}.{key}", value, "not a number")
        if arr.shape not in ((), (6,)) or not np.all(np.isfinite(arr)):
            raise ValueError(
                f"{path}: {name}.{key}: expected a finite number or six, got {value!r}"
            )
        # Masses, inertias and friction coefficients are >= 0, the smoothing speed > 0; the
        # centre-of-mass offsets e1, e2 may have either sign; the drive is checked below.
        strict = key == "smoothing_speed"
        if (
            name not in ("drive", "servo")
            and key not in ("e1", "e2")
            and not np.all(arr > 0 if strict else arr >= 0)
        ):
            raise ValueError(
                f"{path}: {name}.{key}: must be {'> 0' if strict else '>= 0'}, got {value!r}"
            )
        values[key] = arr
    section = cls(**values)
    checks = {"drive": check_drive, "servo": check_servo}
    if name in checks:
        try:
            checks[name](section)
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None
    return section


def load_section(path, name: str) -> NamedTuple:
    """Read a file holding one section alone: ``name`` is ``"legs"``, ``"friction"`` or
    ``"drive"``. Raises ``ValueError`` naming the file and the field."""
    path = Path(path)
    return _section(path, name, _read_object(path))


def load_machine(path) -> Machine:
    """Read and validate a platform file with its optional ``legs``, ``friction`` and
    ``drive`` sections (``.json`` or ``.toml``).

    Raises ``ValueError`` naming the file and the field for an unreadable file, an unknown or
    missing key, or a bad value (a boolean or string for a number, wrong shape, five legs,
    non-positive-definite inertia, a negative mass, an efficiency above 1, ...), and for sizes
    implausible for metres in a file without a ``units`` key (``"m"`` or ``"mm"``; see
    the io module's units check): an anchor beyond 50 m, a plate lighter than paper, an
    inertia whose radius of gyration disagrees with the anchors by a factor of 100.
    """
    path = Path(path)
    data = _read_object(path)
    unit = declared_unit(path, data)
    actuation = _actuation(path, data, unit)
    kind = "prismatic" if actuation is None else "rotary"
    rating_keys = _rating_keys(path, data, kind)
    sections = {name: _section(path, name, data.pop(name)) for name in SECTIONS if name in data}
    if "calibration" in data:
        sections["calibration"] = _calibration(path, data.pop("calibration"))
    ratings = actuator_ratings(kind, rating_keys, sections.get("drive"), sections.get("servo"))
    allowed = (*FILE_FIELDS, *SECTIONS, "calibration", "actuation", *ROTARY_KEYS, *RATINGS)
    unknown = sorted(set(data) - set(FILE_FIELDS) - set(ROTARY_KEYS))
    if unknown:
        raise ValueError(
            f"{path}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}"
        )
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise ValueError(f"{path}: missing required key(s) {', '.join(missing)}")
    values = {}
    for key, value in data.items():
        values[key] = _numeric(path, f"Platform.{key}", value, "not a numeric array")
    values = to_metres(values, unit)
    check_scale(path, values, unit)
    if "calibration" in sections:
        values["leg_offsets"] = sections["calibration"].leg_offsets
    if actuation is not None:
        values["actuation"] = actuation
    try:
        platform = Platform(values.pop("base_anchors"), values.pop("platform_anchors"), **values)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
    return Machine(platform, **sections, ratings=ratings)


#: Every rating key of either kind (`RATING_KEYS`).
RATINGS = tuple(dict.fromkeys(k for keys in RATING_KEYS.values() for k in keys))


def _rating_keys(path: Path, data: dict, kind: str) -> dict:
    """Pop the actuators' rating keys (`gsp_jax.ActuatorRatings`) from ``data``, each a
    number or six, finite and > 0; ``ValueError`` naming the key for the other kind's key
    (a force limit on cranks) or a bad value."""
    other = "rotary" if kind == "prismatic" else "prismatic"
    for key in RATING_KEYS[other]:
        if key in data and key not in RATING_KEYS[kind]:
            twin = RATING_KEYS[kind][RATING_KEYS[other].index(key)]
            raise ValueError(
                f"{path}: {key}: a {other} leg's rating on a {kind} platform (use {twin})"
            )
    values = {}
    for key in RATING_KEYS[kind]:
        if key not in data:
            continue
        arr = _numeric(path, key, data.pop(key), "not a number")
        if arr.shape not in ((), (6,)) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise ValueError(
                f"{path}: {key}: expected a number or six, all > 0, got {arr.tolist()}"
            )
        values[key] = arr
    return values


def _actuation(path: Path, data: dict, unit: str | None) -> Rotary | None:
    """Pop the ``actuation`` key and its kind's keys from ``data``: None for prismatic legs (the
    default), a validated [`Rotary`][gsp_jax.Rotary] for ``"rotary"``; ``ValueError`` naming
    the key for an unknown kind, a crank key on a prismatic platform, a stroke limit or a
    prismatic leg's section on a rotary one."""
    kind = data.pop("actuation", "prismatic")
    if kind not in ACTUATIONS:
        raise ValueError(f"{path}: actuation: one of {', '.join(ACTUATIONS)}, got {kind!r}")
    given = [k for k in (*ROTARY_KEYS, *ROTARY_SECTIONS) if k in data]
    if kind == "prismatic":
        if given:
            raise ValueError(
                f"{path}: {given[0]}: a crank key on a prismatic platform (set actuation = "
                '"rotary" for servo-driven legs)'
            )
        return None
    given = [k for k in ROTARY_KEYS if k in data]
    wrong = [k for k in (*PRISMATIC_ONLY, *PRISMATIC_SECTIONS) if k in data]
    if wrong:
        what = "a stroke limit" if wrong[0] in PRISMATIC_ONLY else "a prismatic leg's section"
        raise ValueError(
            f"{path}: {wrong[0]}: {what} on a rotary platform (its range is crank_limits, rad)"
        )
    missing = [k for k in ROTARY_REQUIRED if k not in data]
    if missing:
        raise ValueError(
            f"{path}: missing required key(s) {', '.join(missing)} (actuation = rotary)"
        )
    values = {k: data.pop(k) for k in given}
    branch = values.pop("crank_branch", "nearest")
    for key, value in values.items():
        values[key] = _numeric(path, key, value, "not a numeric array")
    values = to_metres(values, unit)
    limits = values.pop("crank_limits", None)
    try:
        return Rotary.create(
            values.pop("crank_axes"),
            values.pop("crank_zero"),
            values.pop("crank_length"),
            values.pop("rod_length"),
            crank_limits=limits,
            branch=branch,
            **values,
        )
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def _rotary_to_dict(actuation: Rotary) -> dict:
    data = {"actuation": "rotary"}
    for key in ("crank_axes", "crank_zero", "crank_length", "rod_length"):
        data[key] = np.asarray(getattr(actuation, key)).tolist()
    limits = np.stack([np.asarray(actuation.crank_min), np.asarray(actuation.crank_max)], -1)
    data["crank_limits"] = limits.tolist()
    for key in ("crank_inertia", "rod_mass"):
        data[key] = np.asarray(getattr(actuation, key)).tolist()
    data["crank_branch"] = actuation.branch
    return data


def load_platform(path) -> Platform:
    """The platform of a platform file (see [`load_machine`][gsp_jax.load_machine], which also
    returns its ``legs``, ``friction`` and ``drive`` sections)."""
    return load_machine(path).platform


def platform_to_dict(platform: Platform) -> dict:
    """The platform-file object of a platform (lists of floats); its leg offsets, where any is
    not 0, in a ``calibration`` section. ``ValueError`` for an actuation platform files have no
    keys for (they describe prismatic legs), rather than a file that reads back as another
    machine."""
    kind = platform.actuation.name
    if kind not in ACTUATIONS:
        raise ValueError(
            f"platform: a {kind!r} actuation has no platform-file form; platform files describe "
            f"{' and '.join(ACTUATIONS)} legs"
        )
    names = (
        FILE_FIELDS if kind == "prismatic" else [f for f in FILE_FIELDS if f not in PRISMATIC_ONLY]
    )
    data = {name: np.asarray(getattr(platform, name)).tolist() for name in names}
    if kind == "rotary":
        data |= _rotary_to_dict(platform.actuation)
    if np.any(np.asarray(platform.leg_offsets) != 0):
        data["calibration"] = {"leg_offsets": np.asarray(platform.leg_offsets).tolist()}
    return data


def machine_to_dict(machine: Machine) -> dict:
    """The platform-file object of a machine, with the sections it has (the calibration's
    ``leg_offsets`` are the platform's)."""
    data = platform_to_dict(machine.platform)
    for name in SECTIONS:
        section = getattr(machine, name)
        if section is not None:
            data[name] = {
                k: np.asarray(v, float).tolist()
                for k, v in section._asdict().items()
                if v is not None
            }
    if machine.calibration is not None:
        record = {k: v for k, v in machine.calibration._asdict().items() if v is not None}
        record = {
            k: v if isinstance(v, int | float) else np.asarray(v).tolist()
            for k, v in record.items()
        }
        data["calibration"] = record | {
            "leg_offsets": np.asarray(machine.platform.leg_offsets).tolist()
        }
    kind = "rotary" if machine.platform.actuation.name == "rotary" else "prismatic"
    return data | ratings_to_keys(kind, machine.ratings)


def write_platform_json(path, platform: Platform | Machine) -> Path:
    """Write a platform file (JSON, the object of [`platform_to_dict`][gsp_jax.platform_to_dict], or
    of [`machine_to_dict`][gsp_jax.machine_to_dict] with its sections for a
    [`Machine`][gsp_jax.Machine]), atomically: an existing file is replaced only by a complete one.
    """
    path = Path(path)
    data = (
        machine_to_dict(platform) if isinstance(platform, Machine) else platform_to_dict(platform)
    )
    with replacing(path) as f:
        f.write(json.dumps(data, indent=2))
    return path
