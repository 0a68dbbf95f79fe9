"""The nearest reachable pose: a commanded pose the machine cannot reach, clamped back towards
its home pose, then slid along the edge of the reachable set to the pose nearest the command.

The way back is the straight path from home to the commanded pose, ``p(t) = p_h + t (p - p_h)``
and ``R(t) = R_h exp(t w)`` with ``w`` the rotation vector of ``R_hᵀ R`` (world frame, the
platform frame's turn): the geodesic of the metric ``|Δp|² + ℓ² |Δφ|²``. A scan of the path
finds the first sample beyond reach; bisection between it and the last reachable one then
finds the edge to 2⁻³² of the sample step, every margin at least √eps (of the dtype) inside
it: the pose of the reachable stretch from home nearest the command along that path, no
farther than any reachable point of the path.

A pose off the path can be nearer still. From the path's edge, ``refine`` steps slide along the
edge towards the command in the chart ``y = (Δp, ℓ Δφ)`` of the command (``R = exp(Δφ) R_c``,
world frame), where the metric is ``|y|²``: each step moves along the command's direction with
its part along the binding check's normal (the gradient of the least margin, ``jax.grad``)
removed, takes a Newton step back inside along that normal, and is kept only where every check
passes and the pose is nearer (else the step shrinks fourfold; after a kept one it doubles, at
most the whole way). Every kept pose passes every check, and none is farther than the path's
edge; on a smooth edge the steps converge to the nearest pose there (the distance's gradient
along the normal), at a corner of two checks more slowly. Fixed iteration counts: jit-able and
batched.
"""

import itertools
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from .._checks import check_array
from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION, characteristic_length
from ..platform._platform import Platform
from ..poses._parametrisations import (
    Parametrisation,
    coordinates_from_rotation,
    pose_size,
    rotation_from_coordinates,
)
from ..poses._rotations import so3_exp
from ._checks import (
    CHECKS,
    check_margin,
    padded,
    pose_check_items,
    pose_check_margins,
    reachable_stretch,
)
from ._home import home_pose

#: Status codes of `NearestPoses.status`.
STATUSES = ("ok", "clamped", "failed")
#: Samples of the path's scan and bisection steps after it.
SCAN_SAMPLES, BISECTIONS = 33, 32
#: Steps along the edge after the path's clamp (``refine``'s default).
REFINE_STEPS = 12


class NearestPoses(NamedTuple):
    """Result of [`nearest_reachable`][gsp_jax.nearest_reachable] (over the poses' batch shape).

    Attributes:
        poses: the nearest reachable poses, ``(..., m)`` in the input's parametrisation; a
            reachable pose comes back unchanged.
        status: 0 ``ok`` (reachable as commanded), 1 ``clamped``, 2 ``failed`` (home itself
            fails the checks: the pose comes back unchanged), ``(...)``.
        fraction: how far along the way from home its edge lies (where the slide along the
            edge starts; the result itself is off that way once it slides), 1 for ``ok``,
            ``(...)``.
        limited_by: the index in `CHECKS` of the check that binds: at the result (its least
            margin) when it slid, just beyond the way's edge with ``refine=0``, home's failing
            check for ``failed``; -1 for ``ok``, ``(...)``.
        distance: from the command, ``sqrt(|Δp|² + ℓ²|Δφ|²)``, m (0 for ``ok``), ``(...)``;
            ``path_distance`` that of the path's edge before the slide along it.
    """

    poses: Array
    status: Array
    fraction: Array
    limited_by: Array
    distance: Array
    path_distance: Array

    @property
    def status_names(self) -> np.ndarray:
        return np.array(STATUSES, object)[np.asarray(self.status)]

    @property
    def limited_by_names(self) -> np.ndarray:
        names = np.array(("", *CHECKS), object)
        return names[np.asarray(self.limited_by) + 1]


#: The least margins each step linearises (the checks' items nearest their edge), and every
#: subset of them, for the exact least-norm point of their half-spaces.
ACTIVE = 6
RESTORE = 2
_SUBSETS = np.array(list(itertools.product((0.0, 1.0), repeat=ACTIVE)))


