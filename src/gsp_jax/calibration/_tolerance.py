"""Tolerance analysis: where the machine as built goes when the controller commands a pose.

The controller turns a pose into leg readings with the nominal geometry (``q_nominal +
leg_offsets``). A machine whose anchors and encoder offsets are off by ``delta`` (the 42
parameters of [`calibration_parameter_names`][gsp_jax.calibration_parameter_names]: A_i, B_i,
offsets) reaches the pose where its own
legs, ``reading - (offset + delta_offset)`` long, close the loop Ψ = 0. To first order the
pose error is ``S delta`` with ``S = -J_twist^-1 ∂Ψ/∂delta`` (the implicit function theorem
on Ψ, as in forward kinematics' derivative): a twist ``(dp_world, dtheta_body)``, m and rad.

Tolerances are half-widths: every anchor coordinate within ``±anchor_tol`` of the drawing,
every encoder offset within ``±leg_tol``. From ``S``:

- **worst case**, per coordinate: ``sum_j |S_kj| tol_j`` (exact for the linear model); of the
  position error's length: the largest ``|S_p delta|`` over the corners of the tolerance box
  that an ascent from many directions reaches (a corner actually attained, so never above
  the true worst case of the linear model, and within the exact one by the spread of the
  starts);
- **RMS**, each parameter uniform within its tolerance (variance ``tol^2 / 3``, independent):
  ``sqrt(trace(S_p Σ S_p^T))``.

The forces change too: [`tolerance_map`][gsp_jax.tolerance_map] gives the worst case, over the
anchor tolerances, of each leg's force change at rest at the commanded pose (the as-built geometry
at the nominal pose: the pose error's own effect on the forces is second order).
[`tolerance_monte_carlo`][gsp_jax.tolerance_monte_carlo] checks all of it on the full nonlinear
model.
"""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_array, check_count
from ..forces._forces import actuator_forces
from ..forces._loads import STANDARD_GRAVITY
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
    actuator_coordinates,
    actuator_coordinates_pose,
    characteristic_length,
    forward_kinematics,
    leg_vectors_pose,
    singularity_measures,
    split_pose,
    twist_jacobian_pose,
)
from ..legs._legs import Legs
from ..platform._platform import Platform, actuator_limits, leg_readings
from ..platform._plausible import tolerance_beyond
from ..poses._parametrisations import Parametrisation, coordinates_from_rotation, pose_size
from ._model import corrected_platform
from ._plan import TRANSLATION_SHARE, mid_stroke_pose


def pose_sensitivity(
    platform: Platform, rho, *, parametrisation: Parametrisation = "zxz"
) -> jnp.ndarray:
    """``S``: the pose error per unit error of each parameter, at the commanded pose ``rho``.

    Args:
        platform: the nominal machine.
        rho: the commanded pose in ``parametrisation``, m and rad, ``(m,)``. One pose; batch
            with vmap.

    Returns:
        ``(6, 42)``: rows ``(dp_world, dtheta_body)`` (m, rad), columns the parameters of
        [`calibration_parameter_names`][gsp_jax.calibration_parameter_names] (A1.x .. B6.z,
        offset1..6), per metre.
    """
    p_world, R_world_platform = split_pose(rho, parametrisation)
    q = actuator_coordinates_pose(platform, p_world, R_world_platform)
    readings = platform.actuation.readings(platform, q)  # what the controller commands

    def psi_of(delta):
        # The machine as built, at the commanded readings: its Ψ through its actuation.
        built = corrected_platform(platform, delta)
        legs = leg_vectors_pose(built, p_world, R_world_platform)
        return built.actuation.psi(built, built.actuation.from_readings(built, readings), legs)

    dpsi = jax.jacfwd(psi_of)(jnp.zeros(42, q.dtype))
    return -jnp.linalg.solve(twist_jacobian_pose(platform, p_world, R_world_platform), dpsi)


