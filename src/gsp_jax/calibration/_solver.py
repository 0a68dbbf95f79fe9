"""The calibration solve: Levenberg–Marquardt (optimistix) on the whitened residuals over the
identifiable parameters, with suspect poses named."""

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import check_array
from ..kinematics._kinematics import (
    characteristic_length,
    forward_kinematics,
)
from ..platform._platform import Platform
from ..platform._plausible import reach_beyond
from ..poses._parametrisations import (
    Parametrisation,
    coordinates_from_rotation,
    pose_size,
)
from ._identifiability import describe_direction, gauge_basis, observability_indices, sparse_basis
from ._model import (
    MAX_STD_SHARE,
    RANK_RTOL,
    SUSPECT_SIGMA,
    CalibrationModel,
    calibration_parameter_names,
    corrected,
    pose_jacobians,
    residuals,
    whitening,
)
from ._result import CalibrationResult
from ._starting_poses import starting_poses


def _check_data(measured, readings, parametrisation):
    measured = np.asarray(measured)
    if measured.ndim != 2:
        raise ValueError(f"measured_poses: expected shape (K, 3) or (K, m), got {measured.shape}")
    size = pose_size(parametrisation)
    if measured.shape[1] not in (3, size):
        raise ValueError(
            f"measured_poses: expected 3 columns (positions) or {size} ({parametrisation!r} "
            f"poses), got {measured.shape[1]}"
        )
    check_array("measured_poses", measured, (-1, measured.shape[1]), states=True)
    check_array("leg_readings", readings, (measured.shape[0], 6), states=True)
    return "position" if measured.shape[1] == 3 and size != 3 else "pose"


def _check_scale(platform: Platform, measured, readings) -> None:
    """``ValueError`` when the measured positions, or a prismatic platform's leg readings, are
    powers of ten beyond the platform's size (`reach_beyond`):
    measurements in mm beside a platform in metres."""
    checks = [("measured_poses", "positions", np.asarray(measured)[:, :3])]
    if platform.actuation.coordinate_unit == "m":
        checks.append(("leg_readings", "readings", np.asarray(readings)))
    for name, what, values in checks:
        beyond = reach_beyond(platform, values)
        if beyond is not None:
            raise ValueError(
                f"{name}: the {what} {beyond}: are they in mm? (lengths in metres; gsp-jax "
                "calibrate --units mm converts the file's)"
            )


def _dtype(nominal: Platform):
    return jnp.asarray(nominal.base_anchors).dtype


