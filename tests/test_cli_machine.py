"""Platform files with legs, friction and a drive: reading them, the CLI flags, the motor
requirement in the sizing report, and bad sections."""

import csv
import json

import jax
import numpy as np
import pytest
from test_cli_user import files  # noqa: F401  (the fixture)

import gsp_jax
from gsp_jax import cli
from gsp_jax.internal import BUILD_COLUMNS

LEGS = {"m1": 8.0, "e1": 0.6, "i1_perp": 0.96, "i1_axial": 0.004}
LEGS |= {"m2": [4.0, 4.0, 4.5, 4.5, 5.0, 5.0], "e2": 0.75, "i2_perp": 0.75, "i2_axial": 0.001}
FRICTION = {"viscous": 50.0, "coulomb": 5.0, "smoothing_speed": 0.01, "spherical_viscous": 0.2}
DRIVE = {
    "lead": 0.01,
    "efficiency": 0.9,
    "motor_inertia": 1e-4,
    "screw_inertia": 5e-5,
    "torque_constant": 0.1,
    "resistance": 1.2,
}


def _machine_file(platform_path, **sections):
    data = json.loads(platform_path.read_text()) | sections
    path = platform_path.with_name("machine.json")
    path.write_text(json.dumps(data))
    return path


def _read_csv(path):
    with path.open() as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], float)


def _reference(t, poses, legs, friction):
    spline = gsp_jax.fit_spline(t, poses, boundary="natural")
    rho, rho_dot, rho_ddot = gsp_jax.sample_spline(spline, t)
    return gsp_jax.force_analysis(
        gsp_jax.paper_platform(), rho, rho_dot, rho_ddot, legs=legs, friction=friction
    )


def test_machine_file_round_trip(tmp_path):
    machine = gsp_jax.Machine(
        gsp_jax.paper_platform(),
        gsp_jax.Legs(**{k: np.asarray(v) for k, v in LEGS.items()}),
        gsp_jax.JointFriction(**FRICTION),
        gsp_jax.BallScrewDrive(**DRIVE),
    )
    data = gsp_jax.machine_to_dict(machine)
    json_path = tmp_path / "m.json"
    json_path.write_text(json.dumps(data))
    toml_lines = [f"{k} = {json.dumps(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name in ("legs", "friction", "drive"):
        toml_lines += [f"[{name}]", *(f"{k} = {json.dumps(v)}" for k, v in data[name].items())]
    toml_path = tmp_path / "m.toml"
    toml_path.write_text("\n".join(toml_lines) + "\n")
    for path in (json_path, toml_path):
        loaded = gsp_jax.load_machine(path)
        for a, b in zip(jax.tree.leaves(loaded), jax.tree.leaves(machine), strict=True):
            np.testing.assert_array_equal(a, np.asarray(b, float))
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps(gsp_jax.platform_to_dict(machine.platform)))
    assert gsp_jax.load_machine(bare)[1:] == (None,) * 6  # no sections, calibration, servo, ratings


