"""Checks of the states handed to the force entry points: shapes and options always (they are
static), values when concrete, and for eager single-state calls the pose itself (stroke limits
raise, a near-singular pose warns with its condition number)."""

import warnings

import jax
import numpy as np

from .._checks import check_array, is_concrete
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
    characteristic_length,
    measures_from_twist_jacobian,
)
from ..platform._platform import actuator_limits, leg_readings
from ..poses._parametrisations import check_parametrisation, pose_size
from ._solve import METHODS


class NearSingularWarning(UserWarning):
    """Forces computed at a pose whose twist Jacobian is near-singular."""


def check_options(method, gravity, parametrisation="zxz") -> None:
    if method not in METHODS:
        raise ValueError(f"method: expected 'twist' or 'paper', got {method!r}")
    count = check_parametrisation(parametrisation)
    if count != 3 and method == "paper":
        raise ValueError(
            f"method='paper' needs three orientation coordinates (eq. (15) inverts ∂Ψ/∂ρ); "
            f"{parametrisation!r} has {count}: use method='twist'"
        )
    check_array("gravity", gravity, ())


def check_states(
    rho, rho_dot, rho_ddot, external_wrench, *, finite=True, parametrisation="zxz"
) -> tuple[int, ...]:
    """Shapes ``(..., m)`` alike for the three rates (m entries of a pose in
    ``parametrisation``, 6 for Z-X-Z); the wrench one or one per state. Returns the batch
    shape."""
    shape = np.shape(rho)
    size = pose_size(parametrisation)
    if shape[-1:] != (size,):
        where = "" if parametrisation == "zxz" else f" for parametrisation {parametrisation!r}"
        raise ValueError(f"rho: expected shape (..., {size}){where}, got {shape}")
    for name, value in [("rho", rho), ("rho_dot", rho_dot), ("rho_ddot", rho_ddot)]:
        check_array(name, value, shape, finite=finite, states=True)
    if external_wrench is not None:
        wrench_shape = np.shape(external_wrench)
        if wrench_shape[-1:] != (6,) or len(wrench_shape) > len(shape):
            raise ValueError(
                "external_wrench: expected (force_world, moment_world) of shape (6,) or "
                f"{shape}, got {wrench_shape}"
            )
        check_array("external_wrench", external_wrench, wrench_shape, finite=finite, states=True)
    return shape[:-1]


#: Largest ``|RᵀR - I|`` entry and ``|det R - 1|`` accepted for a rotation matrix: loose
#: enough for a matrix read from a file printed to 4 decimals, tight enough to refuse a
#: scaled matrix or one that is not a rotation at all.
ROTATION_TOLERANCE = 1e-3


def check_rotation(name: str, R) -> None:
    """Raise ``ValueError`` naming ``name`` unless the concrete ``R`` ``(3, 3)`` is a rotation:
    orthonormal (``RᵀR = I``) and proper (``det R = +1``, not a reflection)."""
    if isinstance(R, jax.core.Tracer):
        return
    R = np.asarray(R, dtype=float)
    error = np.abs(R.T @ R - np.eye(3)).max()
    if error > ROTATION_TOLERANCE:
        raise ValueError(
            f"{name}: not a rotation matrix (max |RᵀR - I| = {error:.3g}, tolerance "
            f"{ROTATION_TOLERANCE:g})"
        )
    det = np.linalg.det(R)
    if abs(det - 1) > ROTATION_TOLERANCE:
        raise ValueError(f"{name}: a reflection, not a rotation (det = {det:.6g})")


_x64_warned = False


def _effective(dtype: np.dtype) -> np.dtype:
    """The dtype JAX computes an array of ``dtype`` in: float64 becomes float32 with x64 off."""
    if dtype == np.float64 and not jax.config.jax_enable_x64:
        return np.dtype(np.float32)
    return dtype


