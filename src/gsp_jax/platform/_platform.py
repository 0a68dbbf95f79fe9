"""The Platform pytree, its validation, and the paper's example (§7, Table 1).

Frames: ``world`` is the base frame (z up, gravity along -z); ``platform`` is the frame fixed to
the moving plate, origin at the plate centre P. Lengths in metres, masses in kilograms.
"""

from dataclasses import dataclass, field, fields

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from ..actuation._actuation import Actuation
from ..actuation._prismatic import Prismatic


def _leaf(shape: tuple[int, ...]):
    """A Platform field: an array leaf of the pytree with the shape it must have."""
    return field(metadata={"shape": shape})


def _is_concrete(x) -> bool:
    return not isinstance(x, jax.core.Tracer)


@jax.tree_util.register_pytree_node_class
@dataclass(frozen=True, init=False, repr=False, eq=False)
class Platform:
    """A Gough–Stewart platform: six legs from base anchors A_i to platform anchors B_i.

    An immutable JAX pytree (every field an array leaf, the actuation a pytree of its own), so it
    can be passed through
    ``jit``, ``vmap`` and ``grad``. Constructed from concrete values it is validated once, in
    Python; a bad value raises ``ValueError`` naming the field.

    Attributes:
        base_anchors: A_i in the world frame, metres, shape ``(6, 3)``.
        platform_anchors: B_i in the platform frame, metres, shape ``(6, 3)``.
        mass: platform mass, kg, shape ``()``.
        inertia: inertia tensor about the centre of mass, in the platform frame, kg m²,
            shape ``(3, 3)``: symmetric positive-definite, principal moments obeying the
            triangle inequality.
        com: centre of mass in the platform frame, metres, shape ``(3,)``.
        leg_min, leg_max: stroke limits of each leg, metres, shape ``(6,)`` (a scalar is
            broadcast), ``0 < leg_min < leg_max``.
        base_joint_axes: mounting axis of each base joint (the universal joint at A_i), unit
            vectors in the world frame, ``(6, 3)``; default +z of the world.
        platform_joint_axes: mounting axis of each platform joint (the spherical joint at
            B_i), unit vectors in the platform frame, ``(6, 3)``; default -z of the platform.
        base_joint_limit, platform_joint_limit: cone half-angle of each joint, rad, ``(6,)``
            (a scalar is broadcast), in ``(0, π]``: the angle between the leg (u_i from A_i
            to B_i at the base, -u_i at the platform) and the joint's axis may not exceed it.
            Default π: no limit (see [`layout_check`][gsp_jax.layout_check]).
        leg_diameter: least distance two legs' axes (the segments A_iB_i) may come to, m,
            ``()``; default 0: not checked.
        leg_offsets: what each leg's encoder reads beyond the leg's true length (the A_i–B_i
            distance), m, ``(6,)`` (a scalar is broadcast); default 0. A reading is
            ``q_i + leg_offsets_i``; ``leg_min`` and ``leg_max`` bound the readings, the
            numbers the controller limits (see [`leg_readings`][gsp_jax.leg_readings]). Identified
            by [`calibrate`][gsp_jax.calibrate]; a platform file holds it in its ``calibration``
            section.

        actuation: how each leg is driven ([`Actuation`][gsp_jax.Actuation]): default
            [`Prismatic`][gsp_jax.Prismatic], the paper's legs whose lengths are the
            actuator coordinates. A pytree of its own: its kind is static, its parameters are
            leaves like the fields above.

    Axes given as non-unit vectors are normalised; a zero axis is refused.
    """

    base_anchors: Array = _leaf((6, 3))
    platform_anchors: Array = _leaf((6, 3))
    mass: Array = _leaf(())
    inertia: Array = _leaf((3, 3))
    com: Array = _leaf((3,))
    leg_min: Array = _leaf((6,))
    leg_max: Array = _leaf((6,))
    base_joint_axes: Array = _leaf((6, 3))
    platform_joint_axes: Array = _leaf((6, 3))
    base_joint_limit: Array = _leaf((6,))
    platform_joint_limit: Array = _leaf((6,))
    leg_diameter: Array = _leaf(())
    leg_offsets: Array = _leaf((6,))

    def __init__(
        self,
        base_anchors,
        platform_anchors,
        *,
        mass=1.0,
        inertia=None,
        com=None,
        leg_min=1e-3,
        leg_max=1e3,
        base_joint_axes=None,
        platform_joint_axes=None,
        base_joint_limit=None,
        platform_joint_limit=None,
        leg_diameter=None,
        leg_offsets=None,
        actuation: Actuation | None = None,
    ):
        # New fields' defaults take the anchors' dtype, so a float32 platform stays float32;
        # whole numbers (integer anchors, masses, limits) become floats of that dtype.
        if _is_concrete(base_anchors):
            _check_kind("base_anchors", base_anchors)
        concrete = np.asarray(base_anchors) if _is_concrete(base_anchors) else base_anchors
        dtype = jnp.result_type(concrete)  # the canonical dtype, with nothing staged
        if not jnp.issubdtype(dtype, jnp.floating):
            dtype = jnp.result_type(float)

        def default(value, fill):
            return np.asarray(fill, dtype) if value is None else value

        values = dict(
            base_anchors=base_anchors,
            platform_anchors=platform_anchors,
            mass=mass,
            inertia=np.eye(3) if inertia is None else inertia,
            com=np.zeros(3) if com is None else com,
            leg_min=leg_min,
            leg_max=leg_max,
            base_joint_axes=default(base_joint_axes, np.tile([0.0, 0.0, 1.0], (6, 1))),
            platform_joint_axes=default(platform_joint_axes, np.tile([0.0, 0.0, -1.0], (6, 1))),
            base_joint_limit=default(base_joint_limit, np.pi),
            platform_joint_limit=default(platform_joint_limit, np.pi),
            leg_diameter=default(leg_diameter, 0.0),
            leg_offsets=default(leg_offsets, 0.0),
        )
        # Arrays and lists are prepared in NumPy, so that reading a platform file compiles
        # nothing; Python numbers stay weakly typed (a float32 platform's mass=1.0 stays
        # float32 in arithmetic), whole ones as floats.
        for name, value in values.items():
            if isinstance(value, int | float) and not isinstance(value, bool):
                values[name] = jnp.asarray(float(value))
        for name in _PER_LEG:
            value = values[name]
            if jnp.ndim(value) == 0:
                weak = isinstance(value, jax.Array)
                values[name] = jnp.full(6, value) if weak else np.full(6, np.asarray(value))
        for name, value in values.items():
            object.__setattr__(self, name, _field(name, value, dtype))
        if all(_is_concrete(v) for v in values.values()):
            _check_physics(values)
        if actuation is None:
            actuation = Prismatic()
        if not isinstance(actuation, Actuation):
            raise ValueError(f"Platform.actuation: an Actuation, got {type(actuation).__name__}")
        if any(leaf is actuation for leaf in jax.tree_util.tree_leaves(actuation)):
            raise ValueError(
                f"Platform.actuation: {type(actuation).__name__} is not registered as a pytree "
                "(a frozen dataclass under jax.tree_util.register_dataclass, as Prismatic)"
            )
        object.__setattr__(self, "actuation", actuation)

    def tree_flatten(self):
        # The actuation last: a pytree of its own (its kind in the structure, its parameters
        # leaves), so a prismatic platform's leaves are the fields alone.
        return (*(getattr(self, f) for f in FIELDS), self.actuation), None

    @classmethod
    def tree_unflatten(cls, aux, children):
        # Bypasses __init__: jax transformations rebuild platforms from tracers or placeholders.
        obj = object.__new__(cls)
        for name, child in zip((*FIELDS, "actuation"), children, strict=True):
            object.__setattr__(obj, name, child)
        return obj

    def replace(self, **changes) -> "Platform":
        """A copy with some fields changed (validated like a new platform)."""
        values = {f: getattr(self, f) for f in FIELDS} | {"actuation": self.actuation} | changes
        return Platform(values.pop("base_anchors"), values.pop("platform_anchors"), **values)

    def __repr__(self) -> str:
        shapes = ", ".join(f"{f}={getattr(self, f).shape}" for f in FIELDS)
        return f"Platform({shapes})"


