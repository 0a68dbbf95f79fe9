"""The calibration's parameter model: the 42 parameters (48 with the instrument frame), the
platform and instrument frame they correct, and the residuals of each pose with their
Jacobians and whitening (jitted), in the order of
[`calibration_parameter_names`][gsp_jax.calibration_parameter_names]."""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..kinematics._kinematics import (
    forward_kinematics,
    leg_vectors_pose,
)
from ..platform._platform import Platform
from ..poses._parametrisations import (
    rotation_from_coordinates,
)
from ..poses._rotations import so3_exp

#: A direction of the parameters is not seen at all when its singular value of the
#: identification Jacobian is below this fraction of the largest (numerically zero).
RANK_RTOL = 1e-8
#: Default of ``max_std``, as a fraction of the platform's characteristic length L: a
#: direction whose standard deviation would exceed it (1 mm on a 0.1 m stage) is told no
#: more by the poses than the drawing's tolerances tell; it is held at the nominal and
#: reported with the unseen ones. Measurement noise in the poses can make a direction that
#: the geometry leaves unseen look seen, weakly: this is what catches it.
MAX_STD_SHARE = 0.01
#: A pose is suspect when one of its (weighted, standardised) residuals is beyond this many
#: standard deviations of a robust estimate of the noise: among 240 Gaussian residuals (40
#: poses) one gets there with a probability of about 1e-4.
SUSPECT_SIGMA = 5.0

#: The names of the observability indices of a pose set (Sun & Hollerbach 2008's O1-O5),
#: from the singular values s_1 >= ... >= s_n of the identification Jacobian, m residuals:
#: ``determinant`` (O1, Borm & Menq 1991) ``(prod s)^(1/n) / sqrt(m)``; ``inverse_condition``
#: (O2) ``s_n / s_1``; ``min_singular_value`` (O3, Nahvi et al. 1994) ``s_n``;
#: ``noise_amplification`` (O4, Nahvi & Hollerbach 1996) ``s_n^2 / s_1``; ``inverse_sum``
#: (O5) ``1 / sum(1 / s_i)``. Larger is better for all.
OBSERVABILITY_INDICES = (
    "determinant",
    "inverse_condition",
    "min_singular_value",
    "noise_amplification",
    "inverse_sum",
)


def calibration_parameter_names(instrument: bool = False) -> tuple[str, ...]:
    """Names of the calibration parameters in order: ``A1.x .. A6.z``, ``B1.x .. B6.z``,
    ``offset1 .. offset6`` and with the ``instrument`` its ``x, y, z, rx, ry, rz``."""
    names = [f"{a}{i + 1}.{c}" for a in "AB" for i in range(6) for c in "xyz"]
    names += [f"offset{i + 1}" for i in range(6)]
    if instrument:
        names += [f"instrument.{c}" for c in ("x", "y", "z", "rx", "ry", "rz")]
    return tuple(names)


class CalibrationModel(NamedTuple):
    """What a residual needs beside the parameters: a pytree of arrays (no options)."""

    nominal: Platform
    length: jnp.ndarray  # L, m: scales the instrument's rotation to metres
    instrument_guess: jnp.ndarray  # (6,): t (m) and r (rad) of the guess
    target_platform: jnp.ndarray  # (3,), m


def corrected_platform(nominal: Platform, delta) -> Platform:
    """``nominal`` with the corrections ``delta`` (m) of its anchors and offsets, in the
    order of [`calibration_parameter_names`][gsp_jax.calibration_parameter_names] (those beyond 42
    are ignored)."""
    return nominal.replace(
        base_anchors=nominal.base_anchors + delta[:18].reshape(6, 3),
        platform_anchors=nominal.platform_anchors + delta[18:36].reshape(6, 3),
        leg_offsets=nominal.leg_offsets + delta[36:42],
    )


