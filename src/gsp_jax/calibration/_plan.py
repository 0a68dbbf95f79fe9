"""Choosing the poses of a calibration: the reachable set that best identifies the parameters.

Candidates are drawn in a box around a centre pose and kept where the machine can go (every
leg within its stroke, every joint within its cone, the legs clear of each other, the
condition number at most a limit: [`workspace_map`][gsp_jax.workspace_map]'s ``good``). From them a
set of ``n_poses`` is chosen to maximise an observability index of the identification Jacobian
([`OBSERVABILITY_INDICES`][gsp_jax.OBSERVABILITY_INDICES]) at the nominal machine: a greedy
D-optimal start (each pose adding the most to ``log det`` of the information matrix ``J^T J``), then
exchange passes (each chosen pose swapped for the candidate that raises the named index most, among
those that raise the determinant most) until no swap helps. The information matrix is a sum over
poses, so trying a swap costs one symmetric eigenvalue problem.
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_array, check_count
from ..kinematics._kinematics import (
    NEAR_SINGULAR_CONDITION,
    actuator_coordinates,
    characteristic_length,
    leg_vectors_pose,
    sample_poses,
)
from ..platform._platform import Platform, actuator_limits, leg_readings
from ..poses._parametrisations import (
    Parametrisation,
    coordinates_from_rotation,
    pose_size,
    rotation_from_coordinates,
)
from ..sweeps._sweeps import workspace_map
from ._identifiability import gauge_basis, observability_indices
from ._model import OBSERVABILITY_INDICES, CalibrationModel, pose_jacobians

#: Default half-width of the candidates' box in x, y and z, as a fraction of the platform's
#: characteristic length (the RMS radius of its anchors): the stroke and joint limits, not
#: the box, should bound the set.
TRANSLATION_SHARE = 0.5
#: Default half-width of the candidates' box in each orientation coordinate, rad (20°).
ROTATION_HALF_WIDTH = np.deg2rad(20.0)


class CalibrationPlan(NamedTuple):
    """Result of [`plan_calibration`][gsp_jax.plan_calibration].

    Attributes:
        poses: the chosen poses, ``(n_poses, m)`` in ``parametrisation``, m and rad.
        index: the name of the index maximised.
        observability: every [`OBSERVABILITY_INDICES`][gsp_jax.OBSERVABILITY_INDICES] of the chosen
            set.
        random_observability: the same of a random set of as many reachable candidates,
            the baseline the choice is to beat.
        candidates: how many candidates were drawn; ``reachable``: how many of them the
            machine can reach.
    """

    poses: np.ndarray
    index: str
    observability: dict
    random_observability: dict
    candidates: int
    reachable: int

    @property
    def summary(self) -> str:
        chosen, random = self.observability[self.index], self.random_observability[self.index]
        return (
            f"{len(self.poses)} poses chosen from {self.reachable} reachable of "
            f"{self.candidates} candidates; {self.index} {chosen:.4g} (a random set of as many: "
            f"{random:.4g}, {chosen / random if random > 0 else float('inf'):.3g}x)"
        )


def mid_stroke_pose(platform: Platform, parametrisation: Parametrisation = "zxz") -> np.ndarray:
    """The level pose above the base centre whose mean leg reading is mid-stroke, m and rad;
    ``ValueError`` for a platform without stroke limits (the defaults). For coordinates that
    are not lengths (cranks, whose mirrored pairs read ±q and average to mid-range at every
    height), the height whose readings lie nearest their ranges' middles (least squares over
    the range's span; for cranks at q = 0, usually the cranks level), among the heights every
    leg reaches."""
    low, high = (np.asarray(x, float) for x in actuator_limits(platform))
    if np.all(high >= 1e3):
        raise ValueError(
            "the platform has no stroke limits (leg_max is the default) to find its "
            "mid-stroke pose by"
        )
    level = np.asarray(coordinates_from_rotation(np.eye(3), parametrisation))

    def mean_reading(z):
        pose = jnp.asarray(np.concatenate([[0.0, 0.0, z], level]))
        q = actuator_coordinates(platform, pose, parametrisation=parametrisation)
        return float(np.mean(np.asarray(leg_readings(platform, q))))

    target = float(np.mean((low + high) / 2))
    z_low = float(np.max(np.asarray(platform.base_anchors)[:, 2]))
    z_low -= float(np.min(np.asarray(platform.platform_anchors)[:, 2]))
    if not platform.actuation.positive_coordinates:
        return np.concatenate([[0.0, 0.0, _nearest_mid_range(platform, z_low)], level])
    z_high = z_low + 2 * float(np.max(high))
    for _ in range(60):  # bisection: the mean reading grows with the height above the base
        z = (z_low + z_high) / 2
        z_low, z_high = (z, z_high) if mean_reading(z) < target else (z_low, z)
    return np.concatenate([[0.0, 0.0, (z_low + z_high) / 2], level])


def _nearest_mid_range(platform: Platform, z_low: float) -> float:
    """The height above ``z_low`` whose level pose has its readings nearest mid-range (least
    squares, each over its span), among those where every leg reaches: 2,001 heights up to four
    times the anchors' spread, then golden sections about the best."""
    spread = float(np.ptp(np.asarray(platform.base_anchors)) + np.ptp(platform.platform_anchors))
    dtype = jnp.asarray(platform.base_anchors).dtype

    def cost(heights):
        return _mid_range_costs(platform, jnp.asarray(heights, dtype))

    heights = np.linspace(z_low, z_low + 4 * spread, 2001)
    costs = np.asarray(cost(heights))
    if not np.isfinite(costs).any():
        raise ValueError("no level pose above the base centre is reachable by every leg")
    best = int(np.argmin(costs))
    a, b = heights[max(best - 1, 0)], heights[min(best + 1, heights.size - 1)]
    ratio = (np.sqrt(5) - 1) / 2
    for _ in range(40):
        c, d = b - ratio * (b - a), a + ratio * (b - a)
        f = np.asarray(cost([c, d]))
        a, b = (a, d) if f[0] <= f[1] else (c, b)
    return (a + b) / 2