def tolerances(anchor_tol, leg_tol) -> np.ndarray:
    """The 42 half-widths: ``anchor_tol`` for every anchor coordinate (a number, m, or
    ``(12, 3)``: base anchors then platform anchors), ``leg_tol`` for every offset (a number
    or six, m); ``ValueError`` naming the argument for a negative or non-finite one."""
    anchors = np.asarray(anchor_tol, float)
    anchors = np.full((12, 3), anchors) if anchors.ndim == 0 else anchors
    legs = np.asarray(leg_tol, float)
    legs = np.full(6, legs) if legs.ndim == 0 else legs
    for name, value, shape in [("anchor_tol", anchors, (12, 3)), ("leg_tol", legs, (6,))]:
        check_array(name, value, shape)
        if np.any(value < 0):
            raise ValueError(f"{name}: tolerances are half-widths >= 0, got {value.min():g}")
    return np.concatenate([anchors.ravel(), legs])


class ToleranceMap(NamedTuple):
    """Result of [`tolerance_map`][gsp_jax.tolerance_map], each field over the poses' batch shape
    ``(...)``.

    Attributes:
        worst_position, worst_rotation: worst case of each coordinate of the pose error,
            ``(..., 3)``: ``dp_world`` in m, ``dtheta_body`` in rad.
        worst_position_error: worst case of the position error's length, m.
        rms_position_error: its RMS, m (parameters uniform within their tolerances).
        worst_rotation_error, rms_rotation_error: the same of the rotation, rad.
        worst_force_change: the largest worst-case change of a leg's force at rest, N, over
            the anchor tolerances.
        condition_number: the homogenised condition number of the pose
            ([`singularity_measures`][gsp_jax.singularity_measures]).
        near_singular: above the threshold: the first-order errors there are not to be
            trusted (they grow without bound at the singularity).
        within_stroke: every leg reading within ``[leg_min, leg_max]``.
        sensitivity: ``S`` of every pose, ``(..., 6, 42)``.
        force_sensitivity: the leg forces' derivative by the 36 anchor coordinates at rest,
            N/m, ``(..., 6, 36)``.
    """

    worst_position: np.ndarray
    worst_rotation: np.ndarray
    worst_position_error: np.ndarray
    rms_position_error: np.ndarray
    worst_rotation_error: np.ndarray
    rms_rotation_error: np.ndarray
    worst_force_change: np.ndarray
    condition_number: np.ndarray
    near_singular: np.ndarray
    within_stroke: np.ndarray
    sensitivity: np.ndarray
    force_sensitivity: np.ndarray

    @property
    def summary(self) -> str:
        """The largest errors over the poses that are not near-singular, and how many are."""
        regular = ~np.asarray(self.near_singular)
        count = self.near_singular.size
        if not np.any(regular):
            return f"Tolerance map: {count} poses, every one near-singular: no errors to trust"

        def top(x):
            return float(np.max(np.asarray(x)[regular]))

        text = (
            f"Tolerance map: {count} poses; position error worst case "
            f"{top(self.worst_position_error) * 1e6:.4g} µm (RMS up to "
            f"{top(self.rms_position_error) * 1e6:.4g} µm), rotation worst case "
            f"{top(self.worst_rotation_error) * 1e6:.4g} µrad (RMS up to "
            f"{top(self.rms_rotation_error) * 1e6:.4g} µrad); leg force change at rest up "
            f"to {top(self.worst_force_change):.4g} N"
        )
        if not np.all(regular):
            text += (
                f"\n  {int(np.sum(~regular))} near-singular pose(s) left out of these maxima: "
                "there the first-order errors are not to be trusted"
            )
        return text


#: Starting directions of the worst-case ascent: this many spread over a half sphere (the
#: length's worst case is the same for u and -u), besides the axes and singular vectors.
ASCENT_STARTS = 64


def _half_sphere(n: int) -> np.ndarray:
    """``n`` unit vectors spread evenly over the half sphere z >= 0 (a Fibonacci lattice),
    ``(3, n)``."""
    k = np.arange(n) + 0.5
    z = k / n
    ring = np.sqrt(1 - z**2)
    turn = np.pi * (1 + 5**0.5) * k
    return np.stack([ring * np.cos(turn), ring * np.sin(turn), z])


