"""Rotary platform files (JSON and TOML, the issue's keys) and a rotary file through every
command that takes a platform: forces (with a servo's rating), workspace, tolerance,
plan-calibration, calibrate (servo zeros) and optimise."""

import csv
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from rotary_machines import HOME, desktop_rotary

import gsp_jax
from gsp_jax import cli

SERVO = {"stall_torque": 0.98, "no_load_speed": 8.7}  # a 10 kg cm, 0.12 s/60° hobby servo


def _toml(data: dict) -> str:
    lines = [f"{k} = {json.dumps(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, section in data.items():
        if isinstance(section, dict):
            lines += [f"[{name}]", *(f"{k} = {json.dumps(v)}" for k, v in section.items())]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def machine_files(tmp_path_factory):
    """The desktop servo platform (cranks with inertia, rods with mass) as JSON and TOML with
    a servo section, and a 200 Hz trajectory CSV rounded to 0.1 mm and 0.1 mrad."""
    tmp = tmp_path_factory.mktemp("rotary")
    data = gsp_jax.platform_to_dict(desktop_rotary(crank_inertia=2e-5, rod_mass=0.01))
    data["servo"] = SERVO
    (tmp / "servo.json").write_text(json.dumps(data))
    (tmp / "servo.toml").write_text(_toml(data))
    t = np.arange(0.0, 1.0, 1 / 200)
    rows = np.tile(HOME, (t.size, 1))
    rows[:, 0] = 0.006 * np.sin(2 * np.pi * 0.7 * t)
    rows[:, 2] += 0.005 * np.sin(2 * np.pi * 0.5 * t)
    rows[:, 4] = 0.1 + 0.05 * np.sin(2 * np.pi * 0.6 * t)
    traj = tmp / "traj.csv"
    np.savetxt(
        traj,
        np.column_stack([t, rows]),
        delimiter=",",
        fmt="%.4f",
        header="t,x,y,z,psi,theta,phi",
        comments="",
    )
    return tmp, data, traj


def test_files_read_back_the_same_machine(machine_files):
    tmp, data, _ = machine_files
    expected = desktop_rotary(crank_inertia=2e-5, rod_mass=0.01)
    for name in ("servo.json", "servo.toml"):
        machine = gsp_jax.load_machine(tmp / name)
        act = machine.platform.actuation
        assert act.name == "rotary" and act.moving_parts and act.branch == "nearest"
        for key in ("crank_axes", "crank_zero", "crank_length", "rod_length", "crank_min"):
            np.testing.assert_allclose(
                np.asarray(getattr(act, key)), np.asarray(getattr(expected.actuation, key))
            )
        assert machine.servo.stall_torque == 0.98
    (tmp / "again.json").write_text(json.dumps(gsp_jax.machine_to_dict(machine)))
    again = gsp_jax.load_machine(tmp / "again.json")
    np.testing.assert_array_equal(
        np.asarray(again.platform.actuation.rod_mass), np.asarray(act.rod_mass)
    )


BAD = [
    (dict(actuation="linear"), "actuation: one of prismatic, rotary"),
    (dict(crank_axes=[[0.0, 0.0, 2.0]] * 6), "crank_axes: row 1 is not a unit vector"),
    (dict(crank_zero=[[0.0, 1.0, 0.0]] * 6), "crank_zero: row 1 is not perpendicular"),
    (dict(leg_min=0.1), "leg_min: a stroke limit on a rotary platform"),
    (dict(legs={"m1": 1.0}), "legs: a prismatic leg's section on a rotary platform"),
    (dict(crank_length=[0.02] * 5), "crank_length: one number or six"),
    (dict(crank_limits=[1.0, -1.0]), "crank_limits: .min, max. with min < max"),
    (dict(servo={"stall_torque": 0.0, "no_load_speed": 8.0}), "Servo.stall_torque: must be > 0"),
]


@pytest.mark.parametrize("change, message", BAD)
def test_bad_keys_are_named(machine_files, change, message, tmp_path):
    _, data, _ = machine_files
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data | change))
    with pytest.raises(ValueError, match=message):
        gsp_jax.load_machine(path)


def test_crank_keys_on_a_prismatic_platform_are_named(tmp_path):
    data = gsp_jax.platform_to_dict(gsp_jax.paper_platform()) | {"rod_length": 1.0}
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="rod_length: a crank key on a prismatic platform"):
        gsp_jax.load_platform(path)
    path.write_text(json.dumps(data | {"actuation": "rotary"} | {"rod_length": 1.0}))
    with pytest.raises(ValueError, match="leg_min: a stroke limit on a rotary platform"):
        gsp_jax.load_platform(path)


def _rows(path):
    with path.open() as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], float)