@jax.jit
def _mid_range_costs(platform: Platform, heights):
    """Per height, the level pose's squared readings off mid-range over each span (inf where
    a leg does not reach): one compiled program per platform kind, not one per call."""
    low, high = actuator_limits(platform)

    def cost(z):
        p = jnp.stack([0.0 * z, 0.0 * z, z])
        legs = leg_vectors_pose(platform, p, jnp.eye(3, dtype=heights.dtype))
        q = platform.actuation.coordinates(platform, legs)
        deviation = (leg_readings(platform, q) - (low + high) / 2) / (high - low)
        reached = jnp.all(platform.actuation.reachable(platform, legs))
        return jnp.where(reached, jnp.sum(deviation**2), jnp.inf)

    return jax.vmap(cost)(heights)


def _jacobians(platform, poses, kind, instrument, target, parametrisation) -> np.ndarray:
    """Each pose's identification Jacobian in the gauge-fixed parameters, ``(K, rows,
    n_free)``, at the nominal machine with exact measurements."""
    dtype = jnp.asarray(platform.base_anchors).dtype
    poses = jnp.asarray(poses, dtype)
    n = 48 if instrument else 42
    model = CalibrationModel(
        platform, characteristic_length(platform), jnp.zeros(6, dtype), jnp.asarray(target, dtype)
    )
    q = jax.vmap(lambda r: actuator_coordinates(platform, r, parametrisation=parametrisation))(
        poses
    )
    readings = leg_readings(platform, q)
    if kind == "position":
        R = jax.vmap(lambda c: rotation_from_coordinates(c, parametrisation))(poses[:, 3:])
        measured = poses[:, :3] + R @ jnp.asarray(target, dtype)
        guesses = jnp.concatenate([poses[:, :3], R.reshape(-1, 9)], axis=1)
    else:
        measured, guesses = poses, jnp.zeros((len(poses), 0), dtype)
    theta = jnp.zeros(n, dtype)
    J = pose_jacobians(
        model, theta, measured, readings, guesses, kind=kind, parametrisation=parametrisation
    )
    G, _ = gauge_basis(platform, kind, instrument, target)
    return np.asarray(J) @ G


