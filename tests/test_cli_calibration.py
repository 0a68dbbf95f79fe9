"""The calibration commands as a user meets them on a desktop stage: plan the poses, measure
them (simulated, printed to a few decimals), calibrate, then use the calibrated file; the
tolerance map; bad input refused before anything is written."""

import csv
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_calibration import as_built, desktop, reachable_poses

import gsp_jax
from gsp_jax import cli


def _write_measurements(path, poses, readings, orientation=True):
    names = ["x", "y", "z", "psi", "theta", "phi"] if orientation else ["x", "y", "z"]
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow([*names, *(f"q{i + 1}" for i in range(6))])
        for pose, q in zip(poses, readings, strict=True):
            # A tracker printing µm and µrad, encoders printing 0.1 µm.
            cells = [f"{v:.6f}" for v in pose[: len(names)]] + [f"{v:.7f}" for v in q]
            writer.writerow(cells)


@pytest.fixture(scope="module")
def stage(tmp_path_factory):
    folder = tmp_path_factory.mktemp("stage")
    nominal = desktop()
    nominal_file = gsp_jax.write_platform_json(folder / "nominal.json", nominal)
    true, delta = as_built(nominal, seed=11)
    return folder, nominal_file, true, delta


def test_plan_measure_calibrate_then_use_the_calibrated_file(stage, capsys):
    folder, nominal_file, true, delta = stage
    poses_file = folder / "poses.csv"
    argv = ["plan-calibration", "--platform", str(nominal_file), "--n", "30"]
    assert cli.main([*argv, "--candidates", "600", "-o", str(poses_file)]) == 0
    assert "30 poses chosen" in capsys.readouterr().out
    poses = np.loadtxt(poses_file, delimiter=",", skiprows=1)
    assert poses.shape == (30, 6)
    q = jax.vmap(lambda r: gsp_jax.leg_lengths(true, r))(jnp.asarray(poses))
    readings = np.asarray(gsp_jax.leg_readings(true, q))
    measurements = folder / "meas.csv"
    _write_measurements(measurements, poses, readings)
    calibrated = folder / "calibrated.json"
    argv = ["calibrate", str(measurements), "--platform", str(nominal_file)]
    assert cli.main([*argv, "-o", str(calibrated), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["identifiable"] and report["converged"] and report["rank"] == 42
    # Rounding to 1 µm (uniform, 0.29 µm RMS) is the only noise.
    assert report["rms_residual_after"] < 1e-6 and report["rms_residual_before"] > 1e-4
    section = json.loads(calibrated.read_text())["calibration"]
    assert section["poses"] == 30 and len(section["leg_offset_std"]) == 6
    machine = gsp_jax.load_machine(calibrated)
    error = np.asarray(machine.platform.leg_offsets) - delta[36:]
    assert np.all(np.abs(error) < 4 * np.asarray(section["leg_offset_std"]))
    # forces honours the offsets: its stroke columns are readings.
    trajectory = folder / "traj.csv"
    t = np.arange(0, 1.0, 0.005)
    z = float(gsp_jax.mid_stroke_pose(machine.platform)[2])
    rows = np.column_stack(
        [t, 0.005 * np.sin(2 * np.pi * t), 0 * t, z + 0 * t, 0 * t, 0 * t, 0 * t]
    )
    np.savetxt(
        trajectory, rows, delimiter=",", header="t,x,y,z,psi,theta,phi", comments="", fmt="%.5f"
    )
    out = folder / "forces.csv"
    argv = ["forces", str(trajectory), "--platform", str(calibrated), "-o", str(out)]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "leg readings with the calibrated offsets" in printed and "min reading [m]" in printed


def test_unidentifiable_poses_are_refused_unless_accepted(stage, capsys):
    folder, nominal_file, true, _ = stage
    center = gsp_jax.mid_stroke_pose(true)
    offsets = np.random.default_rng(0).uniform(-0.01, 0.01, (20, 3))
    poses = np.tile(center, (20, 1))
    poses[:, :3] += offsets  # one orientation: 18 combinations unseen
    q = jax.vmap(lambda r: gsp_jax.leg_lengths(true, r))(jnp.asarray(poses))
    measurements = folder / "level.csv"
    _write_measurements(measurements, poses, np.asarray(gsp_jax.leg_readings(true, q)))
    out = folder / "level.json"
    argv = ["calibrate", str(measurements), "--platform", str(nominal_file), "-o", str(out)]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "NOT IDENTIFIABLE" in err and "18 parameter combination(s) unidentified" in err
    assert not out.exists()
    assert cli.main([*argv, "--accept-unidentifiable"]) == 0
    assert out.exists() and "Identified 24 of 42" in capsys.readouterr().out


@pytest.mark.parametrize(
    "header, row, message",
    [
        ("x,y,z,psi,theta,phi,q1,q2,q3,q4,q5", "0,0,0.19,0,0,0,1,1,1,1,1", "missing column(s) q6"),
        ("x,y,z,q1,q2,q3,q4,q5,q6", "0,0,abc,1,1,1,1,1,1", "row 2, column z: not a number"),
        ("x,y,z,qw,qx,qy,qz,q1,q2,q3,q4,q5,q6", "0,0,0.2,2,0,0,0,1,1,1,1,1,1", "not a unit"),
    ],
)
def test_bad_measurement_files_are_named(stage, capsys, header, row, message):
    folder, nominal_file, _, _ = stage
    path = folder / "bad.csv"
    path.write_text(f"{header}\n{row}\n")
    out = folder / "never.json"
    argv = ["calibrate", str(path), "--platform", str(nominal_file), "-o", str(out)]
    assert cli.main(argv) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
    # The output may not overwrite an input.
    argv = ["calibrate", str(path), "--platform", str(nominal_file), "-o", str(nominal_file)]
    assert cli.main(argv) == 2
    assert "would destroy the input" in capsys.readouterr().err


def test_tolerance_command_writes_the_map_and_its_plot(stage, capsys):
    folder, nominal_file, _, _ = stage
    z = float(gsp_jax.mid_stroke_pose(gsp_jax.load_platform(nominal_file))[2])
    out, plot = folder / "tol.csv", folder / "tol.png"
    argv = ["tolerance", "--platform", str(nominal_file), "--anchor-tol", "5e-5"]
    argv += ["--leg-tol", "1e-6", "--x", "-0.02", "0.02", "--y", "-0.02", "0.02"]
    assert cli.main([*argv, "--z", str(z), "--n", "3", "-o", str(out), "--plot", str(plot)]) == 0
    printed = capsys.readouterr().out
    assert "Tolerance map: 9 poses" in printed and "anchors ±0.05 mm" in printed
    header = out.read_text().splitlines()[0].split(",")
    assert header[:6] == ["x", "y", "z", "psi", "theta", "phi"]
    assert header[-3:] == ["condition_number", "near_singular", "within_stroke"]
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    result = gsp_jax.tolerance_map(
        gsp_jax.load_platform(nominal_file), table[:, :6], anchor_tol=5e-5, leg_tol=1e-6
    )
    column = header.index("rms_position_error")
    np.testing.assert_allclose(table[:, column], result.rms_position_error, rtol=1e-12)
    assert plot.stat().st_size > 0
    assert cli.main([*argv, "--z", str(z), "--leg-tol", "-1", "-o", str(out)]) == 2
    assert "--leg-tol: must be a finite number >= 0" in capsys.readouterr().err
    # Without grid options: level at mid-stroke, ± half the anchor radius, said on stderr.
    argv = ["tolerance", "--platform", str(nominal_file), "--anchor-tol", "5e-5"]
    assert cli.main([*argv, "--leg-tol", "1e-6", "--n", "3", "-o", str(out)]) == 0
    assert f"mid-stroke height z = {z:.4g} m" in capsys.readouterr().err
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    half = 0.5 * float(gsp_jax.characteristic_length(gsp_jax.load_platform(nominal_file)))
    np.testing.assert_allclose(table[[0, -1], :3], [[-half, -half, z], [half, half, z]])


def test_plan_calibration_refuses_a_bad_index_before_any_work(stage, capsys):
    _, nominal_file, _, _ = stage
    argv = ["plan-calibration", "--platform", str(nominal_file), "-o", "never.csv"]
    assert cli.main([*argv, "--index", "trace"]) == 2
    assert "--index: expected one of determinant" in capsys.readouterr().err
    assert cli.main([*argv, "--center", "0", "0", "0.19"]) == 2
    assert "--center: a 'zxz' pose has 6 coordinates, got 3" in capsys.readouterr().err


def test_calibrate_names_the_row_of_a_bad_reading(stage, capsys):
    folder, nominal_file, true, _ = stage
    poses = reachable_poses(gsp_jax.load_platform(nominal_file), 40, seed=1)
    q = jax.vmap(lambda r: gsp_jax.leg_lengths(true, r))(jnp.asarray(poses))
    readings = np.array(gsp_jax.leg_readings(true, q))
    readings[7, 2] += 2e-5  # 20 µm off, where the CSV prints 0.1 µm
    measurements = folder / "one_bad.csv"
    _write_measurements(measurements, poses, readings)
    out = folder / "one_bad.json"
    argv = ["calibrate", str(measurements), "--platform", str(nominal_file), "-o", str(out)]
    assert cli.main(argv) == 0
    err = capsys.readouterr().err
    assert f"{measurements}: row(s) 9: a residual beyond 5 standard deviations" in err