def calibrate(
    platform: Platform,
    measured_poses,
    leg_readings,
    *,
    parametrisation: Parametrisation = "zxz",
    instrument: bool = False,
    instrument_guess=None,
    target_platform=None,
    rank_rtol: float = RANK_RTOL,
    max_std: float | None = None,
    reading_std: float | None = None,
    position_std: float | None = None,
    orientation_std: float | None = None,
    max_steps: int = 100,
) -> CalibrationResult:
    """Identify the as-built anchors and leg offsets (and the instrument's frame) by
    Levenberg–Marquardt (optimistix) on the residual of the module, its Jacobian by jacfwd.

    Args:
        platform: the nominal machine (its ``leg_offsets`` the starting offsets).
        measured_poses: ``(K, m)`` poses of the platform frame as measured, in the
            instrument's frame (the base frame unless ``instrument``), m and rad, in
            ``parametrisation``; or ``(K, 3)`` positions of the target alone.
        leg_readings: ``(K, 6)`` what each leg's encoder read at that pose, m.
        parametrisation: of the measured orientations (see
            [`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]).
        instrument: also estimate the instrument's frame relative to the base (6 parameters).
        instrument_guess: ``(t, r)`` of it, ``(6,)``, m and rad (rotation vector), the start
            of the estimate and, without ``instrument``, its known value (default identity).
        target_platform: for positions, the target on the plate, platform frame, m (default
            the plate centre P).
        rank_rtol: the test of an unseen direction, [`RANK_RTOL`][gsp_jax.RANK_RTOL].
        max_std: the largest standard deviation of an identified direction, m (default
            `MAX_STD_SHARE` of the characteristic length); an offset in another unit counts
            by the distance its actuator's lever moves (a crank's angle times its length).
        reading_std, position_std, orientation_std: the measurement noise, standard
            deviations of each leg reading (in the readings' unit: m, or rad for cranks), of
            each measured position coordinate (m) and
            of each measured orientation coordinate (rad; a quaternion's components): given
            (any of them; the others 0), each pose's residuals are weighted by the inverse
            square root of their covariance, so that noise in the measured poses, which
            moves all six of a pose's residuals together, is accounted for in the estimate
            and its standard deviations (the implicit-loop weighting of Wampler, Hollerbach
            & Arai 1995, to first order). Without, the residuals count as independent and
            equally noisy, which makes the standard deviations optimistic where the pose
            noise is not small against the readings'.
        max_steps: solver step limit.

    Returns:
        a [`CalibrationResult`][gsp_jax.CalibrationResult]. A pose set that does not see every
        parameter is solved in the combinations it sees, the others held at the nominal and reported
        (``identifiable`` False, ``unidentifiable`` naming them); fewer residuals than identifiable
        combinations raise ``ValueError``.
    """
    import optimistix as optx  # here, not at the top: it adds half a second to every import

    kind = _check_data(measured_poses, leg_readings, parametrisation)
    _check_scale(platform, measured_poses, leg_readings)
    dtype = _dtype(platform)
    measured = jnp.asarray(measured_poses, dtype)
    readings = jnp.asarray(leg_readings, dtype)
    length = characteristic_length(platform)
    guess = jnp.zeros(6, dtype) if instrument_guess is None else jnp.asarray(instrument_guess)
    check_array("instrument_guess", guess, (6,))
    target = jnp.zeros(3, dtype) if target_platform is None else jnp.asarray(target_platform)
    check_array("target_platform", target, (3,))
    model = CalibrationModel(platform, length, guess.astype(dtype), target.astype(dtype))
    n = 48 if instrument else 42
    names = calibration_parameter_names(instrument)
    G, fixed = gauge_basis(platform, kind, instrument, target)
    theta0 = jnp.zeros(n, dtype)
    if kind == "position":
        guesses = starting_poses(model, theta0, measured, readings)
    else:
        guesses = jnp.zeros((measured.shape[0], 0), dtype)
    options = dict(kind=kind, parametrisation=parametrisation)
    data = (measured, readings, guesses)
    stds = (reading_std, position_std, orientation_std)
    unweighted = all(x is None for x in stds)
    weights = _weights(model, theta0, data, stds, options)
    before = np.asarray(residuals(model, theta0, *data, **options))

    def jacobian(theta):
        J = weights @ np.asarray(pose_jacobians(model, theta, *data, **options))
        return J.reshape(-1, n) @ G

    J0 = jacobian(theta0)
    _, s0, Vt0 = np.linalg.svd(J0, full_matrices=False)
    m = J0.shape[0]
    limit = MAX_STD_SHARE * float(length) if max_std is None else max_std
    check_array("max_std", limit, (), positive=True)
    rank = int(np.sum(s0 > rank_rtol * s0[0]))

    def solve(rank):
        _check_rank(rank, m, measured.shape[0])
        basis = jnp.asarray(G @ Vt0[:rank].T, dtype)  # theta = basis @ w
        solution = _solve(optx, model, basis, data, weights, kind, parametrisation, max_steps)
        return solution, basis

    def weighted(theta):
        return np.einsum("kij,kj->ki", weights, residuals(model, theta, *data, **options))

    solution, basis = solve(rank)
    # The directions the noise leaves too uncertain: held at the nominal, solved again.
    noise = np.sqrt(np.sum(weighted(basis @ solution.value) ** 2) / (m - rank))
    seen = int(np.sum(noise / s0[:rank] <= limit))
    if seen < rank:
        rank = seen
        solution, basis = solve(rank)
    theta = basis @ solution.value
    after = np.asarray(residuals(model, theta, *data, **options))
    J = jacobian(theta)
    s = np.linalg.svd(J, compute_uv=False)
    noise_var = float(np.sum(weighted(theta) ** 2)) / (m - rank)
    # Covariance in the identified combinations, mapped back to the parameters.
    U_r = G @ Vt0[:rank].T
    _, s_r, Vt_r = np.linalg.svd(J @ Vt0[:rank].T, full_matrices=False)
    cov_w = (Vt_r.T / s_r**2) @ Vt_r * noise_var
    scale = np.ones(n)
    scale[36:42] = 1 / np.asarray(platform.actuation.coordinate_lever(platform))  # offsets' unit
    scale[45:48] = 1 / float(length)  # the instrument's rotation back to radians
    covariance = scale[:, None] * (U_r @ cov_w @ U_r.T) * scale[None, :]
    estimates = np.asarray(theta) * scale
    null = sparse_basis(G @ Vt0[rank:].T)
    converged = solution.result == optx.RESULTS.successful
    if kind == "position":
        converged = converged & _fk_converged(model, theta, data)
    identified, t_instr, R_instr = corrected(model, theta)
    instrument_frame = None
    if instrument:
        rotvec = np.asarray(coordinates_from_rotation(R_instr, "rotvec"))
        instrument_frame = np.concatenate([np.asarray(t_instr), rotvec])
    return CalibrationResult(
        platform=identified,
        parameter_names=names,
        estimates=estimates,
        std=np.sqrt(np.clip(np.diag(covariance), 0, None)),
        covariance=covariance,
        instrument_frame=instrument_frame,
        residuals_before=before,
        residuals_after=after,
        noise_std=float(np.sqrt(np.sum(after**2) / (m - rank))),
        noise_ratio=None if unweighted else float(np.sqrt(noise_var)),
        singular_values=s,
        rank=rank,
        unidentifiable=tuple(describe_direction(null[:, k], names) for k in range(null.shape[1])),
        null_directions=null,
        gauge=fixed,
        observability=observability_indices(s, m),
        converged=bool(converged),
        steps=int(solution.stats["num_steps"]),
        kind=kind,
        suspect_poses=suspect_poses(weighted(theta), J @ Vt0[:rank].T),
    )