def _least_norm(A, b):
    """The least-norm ``x`` with ``A x >= b`` (``A`` ``(ACTIVE, 6)``): every subset's equality
    solution, the least one satisfying its multipliers' signs and every half-space (NaN where
    none does)."""
    gram = A @ A.T
    scale = jnp.trace(gram) / ACTIVE + jnp.finfo(A.dtype).tiny
    masks = jnp.asarray(_SUBSETS, A.dtype)

    def solve(mask):
        outer = mask[:, None] * mask[None, :]
        system = outer * gram + jnp.diag(1 - mask) * scale + 1e-12 * scale * jnp.eye(ACTIVE)
        mu = mask * jnp.linalg.solve(system, mask * b)
        x = A.T @ mu
        slack = 1e-9 * (jnp.max(jnp.abs(b)) + jnp.sqrt(scale) * jnp.linalg.norm(x))
        valid = jnp.all(mu >= -slack) & jnp.all(A @ x >= b - slack)
        return x, jnp.where(valid, x @ x, jnp.inf)

    xs, norms = jax.vmap(solve)(masks)
    best = jnp.argmin(norms)
    return jnp.where(jnp.isfinite(norms[best]), xs[best], jnp.nan)


def _slide(items_of, y, floor, steps):
    """``steps`` steps along the edge from ``y`` (every item >= ``floor``) towards 0 (see the
    module): a pose no farther and still inside."""
    target = 2 * floor

    def step(_, state):
        y, c, alpha = state
        G = jax.jacfwd(items_of)(y)
        _, near = jax.lax.top_k(-c, ACTIVE)
        A = G[near]
        x = _least_norm(A, target - c[near] + A @ y)  # the linearised edge's nearest point
        trial = y + alpha * (x - y)
        c_trial = items_of(trial)
        for _ in range(RESTORE):  # back inside: Newton steps with the step's gradients
            _, near = jax.lax.top_k(-c_trial, ACTIVE)
            trial = trial + _least_norm(G[near], jnp.maximum(target - c_trial[near], 0.0))
            c_trial = items_of(trial)
        kept = (trial @ trial < y @ y) & jnp.all(c_trial >= floor)
        y, c = jnp.where(kept, trial, y), jnp.where(kept, c_trial, c)
        alpha = jnp.where(kept, jnp.minimum(2 * alpha, 1.0), alpha / 4)
        return y, c, alpha

    state = (y, items_of(y), jnp.ones((), y.dtype))
    return jax.lax.fori_loop(0, steps, step, state)[0]