#: The fields in pytree order and the shape of each, both from the one declaration above.
SHAPES = {f.name: f.metadata["shape"] for f in fields(Platform)}
FIELDS = tuple(SHAPES)
#: Fields given per leg, where a scalar is broadcast to the six legs.
_PER_LEG = ("leg_min", "leg_max", "base_joint_limit", "platform_joint_limit", "leg_offsets")
_AXES = ("base_joint_axes", "platform_joint_axes")


def _field(name: str, value, dtype):
    """One field as stored: checked where concrete, axes made unit, whole numbers as floats of
    ``dtype``; a JAX array (or tracer) stays one, anything else goes through NumPy and onto
    the device by ``device_put`` (``jnp.asarray`` would compile a copy for every shape)."""
    if isinstance(value, jax.Array):
        if not _is_concrete(value):
            return value
        _check_array(name, value)
        if not jnp.issubdtype(value.dtype, jnp.floating):
            value = value.astype(dtype)
        if name in _AXES:
            value = jnp.asarray(_unit_rows(name, np.asarray(value)), value.dtype)
        return value
    _check_array(name, value)
    value = np.asarray(value)
    if not np.issubdtype(value.dtype, np.floating):
        value = value.astype(dtype)
    if name in _AXES:
        value = _unit_rows(name, value)
    return jax.device_put(value)


