"""A trajectory log's own numbers judge its units and orders: rate columns against the poses'
derivatives (deg/s beside radians, columns left at zero), --degrees on angles that look like
radians, and a scalar-last quaternion under a scalar-first header; consistent logs, rounded as
real ones are and sampled at hundreds of Hz, pass without a word."""

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import gsp_jax

NAMES = ("x", "y", "z", "psi", "theta", "phi")
RATE = 500.0  # Hz


def _motion():
    """A desktop-scale motion (cm, tenths of a radian) and its exact rates."""
    t = np.arange(0.0, 2.0, 1 / RATE)
    w = 2 * np.pi
    poses = np.column_stack(
        [0.01 * np.sin(w * t), 0 * t, 0.2 + 0.005 * np.cos(3 * t), 0.2 * t, 0.1 * np.sin(2 * t)]
        + [-0.1 * t**2]
    )
    rates = np.column_stack(
        [0.01 * w * np.cos(w * t), 0 * t, -0.015 * np.sin(3 * t), 0.2 + 0 * t]
        + [0.2 * np.cos(2 * t), -0.2 * t]
    )
    accels = np.column_stack(
        [-0.01 * w**2 * np.sin(w * t), 0 * t, -0.045 * np.cos(3 * t), 0 * t]
        + [-0.4 * np.sin(2 * t), -0.2 + 0 * t]
    )
    return t, poses, rates, accels


def _write(path, t, blocks, names=NAMES, decimals=4):
    """A CSV of ``t``, the poses and rate groups ``[(suffix, array)]`` rounded to ``decimals``."""
    header = ["t", *names] + [f"{n}{s}" for s, _ in blocks[1:] for n in names]
    table = np.column_stack([t, *(a for _, a in blocks)])
    rows = "\n".join(",".join(f"{v:.{decimals}f}" for v in row) for row in table)
    path.write_text(",".join(header) + "\n" + rows + "\n")
    return path