def worst_length(S: np.ndarray, tol: np.ndarray, iterations: int = 20) -> np.ndarray:
    """The largest ``|S delta|`` over the corners ``delta = ±tol`` reached by ascent, for
    ``S`` ``(..., 3, n)``: from `ASCENT_STARTS` directions, the axes and the left
    singular vectors, each ``delta = tol sign(S^T u)``, ``u = S delta / |S delta|``, which
    never decreases ``|S delta|``; the best corner found."""
    scaled = S * tol
    U = np.linalg.svd(scaled)[0]  # (..., 3, 3)
    fixed = np.concatenate([np.eye(3), _half_sphere(ASCENT_STARTS)], axis=-1)
    u = np.concatenate([np.broadcast_to(fixed, U.shape[:-1] + fixed.shape[-1:]), U], axis=-1)
    for _ in range(iterations):  # every start at once: u is (..., 3, starts)
        signs = np.sign(np.einsum("...rk,...rn->...nk", u, scaled))
        signs[signs == 0] = 1
        x = np.einsum("...rn,...nk->...rk", scaled, signs)
        norm = np.linalg.norm(x, axis=-2)
        u = x / np.where(norm > 0, norm, 1)[..., None, :]
    return np.max(norm, axis=-1)


@partial(jax.jit, static_argnames=("parametrisation",))
def _pose_figures(platform, poses, wrench, gravity, legs, *, parametrisation):
    """Per pose, in one program: ``S`` (6, 42), the forces' derivative by the anchors
    (6, 36), the condition number and the leg readings (6,)."""

    def forces_of(delta, rho):
        built = corrected_platform(platform, jnp.concatenate([delta, jnp.zeros(6, delta.dtype)]))
        zeros = jnp.zeros_like(rho)
        return actuator_forces(
            built,
            rho,
            zeros,
            zeros,
            external_wrench=wrench,
            gravity=gravity,
            legs=legs,
            parametrisation=parametrisation,
        )

    def one(rho):
        options = dict(parametrisation=parametrisation)
        S = pose_sensitivity(platform, rho, **options)
        dQ = jax.jacfwd(forces_of)(jnp.zeros(36, rho.dtype), rho)
        condition = singularity_measures(platform, rho, **options).condition_number
        readings = leg_readings(platform, actuator_coordinates(platform, rho, **options))
        return S, dQ, condition, readings

    return jax.vmap(one)(poses)


def default_tolerance_grid(platform: Platform, parametrisation: Parametrisation = "zxz"):
    """``(x_range, y_range, z)`` of a default position map for
    [`tolerance_map`][gsp_jax.tolerance_map] ([`plane_grid`][gsp_jax.plane_grid]'s arguments): level
    at the mid-stroke height, x and y within ± half the anchor radius (the calibration planner's
    box); ``ValueError`` for a platform without stroke limits."""
    half = TRANSLATION_SHARE * float(characteristic_length(platform))
    z = float(mid_stroke_pose(platform, parametrisation)[2])
    return (-half, half), (-half, half), z


def tolerance_map(
    platform: Platform,
    poses,
    *,
    anchor_tol,
    leg_tol,
    parametrisation: Parametrisation = "zxz",
    external_wrench=None,
    gravity: float = STANDARD_GRAVITY,
    legs: Legs | None = None,
    threshold: float = NEAR_SINGULAR_CONDITION,
) -> ToleranceMap:
    """The worst-case and RMS pose error at each commanded pose ``(..., m)`` given the
    anchors' and encoders' tolerances (see the module and `tolerances`), and the
    worst-case change of the leg forces at rest (gravity, ``external_wrench`` at P in the
    world frame, the ``legs``' weight). Poses whose condition number exceeds ``threshold``
    are flagged ``near_singular``. Tolerances beyond 5 % of the machine's size (``anchor_tol``) or
    of the stroke (``leg_tol``; 0.1 rad for cranks) are refused: a first-order model means
    nothing there, and they were most likely typed in another unit."""
    check_array("poses", poses, (-1,) * (np.ndim(poses) - 1) + (pose_size(parametrisation),))
    tol = tolerances(anchor_tol, leg_tol)
    judged = [("anchor_tol", anchor_tol, "length"), ("leg_tol", leg_tol, "reading")]
    for name, value, kind in judged:
        beyond = tolerance_beyond(platform, value, kind)
        if beyond is not None:
            raise ValueError(f"{name}: {beyond}")
    poses = np.asarray(poses)
    shape = poses.shape[:-1]
    dtype = jnp.asarray(platform.base_anchors).dtype
    flat = jnp.asarray(poses.reshape(-1, poses.shape[-1]), dtype)
    wrench = None if external_wrench is None else jnp.asarray(external_wrench, dtype)
    figures = _pose_figures(platform, flat, wrench, gravity, legs, parametrisation=parametrisation)
    S, dQ, condition, readings = (np.asarray(x) for x in figures)
    low, high = (np.asarray(x) for x in actuator_limits(platform))
    variance = tol**2 / 3
    worst = np.abs(S) @ tol
    rms = np.sqrt(np.einsum("krn,n->kr", S**2, variance))
    result = ToleranceMap(
        worst_position=worst[:, :3],
        worst_rotation=worst[:, 3:],
        worst_position_error=worst_length(S[:, :3], tol),
        rms_position_error=np.linalg.norm(rms[:, :3], axis=-1),
        worst_rotation_error=worst_length(S[:, 3:], tol),
        rms_rotation_error=np.linalg.norm(rms[:, 3:], axis=-1),
        worst_force_change=np.max(np.abs(dQ) @ tol[:36], axis=-1),
        condition_number=condition,
        near_singular=~(condition <= threshold),
        within_stroke=np.all((readings >= low) & (readings <= high), axis=-1),
        sensitivity=S,
        force_sensitivity=dQ,
    )
    return ToleranceMap(*(np.reshape(x, shape + x.shape[1:]) for x in result))