def _unit_rows(name: str, value):
    """``value`` (NumPy, floating) with each row scaled to unit length, in its own dtype; a
    zero row refused."""
    norms = np.linalg.norm(np.asarray(value, dtype=float), axis=-1)
    if np.any(norms < 1e-9):
        raise ValueError(f"Platform.{name}: axis {int(np.argmin(norms)) + 1} has zero length")
    return value / np.linalg.norm(value, axis=-1, keepdims=True)


def _check_kind(name: str, value) -> None:
    """``ValueError`` naming the field for strings, booleans, objects or complex numbers (NumPy
    would read ``"0.5"`` as 0.5 and ``True`` as 1)."""
    try:
        kind = np.asarray(value).dtype.kind
    except (TypeError, ValueError) as err:  # ragged lists
        raise ValueError(f"Platform.{name}: not a numeric array ({err})") from None
    if kind not in "iuf":
        what = {"U": "strings", "S": "bytes", "b": "booleans", "c": "complex numbers"}
        raise ValueError(
            f"Platform.{name}: not a numeric array ({what.get(kind, 'objects')} where numbers "
            "are expected)"
        )


def _check_array(name: str, value) -> None:
    _check_kind(name, value)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"Platform.{name}: not a numeric array ({err})") from None
    if arr.shape != SHAPES[name]:
        raise ValueError(f"Platform.{name}: expected shape {SHAPES[name]}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"Platform.{name}: contains NaN or inf")


def _check_physics(values: dict) -> None:
    mass = float(np.asarray(values["mass"]))
    if mass <= 0:
        raise ValueError(f"Platform.mass: must be > 0, got {mass}")
    inertia = np.asarray(values["inertia"], dtype=float)
    scale = max(np.abs(inertia).max(), np.finfo(float).tiny)
    if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-9 * scale):
        raise ValueError("Platform.inertia: not symmetric")
    moments = np.linalg.eigvalsh(inertia)
    if moments[0] <= 0:
        raise ValueError(f"Platform.inertia: not positive-definite (principal moments {moments})")
    if moments[0] + moments[1] < moments[2] * (1 - 1e-9):
        raise ValueError(
            f"Platform.inertia: principal moments {moments} violate the triangle inequality "
            "I1 + I2 >= I3 (no rigid body has them)"
        )
    leg_min = np.asarray(values["leg_min"], dtype=float)
    leg_max = np.asarray(values["leg_max"], dtype=float)
    if np.any(leg_min <= 0):
        raise ValueError(f"Platform.leg_min: must be > 0, got {leg_min}")
    if np.any(leg_min >= leg_max):
        raise ValueError(f"Platform.leg_max: must exceed leg_min, got {leg_min} and {leg_max}")
    for name in ("base_joint_limit", "platform_joint_limit"):
        limit = np.asarray(values[name], dtype=float)
        if np.any(limit <= 0) or np.any(limit > np.pi * (1 + 1e-6)):
            raise ValueError(
                f"Platform.{name}: a cone half-angle in (0, pi] radians, got {limit}"
                + (" (degrees?)" if np.any(limit > np.pi * (1 + 1e-6)) else "")
            )
    diameter = float(np.asarray(values["leg_diameter"]))
    if diameter < 0:
        raise ValueError(f"Platform.leg_diameter: must be >= 0 (0: not checked), got {diameter}")


