"""Trajectory CSVs whose orientation is roll-pitch-yaw, a quaternion or a rotation vector: the
parametrisation read from the header, bad files refused by name, and the forces of one motion
the same whichever the log writes."""

import json

import jax.numpy as jnp
import numpy as np
import pytest
from reference import world_rates
from scipy.spatial.transform import Rotation

import gsp_jax
from gsp_jax import cli


def _write(path, header, rows):
    """Values printed in full (repr): rounding noise would differ from log to log."""
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def _roll_pitch_yaw(t):
    """The orientation of :func:`_motion` at times ``t``, rad, ``(..., 3)``."""
    return np.stack(
        [0.08 * np.sin(2 * np.pi * t), 0.05 * np.sin(np.pi * t), 0.02 * np.sin(3 * t)], -1
    )


def _motion(rate_hz=200, seconds=0.5):
    """A desktop heave-and-tilt log through the level pose (where Z-X-Z rates do not exist)."""
    t = np.arange(0, seconds, 1 / rate_hz)
    rpy = _roll_pitch_yaw(t)
    position = np.column_stack([0 * t, 0.002 * np.sin(t), 0.2 + 0.01 * np.sin(3 * np.pi * t)])
    return t, position, Rotation.from_euler("xyz", rpy)


def _logs(tmp_path):
    t, position, rotation = _motion()
    x, y, z, w = rotation.as_quat().T
    columns = {
        "xyz": (["roll", "pitch", "yaw"], rotation.as_euler("xyz")),
        "quaternion": (["qw", "qx", "qy", "qz"], np.column_stack([w, x, y, z])),
        "rotvec": (["rx", "ry", "rz"], rotation.as_rotvec()),
    }
    return {
        name: _write(
            tmp_path / f"{name}.csv",
            ["t", "x", "y", "z", *names],
            np.column_stack([t, position, values]),
        )
        for name, (names, values) in columns.items()
    }


def test_parametrisation_is_read_from_the_header(tmp_path):
    logs = _logs(tmp_path)
    for name, path in logs.items():
        log = gsp_jax.read_trajectory(path)
        assert log.parametrisation == name
        assert log.poses.shape[1] == gsp_jax.convert_pose(log.poses[0], name, name).shape[0]
    with pytest.raises(ValueError, match="read it with gsp_jax.read_trajectory"):
        gsp_jax.read_trajectory_csv(logs["xyz"])


@pytest.mark.parametrize(
    ("header", "row", "message"),
    [
        ("t,x,y,z,roll,pitch,yaw,qw", "0,0,0,2,0,0,0,1", "orientation columns of 2 param"),
        ("t,x,y,z,roll,pitch", "0,0,0,2,0,0", r"missing column\(s\) yaw"),
        ("t,x,y,z", "0,0,0,2", r"missing column\(s\) psi, theta, phi.*roll, pitch, yaw"),
        ("t,x,y,z,qw,qx,qy,qz", "0,0,0,2,0.5,0,0,0", r"row 2: quaternion .* norm 0.5"),
        (
            "t,x,y,z,rx,ry,rz,x_dot,y_dot,z_dot,rx_dot",
            "0,0,0,2,0,0,0,0,0,0,0",
            r"velocities columns come all 6 or none: .*missing column\(s\) ry_dot, rz_dot",
        ),
    ],
)
def test_bad_logs_are_refused_by_name(tmp_path, header, row, message):
    path = tmp_path / "bad.csv"
    second = "1" + row[1:]
    path.write_text(f"{header}\n{row}\n{second}\n")
    with pytest.raises(ValueError, match=message):
        gsp_jax.read_trajectory(path)


def test_degrees_convert_roll_pitch_yaw_and_refuse_quaternions(tmp_path):
    path = _write(
        tmp_path / "deg.csv",
        ["t", "x", "y", "z", "roll", "pitch", "yaw"],
        [
            [0, 0, 0, 0.2, 10, 20, 30],
            [1, 0, 0, 0.2, 10, 20, 30],
        ],
    )
    log = gsp_jax.read_trajectory(path, degrees=True)
    np.testing.assert_allclose(log.poses[0, 3:], np.deg2rad([10, 20, 30]))
    with pytest.warns(UserWarning, match="pitch reaches 20 rad"):
        gsp_jax.read_trajectory(path)
    quaternion = _write(
        tmp_path / "q.csv",
        ["t", "x", "y", "z", "qw", "qx", "qy", "qz"],
        [
            [0, 0, 0, 0.2, 1, 0, 0, 0],
            [1, 0, 0, 0.2, 1, 0, 0, 0],
        ],
    )
    with pytest.raises(ValueError, match="a quaternion log has no angles"):
        gsp_jax.read_trajectory(quaternion, degrees=True)


