"""What each actuator is rated for — the most force and speed it gives, its stiffness and its
encoder's step — in the actuation's own units, from a platform file's keys or its motor.

Units follow the leg's coordinate (`Actuation.coordinate_unit`): a prismatic leg's force in N,
speed in m/s, stiffness in N/m, encoder step in m; a crank's torque in N m, speed in rad/s,
stiffness in N m/rad, step in rad. A rating the file does not give is None, never a guess.

From a motor where the file gives no key: a ball-screw drive's ``peak_torque`` and
``max_speed`` (motor shaft) give ``2π η τ / lead`` and ``ω lead / 2π`` at the leg; a servo's
stall torque and no-load speed give ``τ_stall G η`` and ``ω_0 / G`` at the crank (the torque
it holds at rest, driving the load; the speed at which it has no torque left).
"""

from typing import NamedTuple

import numpy as np

#: The file's keys per actuation kind, in the order of `ActuatorRatings`' fields.
RATING_KEYS = {
    "prismatic": ("force_limit", "speed_limit", "leg_stiffness", "encoder_resolution"),
    "rotary": ("torque_limit", "speed_limit", "crank_stiffness", "encoder_resolution"),
}


class ActuatorRatings(NamedTuple):
    """Per actuator ``(6,)`` arrays in the actuation's units (see the module), None where not
    given.

    Attributes:
        force_limit: the largest ``|Q_i|`` (N, or N m for a crank).
        speed_limit: the largest ``|q̇_i|`` (m/s, or rad/s).
        stiffness: of the actuator along its coordinate (N/m, or N m/rad); the rods, joints
            and frame are taken rigid.
        resolution: one encoder step of the reading (m, or rad).
        sources: where each given rating came from (a key, or ``"drive"``/``"servo"``).
        kind: the actuation they rate (``"prismatic"`` or ``"rotary"``: their units).
    """

    force_limit: np.ndarray | None = None
    speed_limit: np.ndarray | None = None
    stiffness: np.ndarray | None = None
    resolution: np.ndarray | None = None
    sources: dict | None = None
    kind: str | None = None

    @property
    def given(self) -> bool:
        return any(v is not None for v in self[:4])


def _six(value) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, float), (6,)).copy()


def actuator_ratings(kind: str, keys: dict, drive=None, servo=None) -> ActuatorRatings | None:
    """The ratings of a machine whose file gives ``keys`` (a subset of ``RATING_KEYS[kind]``,
    checked values) and the optional ``drive`` or ``servo`` section; None where nothing is
    rated. A key wins over the motor's figure. A servo's speed is its no-load speed: an upper
    bound, where it has no torque left. ``ValueError`` for a drive on cranks or a servo on
    prismatic legs (the units would be the other kind's)."""
    if kind not in RATING_KEYS:
        raise ValueError(f"kind: one of {', '.join(RATING_KEYS)}, got {kind!r}")
    if (kind == "rotary" and drive is not None) or (kind == "prismatic" and servo is not None):
        raise ValueError(f"{'drive' if drive is not None else 'servo'}: not a {kind} leg's motor")
    pairs = list(zip(ActuatorRatings._fields[:4], RATING_KEYS[kind], strict=True))
    values = {field: keys.get(key) for field, key in pairs}
    sources = {field: key for field, key in pairs if key in keys}
    motor = {}
    if drive is not None and getattr(drive, "peak_torque", None) is not None:
        lead, eta = np.asarray(drive.lead, float), np.asarray(drive.efficiency, float)
        motor["force_limit"] = ("drive", 2 * np.pi * eta * np.asarray(drive.peak_torque) / lead)
    if drive is not None and getattr(drive, "max_speed", None) is not None:
        motor["speed_limit"] = (
            "drive",
            np.asarray(drive.max_speed) * np.asarray(drive.lead) / (2 * np.pi),
        )
    if servo is not None:
        gear, eta = np.asarray(servo.gear_ratio, float), np.asarray(servo.efficiency, float)
        motor["force_limit"] = ("servo", np.asarray(servo.stall_torque) * gear * eta)
        motor["speed_limit"] = ("servo", np.asarray(servo.no_load_speed) / gear)
    for field, (source, value) in motor.items():
        if values[field] is None:
            values[field], sources[field] = value, source
    if all(v is None for v in values.values()):
        return None
    values = {k: None if v is None else _six(v) for k, v in values.items()}
    return ActuatorRatings(**values, sources=sources, kind=kind)


def ratings_to_keys(kind: str, ratings: ActuatorRatings | None) -> dict:
    """The file keys of the ratings that came from keys (not those derived from a motor)."""
    if ratings is None:
        return {}
    names = dict(zip(ActuatorRatings._fields[:4], RATING_KEYS[kind], strict=True))
    return {
        names[field]: getattr(ratings, field).tolist()
        for field, source in (ratings.sources or {}).items()
        if source == names[field]
    }