def leg_readings(platform: Platform, q: Array) -> Array:
    """What the encoders read at actuator coordinates ``q`` (``(..., 6)``), by the platform's
    actuation: for prismatic legs ``q + leg_offsets``, m, the numbers ``leg_min`` and
    ``leg_max`` bound."""
    return platform.actuation.readings(platform, q)


def actuator_limits(platform: Platform) -> tuple[Array, Array]:
    """The allowed readings ``(lower, upper)``, ``(6,)`` each, by the platform's actuation
    (``(leg_min, leg_max)`` for prismatic legs)."""
    return platform.actuation.limits(platform)


def within_limits(platform: Platform, q: Array, reachable=True) -> Array:
    """Whether every reading at coordinates ``q`` (``(..., 6)``) lies within the actuation's
    limits and, with ``reachable`` (bool, from `Actuation.reachable`), every leg closes its
    loop, bool ``(...)``."""
    readings = leg_readings(platform, q)
    lower, upper = actuator_limits(platform)
    within = jnp.all((readings >= lower) & (readings <= upper), axis=-1)
    return within if reachable is True else within & reachable


def paper_platform(dtype=None) -> Platform:
    """The example manipulator of the paper's §7.

    Anchors are the first six columns of the printed r_A and r_B matrices (see the project's
    notes on the garbled extraction), as printed (3 decimals): A_i on a circle of radius 2 at
    0°, 45°, ..., 225°; B_i on a circle of radius 1.6. m = 15 kg, J = 0.1·I kg m², centre of
    mass at the plate centre. The paper gives no stroke limits; ``leg_min = 1.5 m`` and
    ``leg_max = 6 m`` are assumed here (its Table 2 spans 2.03 m to 5.29 m).

    Args:
        dtype: dtype of the arrays (default: JAX's default float, float64 under x64).
    """
    base = np.array(
        [[2, 0], [1.414, 1.414], [0, 2], [-1.414, 1.414], [-2, 0], [-1.414, -1.414]], float
    )
    plat = np.array(
        [
            [1.6, 0],
            [1.45, 0.676],
            [-0.278, 1.575],
            [-0.917, 1.31],
            [-1.575, -0.278],
            [-1.31, -0.917],
        ],
        float,
    )
    z = np.zeros((6, 1))

    def arr(x):
        return jnp.asarray(x, dtype=dtype)

    return Platform(
        arr(np.hstack([base, z])),
        arr(np.hstack([plat, z])),
        mass=arr(15.0),
        inertia=arr(0.1 * np.eye(3)),
        com=arr(np.zeros(3)),
        leg_min=arr(1.5),
        leg_max=arr(6.0),
    )


def paper_poses(dtype=None) -> Array:
    """Table 1 of the paper: the six track points, one row ``(x, y, z, psi, theta, phi)`` each.

    Returns:
        shape ``(6, 6)``; metres and radians (the table prints degrees).
    """
    table = np.array(
        [
            [0.25, -0.2, 2.2, -10, 12, 8],
            [0.5, -0.45, 2.35, -20, 18, 15],
            [0.85, -0.8, 2.7, -30, 35, 26],
            [1.0, -1.0, 3.0, -30, 30, 31.95832],
            [1.2, -1.3, 3.2, -40, 35, 35],
            [1.4, -1.5, 3.5, -45, 40, 40],
        ]
    )
    table[:, 3:] = np.deg2rad(table[:, 3:])
    return jnp.asarray(table, dtype=dtype)
