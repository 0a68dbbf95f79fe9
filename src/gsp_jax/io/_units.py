"""A platform file's length unit: declared by its ``units`` key (``"m"``, the default, or
``"mm"``, converted to metres on reading), or judged from the sizes, mass and inertia together
when it is not, so that a machine drawn in millimetres is never read as one a thousand times
larger. Hexapods range from centimetres (micro-positioners) to ~10 m (flight simulators)."""

from pathlib import Path

import numpy as np

#: The length units a platform file may declare, and each one's size in metres.
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
#: Beyond these a file is judged in millimetres: an anchor farther than 50 m from the origin,
#: a stroke limit above 100 m (the same machine in mm is 1000 times larger).
PLAUSIBLE_ANCHOR_RADIUS = 50.0
PLAUSIBLE_LEG_LENGTH = 100.0
#: Least plausible mass per plate area, kg/m²: a sheet of paper is 0.08. A desktop plate of
#: 0.3 kg and 45 mm radius is 47; the same plate read with its radius in mm, 5e-5.
PLAUSIBLE_AREAL_DENSITY = 0.01
#: Largest plausible ratio of the platform's radius of gyration to its anchor radius (either
#: way): a plate's is about 0.5; the anchors in mm beside an inertia in kg m² give ~1e-3.
PLAUSIBLE_GYRATION_RATIO = 100.0

#: Keys of lengths (m) and of inertias (kg m²) that a ``"mm"`` file gives in mm and kg mm².
LENGTH_KEYS = (
    "base_anchors",
    "platform_anchors",
    "com",
    "leg_min",
    "leg_max",
    "leg_diameter",
    "crank_length",
    "rod_length",
)
INERTIA_KEYS = ("inertia", "crank_inertia")
#: What a ``"mm"`` file may not hold: sections and ratings whose units mix lengths with
#: others (N s/m, N/m, m/s), which stay SI; such a file is refused rather than half converted.
METRE_ONLY = ("legs", "friction", "drive", "calibration", "leg_stiffness", "speed_limit")


def declared_unit(path: Path, data: dict) -> str | None:
    """Pop the file's ``units`` key: None where absent; ``ValueError`` for an unknown unit or
    a ``"mm"`` file holding what stays in SI units."""
    if "units" not in data:
        return None
    unit = data.pop("units")
    if unit not in LENGTH_UNITS:
        raise ValueError(
            f"{path}: units: expected one of {', '.join(map(repr, LENGTH_UNITS))}, got {unit!r}"
        )
    mixed = [k for k in METRE_ONLY if k in data]
    if unit == "mm" and "encoder_resolution" in data and data.get("actuation") != "rotary":
        mixed.append("encoder_resolution")
    if unit == "mm" and mixed:
        raise ValueError(
            f"{path}: units 'mm' converts the geometry, mass properties and stroke; "
            f"{', '.join(mixed)} must then be given in a file of SI units (say units 'm' "
            "and every length in metres)"
        )
    return unit


def to_metres(values: dict, unit: str | None) -> dict:
    """The numeric values with lengths in metres and inertias in kg m²."""
    scale = LENGTH_UNITS[unit or "m"]
    if scale == 1.0:
        return values
    out = dict(values)
    for key in LENGTH_KEYS:
        if key in out:
            out[key] = out[key] * scale
    for key in INERTIA_KEYS:
        if key in out:
            out[key] = out[key] * scale**2
    return out


def check_scale(path: Path, values: dict, unit: str | None) -> None:
    """``ValueError`` when a file's sizes (in metres, converted) are implausible: without
    ``units``, an anchor or stroke beyond `PLAUSIBLE_ANCHOR_RADIUS` / `PLAUSIBLE_LEG_LENGTH` or
    a mass implausibly small for its plate (`PLAUSIBLE_AREAL_DENSITY`); declared or not, an
    inertia whose radius of gyration disagrees with the anchors by powers of ten
    (`PLAUSIBLE_GYRATION_RATIO`: lengths and inertia in different units)."""
    found = []
    plate = np.asarray(values.get("platform_anchors", np.zeros((0, 3))), float)
    for key in ("base_anchors", "platform_anchors") if unit is None else ():
        arr = values.get(key)
        if arr is not None and arr.ndim == 2 and arr.shape[-1] == 3 and np.isfinite(arr).all():
            reach = float(np.linalg.norm(arr, axis=-1).max(initial=0.0))
            if reach > PLAUSIBLE_ANCHOR_RADIUS:
                found.append(f"{key} reach {reach:.4g} m from the origin")
    for key in ("leg_min", "leg_max") if unit is None else ():
        arr = values.get(key)
        if arr is not None and arr.size and np.isfinite(arr).all():
            longest = float(np.abs(arr).max())
            if longest > PLAUSIBLE_LEG_LENGTH:
                found.append(f"{key} is up to {longest:.4g} m")
    radius = (
        float(np.sqrt(np.mean(np.sum(plate**2, axis=-1))))
        if plate.ndim == 2 and plate.size and np.isfinite(plate).all()
        else 0.0
    )
    mass = values.get("mass")
    if radius > 0 and mass is not None and np.ndim(mass) == 0 and float(mass) > 0:
        density = float(mass) / (np.pi * radius**2)
        if density < PLAUSIBLE_AREAL_DENSITY and unit is None:
            found.append(
                f"a mass of {float(mass):.4g} kg spread over a plate of radius {radius:.4g} m "
                f"({density:.2g} kg/m², lighter than paper by {0.08 / density:.0f} times)"
            )
        inertia = values.get("inertia")
        if inertia is not None and np.shape(inertia) == (3, 3) and np.isfinite(inertia).all():
            gyration = float(np.sqrt(max(np.trace(inertia), 0.0) / (2 * float(mass))))
            ratio = gyration / radius
            if gyration > 0 and not 1 / PLAUSIBLE_GYRATION_RATIO < ratio < PLAUSIBLE_GYRATION_RATIO:
                found.append(
                    f"the inertia's radius of gyration ({gyration:.3g} m) is {ratio:.3g} times "
                    f"the anchors' radius ({radius:.3g} m): lengths and inertia in different units"
                )
    if found and unit is not None:
        raise ValueError(f"{path}: {'; '.join(found)} (units {unit!r})")
    if found:
        raise ValueError(
            f"{path}: {'; '.join(found)}: is the file in mm? Platform files are in metres "
            'unless they say otherwise: add "units": "mm" to read lengths in mm (and '
            'inertias in kg mm²), or "units": "m" if these sizes are right'
        )
