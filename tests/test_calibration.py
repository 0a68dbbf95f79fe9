"""Calibration: simulated measurements of a known as-built desktop hexapod (anchors off by up
to 1 mm, encoder offsets up to 0.5 mm), identified back within their reported standard
deviations, which match the spread of repeated calibrations; unidentifiable pose sets
reported; the planner's poses against random ones; the calibration section of a file."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import gsp_jax
from gsp_jax.internal import gauge_basis

READING_NOISE = 1e-6


def desktop():
    """A desktop positioner: anchors on radii 0.12 m and 0.08 m, legs ~0.2 m, stroke ±3 cm;
    condition number ~5 at mid-stroke."""
    return gsp_jax.semi_regular_platform(
        0.12, 0.08, 0.15, 0.45, leg_min=0.17, leg_max=0.23, mass=1.0, inertia=1e-3 * np.eye(3)
    )


def as_built(nominal, seed=0, rigid_base=True):
    """The nominal with anchors off by up to 1 mm and offsets up to 0.5 mm; the true
    corrections (42). With ``rigid_base=False`` the base anchors' errors have no net shift or
    turn (what an estimated instrument frame cannot tell from its own placement)."""
    rng = np.random.default_rng(seed)
    delta = np.concatenate([rng.uniform(-1e-3, 1e-3, 36), rng.uniform(-5e-4, 5e-4, 6)])
    if not rigid_base:
        G, _ = gauge_basis(nominal, "pose", True, np.zeros(3))
        delta[:18] = G[:18, :12] @ (G[:18, :12].T @ delta[:18])
    true = nominal.replace(
        base_anchors=nominal.base_anchors + delta[:18].reshape(6, 3),
        platform_anchors=nominal.platform_anchors + delta[18:36].reshape(6, 3),
        leg_offsets=delta[36:],
    )
    return true, delta


def reachable_poses(platform, num, seed):
    """``num`` random poses about mid-stroke within the stroke, ±2 cm and ±0.2 rad."""
    center = jnp.asarray(gsp_jax.mid_stroke_pose(platform))
    poses = np.asarray(
        gsp_jax.sample_poses(jax.random.key(seed), 4 * num, center, translation=0.02, rotation=0.2)
    )
    good = np.asarray(gsp_jax.workspace_map(platform, poses).good)
    return poses[good][:num]


def readings_at(platform, poses):
    q = jax.vmap(lambda r: gsp_jax.leg_lengths(platform, r))(jnp.asarray(poses))
    return np.asarray(gsp_jax.leg_readings(platform, q))


@pytest.fixture(scope="module")
def case():
    nominal = desktop()
    true, delta = as_built(nominal)
    poses = reachable_poses(nominal, 40, seed=1)
    exact = readings_at(true, poses)
    return nominal, true, delta, poses, exact


def noisy(exact, seed):
    return exact + np.random.default_rng(seed).normal(0, READING_NOISE, exact.shape)


def test_calibration_recovers_the_machine_within_its_standard_deviations(case):
    nominal, true, delta, poses, exact = case
    result = gsp_jax.calibrate(nominal, poses, noisy(exact, 10))
    assert result.converged and result.identifiable and result.rank == 42
    z = (result.estimates - delta) / result.std
    # 42 estimates: each within 3 sigma has probability 0.9973, so about one in nine sets has
    # one outside; every one within 4 sigma (Bonferroni at 0.3 %) and nearly all within 3.
    assert np.max(np.abs(z)) < 4 and np.mean(np.abs(z) <= 3) >= 0.95
    # The residual at the noise level, from ~mm before: sigma estimated with 198 degrees of
    # freedom (5 % relative spread).
    assert result.rms_before > 100 * READING_NOISE
    assert 0.85 < result.noise_std / READING_NOISE < 1.15
    # Leg readings at fresh poses predicted at the noise floor (the estimate's own error is
    # sqrt(42 / 240) of the noise), the nominal a thousand times off.
    fresh = reachable_poses(nominal, 20, seed=2)
    truth = readings_at(true, fresh)
    predicted = readings_at(result.platform, fresh)
    assert np.sqrt(np.mean((predicted - truth) ** 2)) < 0.8 * READING_NOISE
    assert np.sqrt(np.mean((readings_at(nominal, fresh) - truth) ** 2)) > 100 * READING_NOISE
    assert "Identified 42 of 42" in result.summary
    assert result.suspect_poses.size == 0 and "SUSPECT" not in result.summary


def test_a_bad_reading_is_named(case):
    nominal, _, _, poses, exact = case
    readings = noisy(exact, 10)
    readings[7, 2] += 1e-5  # one reading 10 µm off, ten times the noise
    readings[20, 0] -= 5e-5  # and one 50 µm: it pulls the fit, condemning no other pose
    result = gsp_jax.calibrate(nominal, poses, readings)
    np.testing.assert_array_equal(result.suspect_poses, [7, 20])
    assert "SUSPECT pose(s) 8, 21 (counted from 1)" in result.summary


def test_reported_standard_deviations_match_the_spread_of_repeated_calibrations(case):
    nominal, _, _, poses, exact = case
    runs = [gsp_jax.calibrate(nominal, poses, noisy(exact, 100 + k)) for k in range(24)]
    spread = np.std([r.estimates for r in runs], axis=0, ddof=1)
    reported = np.mean([r.std for r in runs], axis=0)
    ratio = spread / reported
    # 24 runs: a sample standard deviation is within ±15 % (1 sigma) of the true one, so
    # the median ratio over 42 parameters is near 1 and none strays beyond ±60 %.
    assert 0.85 < np.median(ratio) < 1.15, np.median(ratio)
    assert np.all((ratio > 0.5) & (ratio < 1.6)), ratio


def test_one_orientation_leaves_each_legs_anchor_difference_unidentified(case):
    nominal, true, _, poses, _ = case
    level = poses.copy()
    level[:, 3:] = [0.1, 0.05, -0.1]
    result = gsp_jax.calibrate(nominal, level, noisy(readings_at(true, level), 3))
    # Each leg sees only R B_i - A_i (3) and its offset: 4 of its 7 parameters.
    assert not result.identifiable and result.rank == 24
    assert len(result.unidentifiable) == 18 and result.null_directions.shape == (42, 18)
    for text in result.unidentifiable:
        legs = {name[1] for name in text.split() if name[:1] in "AB" and "." in name}
        assert len(legs) == 1, text  # each combination names one leg's anchors
    assert "NOT IDENTIFIABLE" in result.summary
    # Held at the nominal: no part of the estimate lies along the unseen directions.
    assert np.max(np.abs(result.null_directions.T @ result.estimates)) < 1e-12
    # Fewer residuals than identifiable combinations: refused, not solved.
    with pytest.raises(ValueError, match="measure more poses"):
        gsp_jax.calibrate(nominal, poses[:6], readings_at(true, poses[:6]))


def test_positions_only_predicts_fresh_positions_at_the_noise_floor(case):
    nominal, true, _, _, _ = case
    # Positions alone see less (3 numbers a pose, through forward kinematics): planned poses.
    target = np.array([0.0, 0.0, 0.02])  # a reflector 2 cm above the plate centre
    plan = gsp_jax.plan_calibration(
        nominal, 40, num_candidates=600, positions_only=True, target_platform=target
    )
    poses, exact = plan.poses, readings_at(true, plan.poses)
    R = jax.vmap(gsp_jax.rotation_matrix)(jnp.asarray(poses[:, 3:]))
    positions = poses[:, :3] + np.asarray(R) @ target
    noise = 2 * READING_NOISE
    measured = positions + np.random.default_rng(4).normal(0, noise, positions.shape)
    result = gsp_jax.calibrate(nominal, measured, noisy(exact, 5), target_platform=target)
    assert result.kind == "position" and result.converged
    assert result.rank == 39 and result.identifiable  # 42 less the unseen turn of the plate
    assert len(result.gauge) == 1
    fresh = reachable_poses(nominal, 10, seed=6)
    predicted = []
    for rho, q in zip(fresh, readings_at(true, fresh), strict=True):
        built = result.platform
        fk = gsp_jax.forward_kinematics(built, q - np.asarray(built.leg_offsets), rho)
        assert bool(fk.converged)
        predicted.append(np.asarray(fk.position + fk.rotation @ target))
    R_fresh = np.asarray(jax.vmap(gsp_jax.rotation_matrix)(jnp.asarray(fresh[:, 3:])))
    error = np.asarray(predicted) - (fresh[:, :3] + R_fresh @ target)
    assert np.sqrt(np.mean(error**2)) < 3 * noise


def test_instrument_frame_identified_within_its_standard_deviation(case):
    nominal, _, _, poses, _ = case
    true, delta = as_built(nominal, seed=7, rigid_base=False)
    t_true, r_true = np.array([0.3, -0.2, 0.05]), np.array([0.02, -0.01, 0.6])
    R_wi = np.asarray(gsp_jax.so3_exp(r_true))
    R_wp = np.asarray(jax.vmap(gsp_jax.rotation_matrix)(jnp.asarray(poses[:, 3:])))
    p_i = (poses[:, :3] - t_true) @ R_wi
    R_ip = np.einsum("ji,kjl->kil", R_wi, R_wp)
    angles = [
        np.asarray(gsp_jax.coordinates_from_rotation(R, "zxz", rho[3:]))
        for R, rho in zip(R_ip, poses, strict=True)
    ]
    measured = np.column_stack([p_i, angles])
    guess = np.concatenate([t_true + 0.01, r_true + 0.02])
    result = gsp_jax.calibrate(
        nominal,
        measured,
        noisy(readings_at(true, poses), 8),
        instrument=True,
        instrument_guess=guess,
    )
    assert result.converged and result.identifiable and result.rank == 42
    frame = np.concatenate([t_true, r_true])
    z = (result.instrument_frame - frame) / result.std[42:]
    assert np.max(np.abs(z)) < 4, z
    z_legs = (result.estimates[:42] - delta) / np.where(result.std[:42] > 0, result.std[:42], 1)
    assert np.max(np.abs(z_legs)) < 4.5


def test_planned_poses_calibrate_better_than_random_ones(case):
    nominal, true, delta, _, _ = case
    plan = gsp_jax.plan_calibration(nominal, 30, num_candidates=600)
    assert plan.poses.shape == (30, 6)
    assert np.all(np.asarray(gsp_jax.workspace_map(nominal, plan.poses).good))
    index = plan.index
    assert plan.observability[index] > 2 * plan.random_observability[index]
    random = reachable_poses(nominal, 30, seed=9)
    errors = {}
    for name, poses in [("planned", plan.poses), ("random", random)]:
        runs = [
            gsp_jax.calibrate(nominal, poses, noisy(readings_at(true, poses), 20 + k))
            for k in range(4)
        ]
        errors[name] = np.sqrt(np.mean([(r.estimates - delta) ** 2 for r in runs]))
    assert errors["planned"] < 0.8 * errors["random"], errors
    # Too few poses for the 42 parameters: refused, not an infinite noise amplification.
    with pytest.raises(ValueError, match=r"n_poses: 2 poses give 12 equations \(6 each\) for "):
        gsp_jax.plan_calibration(nominal, 2, num_candidates=600)
    # Measurements in mm beside a platform in metres: refused naming the argument and the unit.
    readings = readings_at(true, plan.poses)
    in_mm = np.asarray(plan.poses) * np.r_[[1e3] * 3, [1] * 3]
    with pytest.raises(ValueError, match=r"measured_poses: the positions reach .* in mm\?"):
        gsp_jax.calibrate(nominal, in_mm, readings)
    with pytest.raises(ValueError, match=r"leg_readings: the readings reach .* in mm\?"):
        gsp_jax.calibrate(nominal, plan.poses, 1e3 * np.asarray(readings))


def test_observability_indices_of_known_singular_values():
    got = gsp_jax.observability_indices([4.0, 2.0, 1.0], num_residuals=9)
    assert got["determinant"] == pytest.approx(2.0 / 3.0)
    assert got["inverse_condition"] == pytest.approx(0.25)
    assert got["min_singular_value"] == pytest.approx(1.0)
    assert got["noise_amplification"] == pytest.approx(0.25)
    assert got["inverse_sum"] == pytest.approx(1 / 1.75)


def test_calibration_section_round_trip_and_stroke_of_readings(tmp_path):
    nominal = desktop()
    offsets = np.array([1e-3, -2e-3, 0.0, 5e-4, 0.0, 0.0])
    section = gsp_jax.CalibrationSection(
        leg_offsets=offsets, leg_offset_std=np.full(6, 1e-5), residual_rms=1e-6, poses=30
    )
    machine = gsp_jax.Machine(nominal.replace(leg_offsets=offsets), calibration=section)
    path = gsp_jax.write_platform_json(tmp_path / "cal.json", machine)
    data = json.loads(path.read_text())
    assert "leg_offsets" not in data and data["calibration"]["poses"] == 30
    back = gsp_jax.load_machine(path)
    np.testing.assert_array_equal(np.asarray(back.platform.leg_offsets), offsets)
    np.testing.assert_array_equal(back.calibration.leg_offset_std, np.full(6, 1e-5))
    # A pose whose leg 1 is 0.5 mm inside leg_max reads 0.5 mm beyond it.
    pose = jnp.asarray(gsp_jax.mid_stroke_pose(nominal))
    q = np.asarray(gsp_jax.leg_lengths(nominal, pose))
    limited = back.platform.replace(leg_max=np.full(6, q[0] + 5e-4))
    zeros = jnp.zeros(6)
    assert not bool(gsp_jax.force_analysis(limited, pose, zeros, zeros).within_stroke)
    uncalibrated = limited.replace(leg_offsets=np.zeros(6))
    assert bool(gsp_jax.force_analysis(uncalibrated, pose, zeros, zeros).within_stroke)
    for bad, message in [
        ({"leg_offset_std": [0.0] * 6}, "missing required key leg_offsets"),
        ({"leg_offsets": [0.0] * 5}, r"calibration.leg_offsets: expected finite values"),
        ({"leg_offsets": [0.0] * 6, "leg_offset_std": [-1.0] * 6}, "must be >= 0"),
        ({"leg_offsets": [0.0] * 6, "offsets": 1}, "unknown key"),
    ]:
        broken = tmp_path / "broken.json"
        broken.write_text(json.dumps(data | {"calibration": bad}))
        with pytest.raises(ValueError, match=message):
            gsp_jax.load_machine(broken)


def test_stated_pose_noise_weights_the_residuals(case):
    """A tracker noisier than the encoders (5 µm, 30 µrad against 1 µm): stating the noise
    weights each pose's six residuals by their covariance (pose noise moves them together),
    which both sizes the standard deviations right and halves the estimates' error."""
    nominal, _, delta, poses, exact = case
    position_std, orientation_std = 5e-6, 3e-5

    def draw(k):
        rng = np.random.default_rng(200 + k)
        noise = np.column_stack(
            [
                rng.normal(0, position_std, (len(poses), 3)),
                rng.normal(0, orientation_std, (len(poses), 3)),
            ]
        )
        return poses + noise, noisy(exact, 300 + k)

    stated = dict(
        reading_std=READING_NOISE, position_std=position_std, orientation_std=orientation_std
    )
    error = {}
    for name, options in [("plain", {}), ("weighted", stated)]:
        runs = [gsp_jax.calibrate(nominal, *draw(k), **options) for k in range(16)]
        estimates = np.array([r.estimates for r in runs])
        error[name] = np.sqrt(np.mean((estimates - delta) ** 2))
        if name == "weighted":
            ratio = np.std(estimates, axis=0, ddof=1) / np.mean([r.std for r in runs], axis=0)
            assert 0.8 < np.median(ratio) < 1.25, np.median(ratio)
            # The weighted residual's spread is the stated noise (to ~4 % with 198 dof).
            assert all(0.85 < r.noise_ratio < 1.15 for r in runs)
            assert "times the stated measurement noise" in runs[0].summary
        else:
            assert runs[0].noise_ratio is None
    assert error["weighted"] < 0.7 * error["plain"], error
    with pytest.raises(ValueError, match="reading_std"):
        gsp_jax.calibrate(nominal, poses, exact, reading_std=-1.0)