def test_every_command_takes_a_rotary_file(machine_files, tmp_path, capsys):
    """forces (torques in N m, the servo's verdict), workspace, tolerance (rad encoders),
    plan-calibration, calibrate (the servos' zeros back to 0.01°), export and optimise run on the TOML
    file; their numbers are the library's on the same machine."""
    tmp, _, traj = machine_files
    platform_file = str(tmp / "servo.toml")
    out = tmp_path / "forces.csv"
    assert cli.main(["forces", str(traj), "--platform", platform_file, "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "peak |Q| [N m]" in printed and "peak |q'| [rad/s]" in printed
    assert "Servo: within its torque-speed line" in printed
    assert "Model: servo motors, cranks' inertia and rods' mass" in printed
    header, rows = _rows(out)
    assert header[:7] == ["t", "Q1", "Q2", "Q3", "Q4", "Q5", "Q6"]
    assert 0.01 < np.max(np.abs(rows[:, 1:7])) < 1.0  # N m: a servo's, not a cylinder's N

    grid = ["--x", "-0.03", "0.03", "--y", "-0.03", "0.03", "--z", "0.12", "--n", "7"]
    out = tmp_path / "map.csv"
    assert cli.main(["workspace", "--platform", platform_file, "-o", str(out), *grid]) == 0
    assert "max |Q| up to" in capsys.readouterr().out
    header, rows = _rows(out)
    machine = gsp_jax.load_machine(platform_file)
    at_rest = gsp_jax.force_analysis(
        machine.platform, rows[:, :6], 0 * rows[:, :6], 0 * rows[:, :6]
    )
    expected = np.max(np.abs(np.asarray(at_rest.forces)), -1)
    np.testing.assert_allclose(rows[:, header.index("max_abs_force")], expected, rtol=1e-12)

    out = tmp_path / "tol.csv"
    tol = ["--anchor-tol", "1e-4", "--leg-tol", "0.005", "--n", "5"]
    assert cli.main(["tolerance", "--platform", platform_file, "-o", str(out), *tol]) == 0
    assert "encoders ±0.005 rad" in capsys.readouterr().out

    plan = tmp_path / "plan.csv"
    assert (
        cli.main(["plan-calibration", "--platform", platform_file, "--n", "20", "-o", str(plan)])
        == 0
    )
    poses = _rows(plan)[1]
    zeros = np.deg2rad([1.0, -1.5, 0.5, 2.0, -0.7, 1.2])
    true = machine.platform.replace(leg_offsets=zeros)
    q = jax.vmap(gsp_jax.actuator_coordinates, (None, 0))(true, jnp.asarray(poses))
    readings = np.asarray(gsp_jax.leg_readings(true, q))
    measurements = tmp_path / "measured.csv"
    np.savetxt(
        measurements,
        np.column_stack([np.round(poses, 6), np.round(readings, 6)]),
        delimiter=",",
        header="x,y,z,psi,theta,phi,q1,q2,q3,q4,q5,q6",
        comments="",
        fmt="%.6f",
    )
    calibrated = tmp_path / "calibrated.json"
    args = ["calibrate", str(measurements), "--platform", platform_file, "-o", str(calibrated)]
    assert cli.main(args) == 0
    assert "Servo zero offsets [deg]: +1.00" in capsys.readouterr().out
    found = gsp_jax.load_platform(calibrated)
    assert found.actuation.name == "rotary"
    np.testing.assert_allclose(
        np.rad2deg(np.asarray(found.leg_offsets)), np.rad2deg(zeros), atol=0.01
    )

    import mujoco

    mjcf = tmp_path / "servo.xml"
    args = ["export", "--platform", platform_file, "--mjcf", str(mjcf), "--actuators", "position"]
    assert cli.main([*args, "--kp", "5"]) == 0
    model = mujoco.MjModel.from_xml_path(str(mjcf))
    assert model.actuator("leg4").gainprm[0] == 5.0  # a position servo on the crank angle
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-1.4, 1.4]] * 6)

    args = ["optimise", "--platform", platform_file, "--trajectory", str(traj), "--smooth", "10"]
    args += ["--steps", "3", "--samples", "16", "--check-samples", "64", "--no-plot"]
    # a workspace with poses beyond the rods' reach: its margins (reach included) stay finite
    args += ["--workspace-box", "-0.03", "0.03", "-0.03", "0.03", "0.11", "0.15"]
    args += ["--workspace-n", "3"]
    assert cli.main([*args, "--out", str(tmp_path / "opt")]) == 0
    optimised = gsp_jax.load_machine(tmp_path / "opt" / "optimised_platform.json")
    assert optimised.platform.actuation.name == "rotary" and optimised.servo is not None