def suspect_poses(weighted_residuals: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """The poses with a residual beyond [`SUSPECT_SIGMA`][gsp_jax.SUSPECT_SIGMA] standard
    deviations, found one at a time. Each pose's residuals ``(K, rows)`` are standardised by their
    block of the hat matrix of ``jacobian`` ``(K * rows, n)``: ``(I - H_kk)^-1/2 r_k``, unit
    variance in a linear model (a pose set aside is predicted by the others, ``(I + J_k A
    J_k^T)^-1/2``); the noise comes from the median pose (its mean square over the chi-square median
    per degree of freedom). The worst pose beyond the threshold is set aside, the (linearised) fit
    redone without it, and the test repeated, so that one bad pose neither hides itself by inflating
    the noise nor condemns the poses it pulls."""
    from scipy.stats import chi2

    K, rows = weighted_residuals.shape
    J = jacobian.reshape(K, rows, -1)
    keep = np.ones(K, bool)
    suspects: list[int] = []
    while keep.sum() * rows > J.shape[-1] + rows:
        J_keep = J[keep].reshape(-1, J.shape[-1])
        step = np.linalg.lstsq(J_keep, weighted_residuals[keep].ravel(), rcond=None)[0]
        r = weighted_residuals - J @ step  # the fit to the kept poses, linearised
        hat = np.einsum("kri,ij,ksj->krs", J, np.linalg.pinv(J_keep.T @ J_keep), J)
        sign = np.where(keep, -1.0, 1.0)[:, None, None]  # fitted: I - H; predicted: I + H
        values, vectors = np.linalg.eigh(np.eye(rows) + sign * hat)
        inverse_root = np.einsum(
            "kri,ki,ksi->krs", vectors, 1 / np.sqrt(np.clip(values, 1e-12, None)), vectors
        )
        z = np.einsum("krs,ks->kr", inverse_root, r)
        noise = np.sqrt(np.median(np.mean(z[keep] ** 2, axis=1)) / (chi2.ppf(0.5, rows) / rows))
        score = np.where(keep, np.max(np.abs(z), axis=1) / noise, 0.0)
        worst = int(np.argmax(score))
        if score[worst] <= SUSPECT_SIGMA:
            break
        suspects.append(worst)
        keep[worst] = False
    return np.asarray(sorted(suspects), int)


def _check_rank(rank: int, m: int, poses: int) -> int:
    if m <= rank:
        raise ValueError(
            f"measured_poses: {poses} poses give {m} residuals, no more than the {rank} "
            "parameter combinations they identify: measure more poses"
        )
    return rank


def _weights(model, theta, data, stds, options):
    """The whitening of each pose's residuals (`whitening`) where a noise is stated,
    else the identity, ``(K, rows, rows)``, NumPy."""
    measured, readings, _ = data
    rows = 6 if options["kind"] == "pose" else 3
    if all(x is None for x in stds):
        return np.broadcast_to(np.eye(rows), (len(readings), rows, rows))
    for name, value in zip(("reading_std", "position_std", "orientation_std"), stds, strict=True):
        if value is not None:
            check_array(name, value, ())
            if not value >= 0:
                raise ValueError(f"{name}: a standard deviation >= 0, got {value}")
    reading, position, orientation = (0.0 if x is None else float(x) for x in stds)
    noise = np.concatenate([np.full(6, reading), np.full(3, position)])
    noise = np.concatenate([noise, np.full(measured.shape[1] - 3, orientation)])
    W = np.asarray(whitening(model, theta, *data, jnp.asarray(noise, measured.dtype), **options))
    if not np.all(np.isfinite(W)):
        raise ValueError(
            "reading_std, position_std, orientation_std: these noises leave some pose's "
            "residuals without variance (give reading_std > 0)"
        )
    return W


def _solve(optx, model, basis, data, weights, kind, parametrisation, max_steps):
    """Levenberg–Marquardt over ``w``, ``theta = basis @ w``, from the nominal."""
    dtype = basis.dtype
    tol = float(jnp.finfo(dtype).eps) ** 0.5
    return optx.least_squares(
        _solver_residuals,
        optx.LevenbergMarquardt(rtol=tol, atol=tol * float(model.length) * 1e-3),
        jnp.zeros(basis.shape[1], dtype),
        args=(model, basis, data, jnp.asarray(weights, dtype), kind, parametrisation),
        max_steps=max_steps,
        throw=False,
    )


def _solver_residuals(w, args):
    # One function for every call, so that optimistix's compiled solve is reused; the strings
    # in ``args`` are static to its filter_jit.
    model, basis, data, weights, kind, parametrisation = args
    r = residuals(model, basis @ w, *data, kind=kind, parametrisation=parametrisation)
    return jnp.einsum("kij,kj->ki", weights, r).ravel()


def _fk_converged(model, theta, data) -> bool:
    measured, readings, guesses = data
    platform = corrected(model, theta)[0]

    def one(q, guess):
        return forward_kinematics(platform, q, guess, parametrisation="matrix").converged

    return bool(
        np.all(
            np.asarray(jax.vmap(one)(platform.actuation.from_readings(platform, readings), guesses))
        )
    )