def corrected(model: CalibrationModel, theta):
    """The platform and the instrument frame ``(t, R_world_instrument)`` of the parameters
    ``theta`` (corrections from the nominal, metres: the offsets times the actuator's lever,
    `Actuation.coordinate_lever` (1 for lengths; a crank's length: the arc its tip moves), the
    instrument's rotation times L), so that every parameter of the identification, and the
    bound on its standard deviation, is a length."""
    nominal = model.nominal
    lever = nominal.actuation.coordinate_lever(nominal)
    platform = corrected_platform(nominal, theta[:42].at[36:42].set(theta[36:42] / lever))
    guess = model.instrument_guess
    if theta.shape[0] == 42:
        return platform, guess[:3], so3_exp(guess[3:])
    t = guess[:3] + theta[42:45]
    R_world_instrument = so3_exp(theta[45:48] / model.length) @ so3_exp(guess[3:])
    return platform, t, R_world_instrument


def pose_residual(model, theta, measured, readings, guess, *, parametrisation):
    """Predicted minus logged leg readings at one measured pose (instrument frame), m, (6,)."""
    platform, t, R_world_instrument = corrected(model, theta)
    p_world = t + R_world_instrument @ measured[:3]
    R_world_platform = R_world_instrument @ rotation_from_coordinates(measured[3:], parametrisation)
    legs_world = leg_vectors_pose(platform, p_world, R_world_platform)
    actuation = platform.actuation
    return actuation.readings(platform, actuation.coordinates(platform, legs_world)) - readings


def position_residual(model, theta, measured, readings, guess, *, parametrisation):
    """The target's position by forward kinematics from the readings minus the measured
    position (both in the world frame), m, (3,). ``guess``: the pose ``(p, R.ravel())`` that
    starts the Newton iteration."""
    platform, t, R_world_instrument = corrected(model, theta)
    q = platform.actuation.from_readings(platform, readings)
    fk = forward_kinematics(platform, q, guess, parametrisation="matrix")
    predicted = fk.position + fk.rotation @ model.target_platform
    return predicted - (t + R_world_instrument @ measured)


def _residual_fn(kind: str, parametrisation: str):
    one = pose_residual if kind == "pose" else position_residual
    return partial(one, parametrisation=parametrisation)


@partial(jax.jit, static_argnames=("kind", "parametrisation"))
def residuals(model, theta, measured, readings, guesses, *, kind, parametrisation):
    """Residuals of every pose, ``(K, 6)`` or ``(K, 3)``, m."""
    one = _residual_fn(kind, parametrisation)
    return jax.vmap(one, in_axes=(None, None, 0, 0, 0))(model, theta, measured, readings, guesses)


@partial(jax.jit, static_argnames=("kind", "parametrisation"))
def pose_jacobians(model, theta, measured, readings, guesses, *, kind, parametrisation):
    """Each pose's identification Jacobian ∂residual/∂theta (jacfwd), ``(K, 6 or 3, n)``."""
    one = _residual_fn(kind, parametrisation)
    jac = jax.jacfwd(one, argnums=1)
    return jax.vmap(jac, in_axes=(None, None, 0, 0, 0))(model, theta, measured, readings, guesses)


@partial(jax.jit, static_argnames=("kind", "parametrisation"))
def whitening(model, theta, measured, readings, guesses, noise, *, kind, parametrisation):
    """Per pose, ``W = L^-1`` with ``L L^T`` the covariance of its residuals from the noise
    of the readings and of the measured coordinates (``noise``: the standard deviation of
    each, ``(6 + size,)``; first order: ``C = J_q diag(σ_q²) J_q^T + J_m diag(σ_m²)
    J_m^T``), ``(K, rows, rows)``: ``W r`` has unit covariance."""
    one = _residual_fn(kind, parametrisation)
    jac = jax.jacfwd(one, argnums=(2, 3))

    def of_pose(measured, readings, guess):
        J_measured, J_readings = jac(model, theta, measured, readings, guess)
        sigma_q, sigma_m = noise[:6], noise[6:]
        C = (J_readings * sigma_q[None, :] ** 2) @ J_readings.T
        C = C + (J_measured * sigma_m[None, :] ** 2) @ J_measured.T
        L = jnp.linalg.cholesky(C)
        return jax.scipy.linalg.solve_triangular(L, jnp.eye(C.shape[0], dtype=C.dtype), lower=True)

    return jax.vmap(of_pose)(measured, readings, guesses)