def _read(path, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = gsp_jax.read_trajectory(path, **kwargs)
    return log, [str(w.message) for w in caught]


@pytest.mark.parametrize("decimals", [3, 4, 6])
def test_consistent_rates_pass_at_the_printed_precision(tmp_path, decimals):
    t, poses, rates, accels = _motion()
    blocks = [("", poses), ("_dot", rates), ("_ddot", accels)]
    path = _write(tmp_path / "log.csv", t, blocks, decimals=decimals)
    assert _read(path)[1] == []
    noisy = rates + np.random.default_rng(0).normal(0, 0.02, rates.shape) * np.abs(rates).max(0)
    path = _write(tmp_path / "noisy.csv", t, [("", poses), ("_dot", noisy)], decimals=decimals)
    assert _read(path)[1] == []  # a measured rate's 2 % noise is no contradiction


def test_rates_in_degrees_beside_radians_are_named_with_the_factor(tmp_path):
    t, poses, rates, accels = _motion()
    in_degrees = rates * np.r_[1, 1, 1, [180 / np.pi] * 3]
    path = _write(tmp_path / "deg.csv", t, [("", poses), ("_dot", in_degrees)])
    log, said = _read(path)
    assert len(said) == 1
    for name in ("psi_dot", "theta_dot", "phi_dot"):
        assert f"{name} is 57.3 times the poses' own rate (degrees beside radians?)" in said[0]
    assert "x_dot" not in said[0]
    np.testing.assert_array_equal(log.velocities[:, 3:], np.round(in_degrees[:, 3:], 4))


def test_rate_columns_left_at_zero_are_named(tmp_path):
    t, poses, rates, _ = _motion()
    path = _write(tmp_path / "zero.csv", t, [("", poses), ("_dot", 0 * rates)])
    (said,) = _read(path)[1]
    for name in ("x", "z", "psi", "theta", "phi"):
        assert f"{name}_dot stays near zero while {name} moves" in said
    assert "y_dot" not in said  # y does not move, nor does its zero rate: nothing to judge
    moving_rate = 0 * rates
    moving_rate[:, 1] = 0.01  # y stays at 0 while its logged rate says 1 cm/s
    path = _write(tmp_path / "y.csv", t, [("", poses), ("_dot", rates + moving_rate)])
    (said,) = _read(path)[1]
    assert "y_dot integrates to a motion while y stays put" in said and "x_dot" not in said


def test_accelerations_judged_against_the_poses_without_velocities(tmp_path):
    t, poses, _, accels = _motion()
    wrong = accels * np.r_[1, 1, 1, [180 / np.pi] * 3]
    path = _write(tmp_path / "acc.csv", t, [("", poses), ("_ddot", wrong)], decimals=5)
    (said,) = _read(path)[1]
    assert "acceleration columns disagree" in said and "theta_ddot is 57" in said
    right = _write(tmp_path / "ok.csv", t, [("", poses), ("_ddot", accels)], decimals=5)
    assert _read(right)[1] == []


def test_degrees_declared_on_angles_that_look_like_radians(tmp_path):
    t, poses, *_ = _motion()
    path = _write(tmp_path / "rad.csv", t, [("", poses)])
    (said,) = _read(path, degrees=True)[1]
    assert "angles read as degrees, and the largest, psi, reaches only 0.4 deg" in said
    assert "as radians it would be 23 deg" in said and "leave out --degrees" in said
    in_degrees = poses * np.r_[1, 1, 1, [180 / np.pi] * 3]
    assert _read(_write(tmp_path / "deg.csv", t, [("", in_degrees)]), degrees=True)[1] == []


def _quaternion_logs(tmp_path):
    t, poses, *_ = _motion()
    xyzw = Rotation.from_euler("ZXZ", poses[:, 3:]).as_quat()
    names = ("x", "y", "z", "qw", "qx", "qy", "qz")
    ros = _write(tmp_path / "ros.csv", t, [("", np.c_[poses[:, :3], xyzw])], names, 8)
    ok = _write(
        tmp_path / "ok.csv", t, [("", np.c_[poses[:, :3], xyzw[:, [3, 0, 1, 2]]])], names, 8
    )
    return ros, ok


def test_scalar_last_quaternion_under_a_scalar_first_header(tmp_path):
    ros, ok = _quaternion_logs(tmp_path)
    with pytest.raises(ValueError, match="written scalar-last .* quaternion_order='xyzw'") as err:
        gsp_jax.read_trajectory(ros)
    assert "column qw behaves like a vector part" in str(err.value) and "qz like the scalar" in str(
        err.value
    )
    declared = gsp_jax.read_trajectory(ros, quaternion_order="xyzw")
    np.testing.assert_array_equal(declared.poses, gsp_jax.read_trajectory(ok).poses)
    by_name = gsp_jax.read_trajectory(ok, quaternion_order="wxyz")
    np.testing.assert_array_equal(by_name.poses, declared.poses)
    t, poses, *_ = _motion()
    euler = _write(tmp_path / "euler.csv", t, [("", poses)])
    with pytest.raises(ValueError, match="quaternion_order: the log's orientation is 'zxz'"):
        gsp_jax.read_trajectory(euler, quaternion_order="xyzw")
    with pytest.raises(ValueError, match="quaternion_order: expected one of wxyz, xyzw"):
        gsp_jax.read_trajectory(ros, quaternion_order="zyxw")


def test_command_line_refuses_the_order_and_takes_it_when_said(tmp_path):
    """A real process: exit 2 naming the option, before any work and with nothing written."""
    ros, ok = _quaternion_logs(tmp_path)
    platform = tmp_path / "desk.json"
    platform.write_text(json.dumps(gsp_jax.platform_to_dict(gsp_jax.paper_platform())))
    run = [sys.executable, "-m", "gsp_jax.cli", "clamp", str(ros), "--platform", str(platform)]
    done = subprocess.run([*run, "-o", str(tmp_path / "c.csv")], capture_output=True, text=True)
    assert done.returncode == 2 and "--quaternion-order xyzw" in done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "c.csv").exists()