def _index_of(information: np.ndarray, index: str, residuals: int) -> np.ndarray:
    """The named index of information matrices ``(..., n, n)``."""
    eig = np.clip(np.linalg.eigvalsh(information), 0, None)
    s = np.sqrt(eig)[..., ::-1]
    if index == "determinant":
        with np.errstate(divide="ignore"):
            return np.exp(np.mean(np.log(s), axis=-1)) / np.sqrt(residuals)
    if index == "inverse_condition":
        return s[..., -1] / s[..., 0]
    if index == "min_singular_value":
        return s[..., -1]
    if index == "noise_amplification":
        return s[..., -1] ** 2 / s[..., 0]
    with np.errstate(divide="ignore"):
        return 1 / np.sum(1 / s, axis=-1)


def check_pose_count(
    platform: Platform, n_poses, positions_only: bool, instrument: bool, target_platform=None
) -> None:
    """``ValueError`` naming ``n_poses`` unless that many measurements give at least as many
    equations as the parameters they identify: a position gives 3, a pose 6 (the rows of its
    identification Jacobian), the parameters are the gauge-fixed ones. NumPy only: judged
    before any work."""
    check_count("n_poses", n_poses)
    kind = "position" if positions_only else "pose"
    target = np.zeros(3) if target_platform is None else np.asarray(target_platform, float)
    equations = 3 if positions_only else 6
    parameters = gauge_basis(platform, kind, instrument, target)[0].shape[1]
    if n_poses * equations < parameters:
        raise ValueError(
            f"n_poses: {n_poses} poses give {n_poses * equations} equations ({equations} each) "
            f"for the {parameters} parameters identified: at least "
            f"{-(-parameters // equations)} poses are needed, and several times that to "
            "average the measurement noise"
        )


def plan_calibration(
    platform: Platform,
    n_poses: int,
    *,
    index: str = "noise_amplification",
    center=None,
    translation: float | None = None,
    rotation: float = ROTATION_HALF_WIDTH,
    num_candidates: int = 2000,
    key=None,
    positions_only: bool = False,
    instrument: bool = False,
    target_platform=None,
    parametrisation: Parametrisation = "zxz",
    condition_limit: float = NEAR_SINGULAR_CONDITION,
    max_passes: int = 10,
) -> CalibrationPlan:
    """Choose ``n_poses`` reachable poses that maximise the observability ``index`` of a
    calibration (see the module).

    Args:
        platform: the nominal machine.
        n_poses: how many poses to measure.
        index: one of [`OBSERVABILITY_INDICES`][gsp_jax.OBSERVABILITY_INDICES] (default
            ``noise_amplification``, Nahvi & Hollerbach's O4: the parameters' error bound under
            measurement noise).
        center: the centre of the candidates' box, a pose in ``parametrisation`` (default
            [`mid_stroke_pose`][gsp_jax.mid_stroke_pose]).
        translation: half-width of the box in x, y, z, m (default
            `TRANSLATION_SHARE` of the characteristic length).
        rotation: half-width in each orientation coordinate, rad.
        num_candidates: how many candidates to draw.
        key: a ``jax.random`` key (default ``key(0)``).
        positions_only, instrument, target_platform: the calibration to plan for, as in
            [`calibrate`][gsp_jax.calibrate] (an instrument measuring positions of the target only;
            its frame estimated too).
        parametrisation: of ``center`` and the returned poses.
        condition_limit: the candidates' largest homogenised condition number.
        max_passes: exchange passes at most.
    """
    check_pose_count(platform, n_poses, positions_only, instrument, target_platform)
    kind = "position" if positions_only else "pose"
    target = np.zeros(3) if target_platform is None else np.asarray(target_platform, float)
    if index not in OBSERVABILITY_INDICES:
        raise ValueError(
            f"index: expected one of {', '.join(OBSERVABILITY_INDICES)}, got {index!r}"
        )
    if center is None:
        try:
            center = mid_stroke_pose(platform, parametrisation)
        except ValueError as err:
            raise ValueError(f"center: {err}: give the centre pose") from None
    check_array("center", center, (pose_size(parametrisation),))
    length = float(characteristic_length(platform))
    translation = TRANSLATION_SHARE * length if translation is None else translation
    check_array("translation", translation, (), positive=True)
    check_array("rotation", rotation, (), positive=True)
    key = jax.random.key(0) if key is None else key
    dtype = jnp.asarray(platform.base_anchors).dtype
    candidates = np.asarray(
        sample_poses(
            key,
            num_candidates,
            jnp.asarray(center, dtype),
            translation=translation,
            rotation=rotation,
            parametrisation=parametrisation,
        )
    )
    good = np.asarray(
        workspace_map(
            platform, candidates, parametrisation=parametrisation, condition_limit=condition_limit
        ).good
    )
    reachable = candidates[good]
    if len(reachable) < n_poses:
        raise ValueError(
            f"n_poses: only {len(reachable)} of {num_candidates} candidates are reachable "
            f"(stroke, joints, clearance, condition <= {condition_limit:g}) in the box of "
            f"±{translation:.3g} m and ±{rotation:.3g} rad about the centre "
            f"{np.round(center, 4).tolist()}: draw more, or move or shrink the box"
        )
    J = _jacobians(platform, reachable, kind, instrument, target, parametrisation)
    info = np.einsum("kri,krj->kij", J, J)
    residuals = J.shape[1] * n_poses
    chosen = _greedy_start(info, n_poses)
    chosen = _exchange(J, info, chosen, index, residuals, max_passes)
    rng = np.random.default_rng(int(jax.random.randint(key, (), 0, 2**31 - 1)))
    random_set = rng.choice(len(reachable), n_poses, replace=False)
    return CalibrationPlan(
        poses=reachable[chosen],
        index=index,
        observability=_all_indices(info[chosen].sum(0), residuals),
        random_observability=_all_indices(info[random_set].sum(0), residuals),
        candidates=num_candidates,
        reachable=len(reachable),
    )


