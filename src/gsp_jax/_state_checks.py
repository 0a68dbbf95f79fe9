"""Checks of the states handed to the force entry points: shapes and options always (they are
static), values when concrete, and for eager single-state calls the pose itself (stroke limits
raise, a near-singular pose warns with its condition number)."""

import warnings

import jax
import jax.numpy as jnp
import numpy as np

from ._checks import check_array
from ._kinematics import (
    NEAR_SINGULAR_CONDITION,
    characteristic_length,
    measures_from_twist_jacobian,
)
from ._solve import METHODS


class NearSingularWarning(UserWarning):
    """Forces computed at a pose whose twist Jacobian is near-singular."""


def check_options(method, gravity) -> None:
    if method not in METHODS:
        raise ValueError(f"method: expected 'twist' or 'paper', got {method!r}")
    check_array("gravity", gravity, ())


def check_states(rho, rho_dot, rho_ddot, external_wrench, *, finite=True) -> tuple[int, ...]:
    """Shapes ``(..., 6)`` alike for the three rates; the wrench one or one per state. Returns
    the batch shape."""
    shape = np.shape(rho)
    if shape[-1:] != (6,):
        raise ValueError(f"rho: expected shape (..., 6), got {shape}")
    for name, value in [("rho", rho), ("rho_dot", rho_dot), ("rho_ddot", rho_ddot)]:
        check_array(name, value, shape, finite=finite)
    if external_wrench is not None:
        wrench_shape = np.shape(external_wrench)
        if wrench_shape[-1:] != (6,) or len(wrench_shape) > len(shape):
            raise ValueError(
                "external_wrench: expected (force_world, moment_world) of shape (6,) or "
                f"{shape}, got {wrench_shape}"
            )
        check_array("external_wrench", external_wrench, wrench_shape, finite=finite)
    return shape[:-1]


def as_array(x, dtype=None):
    """``x`` as a JAX or NumPy array for a jitted call: a JAX array of the dtype passes as it
    is and anything else goes through NumPy (``jnp.asarray`` would cost an eager dispatch
    each); the jitted call converts."""
    if isinstance(x, jax.Array) and (dtype is None or x.dtype == dtype):
        return x
    return np.asarray(x, dtype)


def batch_inputs(rho, rho_dot, rho_ddot, external_wrench, gravity, method, *, finite):
    """Checked inputs of a batched entry point: ``(rho, rho_dot, rho_ddot, wrench, gravity)``
    as arrays, the wrench None where absent, gravity of the states' dtype."""
    check_options(method, gravity)
    check_states(rho, rho_dot, rho_ddot, external_wrench, finite=finite)
    rho = as_array(rho)
    dtype = rho.dtype
    wrench = None if external_wrench is None else as_array(external_wrench, dtype)
    return rho, as_array(rho_dot), as_array(rho_ddot), wrench, as_array(gravity, dtype)


def warn_if_eager_and_unsafe(platform, q, J, forces) -> None:
    """Eager calls only: out-of-stroke poses raise, near-singular ones warn with the number."""
    if isinstance(forces, jax.core.Tracer) or any(
        isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(platform)
    ):
        return
    q = np.asarray(q)
    low, high = np.asarray(platform.leg_min), np.asarray(platform.leg_max)
    if np.any((q < low) | (q > high)):
        raise ValueError(
            f"pose outside the stroke limits: leg lengths {np.round(q, 4)} m, "
            f"limits [{low.min():g}, {high.max():g}] m"
        )
    measures = measures_from_twist_jacobian(
        J, jnp.asarray(q), characteristic_length(platform), NEAR_SINGULAR_CONDITION
    )
    if bool(measures.near_singular):
        warnings.warn(
            f"near-singular pose: condition number {float(measures.condition_number):.3g} "
            f"(threshold {NEAR_SINGULAR_CONDITION:g}); forces up to "
            f"{float(np.max(np.abs(np.asarray(forces)))):.3g} N are amplified by it",
            NearSingularWarning,
            stacklevel=3,
        )