def test_forces_with_legs_friction_and_drive(files, capsys):  # noqa: F811
    tmp, platform, traj, t, poses = files
    path = _machine_file(platform, legs=LEGS, friction=FRICTION, drive=DRIVE)
    out = tmp / "out.csv"
    assert (
        cli.main(["forces", str(traj), "--platform", str(path), "-o", str(out), "--degrees"]) == 0
    )
    stdout = capsys.readouterr().out
    assert "Model: legs with mass, joint friction, ball-screw drive" in stdout
    header, data = _read_csv(out)
    assert header[8:10] == ["near_singular", "within_stroke"]
    assert header[10:15] == list(BUILD_COLUMNS)
    assert header[15:] == [f"{n}{i}" for n in ("tau", "omega", "I") for i in range(1, 7)]
    legs, friction = gsp_jax.Legs(**LEGS), gsp_jax.JointFriction(**FRICTION)
    ref = _reference(t, poses, legs, friction)
    np.testing.assert_allclose(data[:, 1:7], ref.forces, rtol=1e-9)
    legless = _reference(t, poses, None, None)
    assert np.max(np.abs(ref.forces - legless.forces)) > 0.5 * np.max(np.abs(legless.forces))
    drive = gsp_jax.BallScrewDrive(**DRIVE)
    req = gsp_jax.drive_requirements(drive, ref.forces, ref.leg_velocities, ref.leg_accelerations)
    np.testing.assert_allclose(data[:, 15:21], req.torque, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(data[:, 21:27], req.speed, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(data[:, 27:33], req.current, rtol=1e-9, atol=1e-12)
    report = gsp_jax.sizing_report(gsp_jax.paper_platform(), t, ref, drive)
    assert report.drive.requirement in stdout
    np.testing.assert_allclose(report.drive.peak_torque, np.abs(req.torque).max(0))
    rpm = np.abs(req.speed).max() * 60 / (2 * np.pi)
    assert f"speed >= {rpm:.4g} rpm" in report.drive.requirement


def test_section_flags_replace_the_file_sections(files, capsys):  # noqa: F811
    tmp, platform, traj, t, poses = files
    path = _machine_file(platform, legs=LEGS)
    heavy = tmp / "heavy_legs.toml"
    heavy.write_text("m1 = 20.0\ne1 = 0.5\ni1_perp = 2.0\nm2 = 10.0\ne2 = 0.5\ni2_perp = 1.0\n")
    out = tmp / "out.csv"
    args = ["forces", str(traj), "--platform", str(path), "-o", str(out), "--degrees"]
    assert cli.main([*args, "--legs", str(heavy)]) == 0
    _, data = _read_csv(out)
    ref = _reference(t, poses, gsp_jax.load_section(heavy, "legs"), None)
    np.testing.assert_allclose(data[:, 1:7], ref.forces, rtol=1e-9)
    assert "Motor requirement" not in capsys.readouterr().out  # no drive, no motor line


def test_workspace_with_legs(files, capsys):  # noqa: F811
    tmp, platform, *_ = files
    path = _machine_file(platform, legs=LEGS, drive=DRIVE)
    out = tmp / "ws.csv"
    grid = ["--x", "-0.5", "0.5", "--y", "-0.5", "0.5", "--z", "3.0", "--n", "5"]
    assert cli.main(["workspace", "--platform", str(path), "-o", str(out), *grid]) == 0
    captured = capsys.readouterr()
    assert "Model: legs with mass" in captured.out
    assert "drive section is not used" in captured.err  # reported, not dropped silently
    _, data = _read_csv(out)
    ref = gsp_jax.workspace_map(
        gsp_jax.paper_platform(), data[:, :6].reshape(5, 5, 6), legs=gsp_jax.Legs(**LEGS)
    )
    np.testing.assert_allclose(data[:, 7], ref.max_abs_force.ravel(), rtol=1e-9)


@pytest.mark.parametrize(
    "sections, message",
    [
        ({"legs": LEGS | {"mass": 3.0}}, r"legs: unknown key\(s\) mass"),
        ({"legs": LEGS | {"m1": -1.0}}, r"legs.m1: must be >= 0"),
        ({"legs": LEGS | {"m2": [1.0] * 5}}, r"legs.m2: expected a finite number or six"),
        ({"legs": LEGS | {"e1": "long"}}, r"legs.e1: not a number"),
        ({"friction": FRICTION | {"smoothing_speed": 0.0}}, r"smoothing_speed: must be > 0"),
        ({"drive": DRIVE | {"efficiency": 1.5}}, r"BallScrewDrive.efficiency: must be in"),
        ({"drive": {"lead": 0.01}}, r"drive: missing required key\(s\) efficiency"),
        ({"legs": [1, 2]}, r"legs: expected an object"),
    ],
)
def test_bad_sections_exit_2_and_write_nothing(files, capsys, sections, message):  # noqa: F811
    import re

    tmp, platform, traj, *_ = files
    path = _machine_file(platform, **sections)
    out = tmp / "never.csv"
    assert cli.main(["forces", str(traj), "--platform", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert "Traceback" not in err
    assert not out.exists()