def _all_indices(information, residuals) -> dict:
    s = np.sqrt(np.clip(np.linalg.eigvalsh(information), 0, None))
    return observability_indices(s, residuals)


def _greedy_start(info: np.ndarray, n_poses: int) -> np.ndarray:
    """Poses added one at a time, each raising ``log det(sum J^T J + eps I)`` most (the
    ridge ``eps``, a millionth of the mean candidate's trace per parameter, lets a set that
    does not yet see every parameter be compared)."""
    size = info.shape[-1]
    eps = 1e-6 * np.trace(info.mean(0)) / size
    total = eps * np.eye(size)
    chosen: list[int] = []
    for _ in range(n_poses):
        logdet = np.linalg.slogdet(total[None] + info)[1]
        logdet[chosen] = -np.inf
        best = int(np.argmax(logdet))
        chosen.append(best)
        total = total + info[best]
    return np.asarray(chosen)


#: Candidates whose named index is evaluated at each swap: those adding most to the
#: determinant (cheap, by the matrix determinant lemma); the rest are not tried.
SHORTLIST = 64


def _exchange(J, info, chosen, index, residuals, max_passes) -> np.ndarray:
    """Swap each chosen pose for the candidate that raises ``index`` most, pass after pass,
    until no swap helps. Each swap tries the `SHORTLIST` candidates that would raise
    ``det(J^T J)`` most, ranked by ``log det(I + J_c M^-1 J_c^T)``, one small determinant
    each, rather than an eigenvalue problem of every candidate."""
    chosen = chosen.copy()
    total = info[chosen].sum(0)
    size = total.shape[0]
    eps = 1e-6 * np.trace(info.mean(0)) / size
    current = float(_index_of(total, index, residuals))
    for _ in range(max_passes):
        improved = False
        for slot in range(len(chosen)):
            without = total - info[chosen[slot]]
            inverse = np.linalg.inv(without + eps * np.eye(size))
            gain = np.matmul(J @ inverse, np.swapaxes(J, 1, 2))
            gain = np.linalg.slogdet(np.eye(J.shape[1]) + gain)[1]
            gain[chosen] = -np.inf
            shortlist = np.argsort(-gain)[:SHORTLIST]
            values = np.full(len(info), -np.inf)
            values[shortlist] = _index_of(without[None] + info[shortlist], index, residuals)
            values[chosen] = -np.inf
            best = int(np.argmax(values))
            if values[best] > current * (1 + 1e-9):
                chosen[slot], current = best, float(values[best])
                total = without + info[best]
                improved = True
        if not improved:
            break
    return chosen