def test_logged_rates_in_the_logs_coordinates(tmp_path, paper):
    """Roll-pitch-yaw rates logged beside the poses give the forces of the exact motion."""
    t, position, rotation = _motion()
    rpy = rotation.as_euler("xyz")
    # The poses' own rates (central differences): the reader compares logged rates with them.
    poses = np.column_stack([position, rpy])
    header = ["t", "x", "y", "z", "roll", "pitch", "yaw"]
    header += [f"{c}_dot" for c in header[1:]]
    velocities = np.gradient(poses, t, axis=0)
    path = _write(tmp_path / "rates.csv", header, np.column_stack([t, poses, velocities]))
    log = gsp_jax.read_trajectory(path)
    np.testing.assert_allclose(log.velocities, velocities, atol=1e-9)
    assert log.accelerations is None and log.columns == tuple(header[1:7])


def test_forces_agree_whichever_the_log_writes(tmp_path):
    """The CLI on one motion logged two ways: each spline lives in its own coordinates, so
    the rates at the rows differ by the splines' interpolation error, O(h⁴) at 200 Hz."""
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3).replace(
        mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.26
    )
    platform_file = tmp_path / "desktop.json"
    platform_file.write_text(json.dumps(gsp_jax.platform_to_dict(platform)))
    forces = {}
    logs = _logs(tmp_path)
    for name in ("xyz", "quaternion"):  # each costs its programs' compilation
        path = logs[name]
        out = tmp_path / f"{name}-forces.csv"
        assert (
            cli.main(["forces", str(path), "--platform", str(platform_file), "-o", str(out)]) == 0
        )
        forces[name] = np.loadtxt(out, delimiter=",", skiprows=1, usecols=range(1, 7))
    scale = np.abs(forces["xyz"]).max()
    # Away from the ends, where a natural spline's end condition differs by coordinates.
    inner = slice(10, -10)
    np.testing.assert_allclose(forces["quaternion"][inner], forces["xyz"][inner], atol=1e-6 * scale)
    # And against the exact motion, solved as a twist (no parametrisation at all).
    t, position, rotation = _motion()
    k = 50
    omega_world, epsilon_world = world_rates(_rotation, t[k])
    exact = gsp_jax.actuator_forces_twist(
        platform,
        position[k],
        rotation[k].as_matrix(),
        np.array([0.0, -0.002 * np.sin(t[k]), -0.01 * (3 * np.pi) ** 2 * np.sin(3 * np.pi * t[k])]),
        omega_world,
        epsilon_world,
        frame="world",
    )
    np.testing.assert_allclose(forces["xyz"][k], exact, atol=1e-4 * scale)


def _rotation(s):
    """R(t) of :func:`_motion`."""
    return Rotation.from_euler("xyz", _roll_pitch_yaw(s)).as_matrix()


def test_quaternion_sign_flips_in_a_log_are_not_motion():
    from gsp_jax import rates_from_samples

    t, position, rotation = _motion()
    x, y, z, w = rotation.as_quat().T
    poses = np.column_stack([position, w, x, y, z])
    flipped = poses.copy()
    flipped[1::3, 3:] *= -1  # the same rotations, every third written as -q
    expected = rates_from_samples(t, poses, parametrisation="quaternion")
    got = rates_from_samples(t, flipped, parametrisation="quaternion")
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    assert jnp.all(jnp.isfinite(jnp.asarray(got[2])))


def test_noise_is_judged_on_the_joined_quaternions(paper):
    """A log printed to 4 decimals whose quaternions flip sign every third row: the flips are
    not motion, so the noise warning must be the unflipped log's (the flips' jumps would
    otherwise count as a huge signal and hide the noise)."""
    t, position, rotation = _motion(rate_hz=500)
    x, y, z, w = rotation.as_quat().T
    poses = np.round(np.column_stack([position, w, x, y, z]), 4)
    flipped = poses.copy()
    flipped[1::3, 3:] *= -1
    position[:, 2] += 2.1  # the paper's machine: the forces themselves are not under test
    poses[:, :3] = flipped[:, :3] = np.round(position, 4)
    options = dict(samples_per_interval=2, parametrisation="quaternion")
    expected = gsp_jax.trajectory_forces(paper, t, poses, **options).noise
    got = gsp_jax.trajectory_forces(paper, t, flipped, **options).noise
    assert expected.noisy and got.noisy
    np.testing.assert_allclose(got.fraction, expected.fraction, rtol=1e-12)