def _nearest_one(platform, target, home, threshold, margin, parametrisation, refine):
    p_h, R_h = home[:3], rotation_from_coordinates(home[3:], parametrisation)
    p_t, R_t = target[:3], rotation_from_coordinates(target[3:], parametrisation)
    length = characteristic_length(platform)
    turn = coordinates_from_rotation(R_h.T @ R_t, "rotvec")

    def margins_at(t):
        return pose_check_margins(
            platform, p_h + t * (p_t - p_h), R_h @ so3_exp(t * turn), threshold, margin
        )

    # Inside by √eps, not on the edge: the result is written back in ``parametrisation`` and
    # checked again from there, and that round trip moves an edge pose by rounding.
    inside = jnp.sqrt(jnp.finfo(target.dtype).eps)

    def ok(t, floor=inside):
        return jnp.all(margins_at(t) >= floor)

    one = jnp.ones((), target.dtype)
    low, high, oks = reachable_stretch(ok, one, SCAN_SAMPLES, BISECTIONS)
    target_ok, home_ok = ok(one, 0.0), oks[0]
    status = jnp.where(target_ok, 0, jnp.where(home_ok, 1, 2))
    fraction = jnp.where(target_ok, 1.0, jnp.where(home_ok, low, 0.0))
    R = R_h @ so3_exp(fraction * turn)

    def pose_of(y):  # the command's chart: y = (Δp, ℓ Δφ), R = exp(Δφ) R_t
        return p_t + y[:3], so3_exp(y[3:] / length) @ R_t

    def margins_of(y):
        return pose_check_margins(platform, *pose_of(y), threshold, margin)

    def items_of(y):
        return jnp.concatenate(pose_check_items(platform, *pose_of(y), threshold, margin))

    on_path = jnp.concatenate(
        [
            p_h + fraction * (p_t - p_h) - p_t,
            length * coordinates_from_rotation(R @ R_t.T, "rotvec"),
        ]
    )
    y = _slide(items_of, on_path, inside, refine) if refine else on_path
    y = jnp.where(status == 1, y, on_path)  # only a clamped pose slides
    p, R = pose_of(y)
    clamped = jnp.concatenate([p, coordinates_from_rotation(R, parametrisation, target[3:])])
    pose = jnp.where(status == 1, clamped, target)
    edge = jnp.argmin(margins_of(y)) if refine else jnp.argmin(margins_at(high))
    binding = jnp.where(status == 2, jnp.argmin(margins_at(jnp.zeros_like(one))), edge)
    moved = status == 1
    distance = jnp.where(moved, jnp.linalg.norm(y), 0.0)
    path_distance = jnp.where(moved, jnp.linalg.norm(on_path), 0.0)
    return pose, status, fraction, jnp.where(status == 0, -1, binding), distance, path_distance


@partial(jax.jit, static_argnames=("parametrisation", "refine"))
def _nearest(platform, poses, home, threshold, margin, parametrisation, refine):
    one = partial(_nearest_one, parametrisation=parametrisation, refine=refine)
    return jax.vmap(one, (None, 0, None, None, None))(platform, poses, home, threshold, margin)


def nearest_reachable(
    platform: Platform,
    poses,
    margin: float = 0.0,
    *,
    home=None,
    threshold: float = NEAR_SINGULAR_CONDITION,
    parametrisation: Parametrisation = "zxz",
    refine: int = REFINE_STEPS,
) -> NearestPoses:
    """The reachable pose nearest each of ``poses`` (``(..., m)`` in ``parametrisation``, m and
    rad) in the metric ``|Δp|² + ℓ²|Δφ|²`` (ℓ the platform's characteristic length), every
    check of [`reachable`][gsp_jax.reachable] passing with ``margin`` (a fraction of each
    limit's range): the edge of the way from ``home`` (default
    [`home_pose`][gsp_jax.home_pose]), then ``refine`` steps along the edge (0: the path's
    edge alone: a third of one pose's latency, a seventh of a batch's time); see the module.
    A reachable pose comes back unchanged; the status says which were clamped. Batched and
    jit-able (the checks run ``33 + 32`` times per pose, and per step three times and once
    forward-differentiated)."""
    size = pose_size(parametrisation)
    check_array("poses", poses, (-1,) * (np.ndim(poses) - 1) + (size,))
    margin = check_margin(margin)
    poses = jnp.asarray(poses)
    dtype = poses.dtype if jnp.issubdtype(poses.dtype, jnp.floating) else jnp.result_type(float)
    home = home_pose(platform, parametrisation) if home is None else home
    check_array("home", home, (size,))
    if not isinstance(refine, int) or refine < 0:
        raise ValueError(f"refine: a number of steps >= 0, got {refine!r}")
    flat, n = padded(poses.reshape(-1, size).astype(dtype))
    pose, status, fraction, binding, distance, path_distance = (
        x[:n]
        for x in _nearest(
            platform,
            flat,
            jnp.asarray(home, dtype),
            jnp.asarray(threshold, dtype),
            jnp.asarray(margin, dtype),
            parametrisation,
            refine,
        )
    )
    batch = poses.shape[:-1]
    return NearestPoses(
        pose.reshape(*batch, size),
        status.reshape(batch),
        fraction.reshape(batch),
        binding.reshape(batch),
        distance.reshape(batch),
        path_distance.reshape(batch),
    )