def state_dtype(platform, **named) -> np.dtype:
    """The one floating dtype the states are computed in, after refusing (``ValueError``
    naming the argument) integer, boolean, complex or string arrays and arrays whose float
    dtype differs from the others' or the platform's. Values without a dtype (lists, Python
    numbers) take the platform's dtype. With JAX's x64 off, float64 NumPy inputs are computed
    in float32: warned once per process (near-singular poses need float64)."""
    global _x64_warned
    dtypes = {}
    for name, x in named.items():
        if x is None:
            continue
        if hasattr(x, "dtype"):
            dtype = np.dtype(x.dtype)
            if dtype.kind != "f":
                raise ValueError(f"{name}: expected real floating-point values, got dtype {dtype}")
            if dtype == np.float64 and not jax.config.jax_enable_x64 and not _x64_warned:
                _x64_warned = True
                warnings.warn(
                    f"{name}: float64 input computed in float32, since JAX's x64 mode is off "
                    "(near-singular poses need float64: jax.config.update('jax_enable_x64', "
                    "True) before any computation)",
                    UserWarning,
                    stacklevel=4,
                )
            dtypes[name] = _effective(dtype)
        elif np.asarray(x).dtype.kind not in "iuf":
            raise ValueError(f"{name}: expected real numbers, got {np.asarray(x).dtype} values")
    platform_dtype = np.dtype(platform.base_anchors.dtype)
    for name, dtype in dtypes.items():
        if dtype != platform_dtype:
            raise ValueError(
                f"{name}: dtype {dtype} differs from the platform's {platform_dtype}: mixed "
                "float32 and float64 inputs; convert them to one dtype"
            )
    return platform_dtype


def check_threshold(threshold) -> None:
    check_array("threshold", threshold, (), positive=True)


def as_array(x, dtype=None):
    """``x`` as a JAX or NumPy array for a jitted call: a JAX array of the dtype passes as it
    is and anything else goes through NumPy (``jnp.asarray`` would cost an eager dispatch
    each); the jitted call converts."""
    if isinstance(x, jax.Array) and (dtype is None or x.dtype == dtype):
        return x
    return np.asarray(x, dtype)


def batch_inputs(
    platform,
    rho,
    rho_dot,
    rho_ddot,
    external_wrench,
    gravity,
    method,
    *,
    finite,
    parametrisation="zxz",
):
    """Checked inputs of a batched entry point: ``(rho, rho_dot, rho_ddot, wrench, gravity)``
    as arrays of one dtype (`state_dtype`), the wrench None where absent."""
    check_options(method, gravity, parametrisation)
    check_states(
        rho, rho_dot, rho_ddot, external_wrench, finite=finite, parametrisation=parametrisation
    )
    dtype = state_dtype(
        platform, rho=rho, rho_dot=rho_dot, rho_ddot=rho_ddot, external_wrench=external_wrench
    )
    rho, rho_dot, rho_ddot = (as_array(x, dtype) for x in (rho, rho_dot, rho_ddot))
    wrench = None if external_wrench is None else as_array(external_wrench, dtype)
    return rho, rho_dot, rho_ddot, wrench, as_array(gravity, dtype)


def limits_text(platform, q, reach) -> str:
    """What puts a pose outside the limits, for a message: the legs that cannot reach (``reach``
    bool ``(6,)``), or the readings at coordinates ``q`` and the limits, in their unit."""
    reach = np.asarray(reach)
    if not reach.all():
        legs = ", ".join(str(i + 1) for i in np.flatnonzero(~reach))
        return (
            f"has legs {legs} unable to close their loop (for a crank: the rod too short or too "
            "long to reach the platform anchor)"
        )
    readings = np.asarray(leg_readings(platform, q))
    low, high = (np.asarray(x) for x in actuator_limits(platform))
    unit = platform.actuation.coordinate_unit
    return (
        f"has leg readings {np.round(readings, 4)} {unit}, limits "
        f"[{low.min():g}, {high.max():g}] {unit}"
    )


def warn_if_eager_and_unsafe(platform, q, J, forces, reach) -> None:
    """Eager calls only: unreachable and out-of-stroke poses raise, near-singular ones warn
    with the condition number of ``J``, the matrix the forces were solved with (see
    ``_solve.solved_matrix``)."""
    if not is_concrete(forces, platform):
        return
    force_unit = platform.actuation.force_unit
    readings = np.asarray(leg_readings(platform, q))  # NumPy from here: no eager JAX programs
    low, high = (np.asarray(x) for x in actuator_limits(platform))
    if not (np.all(np.asarray(reach)) and np.all((readings >= low) & (readings <= high))):
        raise ValueError(f"pose outside the stroke limits: it {limits_text(platform, q, reach)}")
    measures = measures_from_twist_jacobian(
        J, characteristic_length(platform), NEAR_SINGULAR_CONDITION
    )
    if bool(measures.near_singular):
        warnings.warn(
            f"near-singular pose: condition number {float(measures.condition_number):.3g} "
            f"(threshold {NEAR_SINGULAR_CONDITION:g}); forces up to "
            f"{float(np.max(np.abs(np.asarray(forces)))):.3g} {force_unit} are amplified by it",
            NearSingularWarning,
            stacklevel=3,
        )