class MonteCarloErrors(NamedTuple):
    """Result of [`tolerance_monte_carlo`][gsp_jax.tolerance_monte_carlo]: per sample and pose,
    ``(S, ...)``.

    Attributes:
        position_error: length of the position error, m.
        rotation_error: angle of the orientation error, rad.
        converged: forward kinematics of the as-built machine converged.
    """

    position_error: np.ndarray
    rotation_error: np.ndarray
    converged: np.ndarray


@partial(jax.jit, static_argnames=("parametrisation",))
def _monte_carlo(platform, poses, deltas, *, parametrisation):
    def one(delta, rho):
        p_nominal, R_nominal = split_pose(rho, parametrisation)
        q = actuator_coordinates_pose(platform, p_nominal, R_nominal)
        readings = platform.actuation.readings(platform, q)
        built = corrected_platform(platform, delta)
        start = jnp.concatenate([p_nominal, R_nominal.ravel()])
        q_built = built.actuation.from_readings(built, readings)
        fk = forward_kinematics(built, q_built, start, parametrisation="matrix")
        turn = coordinates_from_rotation(R_nominal.T @ fk.rotation, "rotvec")
        return jnp.linalg.norm(fk.position - p_nominal), jnp.linalg.norm(turn), fk.converged

    over_poses = jax.vmap(one, in_axes=(None, 0))
    return jax.vmap(over_poses, in_axes=(0, None))(deltas, poses)


def tolerance_monte_carlo(
    platform: Platform,
    poses,
    *,
    anchor_tol,
    leg_tol,
    num_samples: int = 1000,
    key=None,
    parametrisation: Parametrisation = "zxz",
) -> MonteCarloErrors:
    """Pose errors of ``num_samples`` machines drawn within the tolerances (every parameter
    uniform within ±its tolerance, independently), each by forward kinematics on the full
    nonlinear model from the readings the nominal controller commands at ``poses`` ``(...,
    m)``: the check of [`tolerance_map`][gsp_jax.tolerance_map]'s linear analysis."""
    check_count("num_samples", num_samples)
    tol = tolerances(anchor_tol, leg_tol)
    key = jax.random.key(0) if key is None else key
    poses = np.asarray(poses)
    dtype = jnp.asarray(platform.base_anchors).dtype
    deltas = jnp.asarray(tol, dtype)[None, :] * jax.random.uniform(
        key, (num_samples, 42), dtype, -1, 1
    )
    flat = jnp.asarray(poses.reshape(-1, poses.shape[-1]), dtype)
    out = _monte_carlo(platform, flat, deltas, parametrisation=parametrisation)
    shape = (num_samples, *poses.shape[:-1])
    return MonteCarloErrors(*(np.asarray(x).reshape(shape) for x in out))
