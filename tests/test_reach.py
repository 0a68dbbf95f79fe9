"""Reachability and the nearest reachable pose, against independent computations: the stroke's
edge by bisection on the leg lengths alone (NumPy geometry), every reachable point of the path
no nearer to the command, and the rotary case's checks."""

import jax.numpy as jnp
import numpy as np
import pytest
from rotary_machines import desktop_rotary

import gsp_jax


@pytest.fixture(scope="module")
def prismatic():
    """A desktop positioner (radii 0.12 and 0.08 m, legs ~0.2 m, stroke ±3 cm), no joint or
    clearance limits: only the stroke (and singularity) can bind."""
    return gsp_jax.semi_regular_platform(
        0.12, 0.08, 0.15, 0.45, leg_min=0.17, leg_max=0.23, mass=1.0, inertia=1e-3 * np.eye(3)
    )


def _rotation(angles):
    psi, theta, phi = angles

    def rz(a):
        return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])

    rx = np.array(
        [[1, 0, 0], [0, np.cos(theta), -np.sin(theta)], [0, np.sin(theta), np.cos(theta)]]
    )
    return rz(psi) @ rx @ rz(phi)


def _lengths(platform, p, R):
    legs = p + np.asarray(platform.platform_anchors) @ R.T - np.asarray(platform.base_anchors)
    return np.linalg.norm(legs, axis=-1)


def test_home_is_mid_stroke(prismatic):
    home = gsp_jax.home_pose(prismatic)
    np.testing.assert_allclose(_lengths(prismatic, home[:3], _rotation(home[3:])), 0.2, atol=1e-12)


def test_clamped_to_the_stroke_edge_found_by_lengths_alone(prismatic):
    """Commands beyond the stroke (pure translations, so the path's orientation stays home's):
    the clamped pose is where the path leaves [leg_min, leg_max], by NumPy bisection on the
    lengths (inside it by less than 1e-7 of the path), every reachable sample of the path no nearer the command."""
    home = gsp_jax.home_pose(prismatic)
    R = _rotation(home[3:])
    commands = home + np.array(
        [[0.0, 0.0, 0.05, 0, 0, 0], [0.15, 0.0, 0.0, 0, 0, 0], [0.06, -0.08, -0.04, 0, 0, 0]]
    )
    result = gsp_jax.nearest_reachable(prismatic, commands)
    assert list(result.status_names) == ["clamped"] * 3
    assert list(result.limited_by_names) == ["stroke"] * 3
    for command, fraction, pose in zip(commands, result.fraction, result.poses, strict=True):

        def inside(t, command=command):
            lengths = _lengths(prismatic, home[:3] + t * (command[:3] - home[:3]), R)
            return np.all((lengths >= 0.17) & (lengths <= 0.23))

        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if inside(mid) else (lo, mid)
        # inside the edge by the √eps floor on the margins (1.5e-8 of the stroke), no more
        assert 0 <= lo - float(fraction) < 1e-7
        distance = np.linalg.norm(np.asarray(pose)[:3] - command[:3])
        samples = np.linspace(0, 1, 1001)
        feasible = [t for t in samples if inside(t)]
        gaps = [
            np.linalg.norm(home[:3] + t * (command[:3] - home[:3]) - command[:3]) for t in feasible
        ]
        assert distance <= min(gaps) + 1e-12
    assert bool(np.all(np.asarray(gsp_jax.reachable(prismatic, result.poses).reachable)))


def test_reachable_poses_come_back_unchanged_and_nan_is_refused(prismatic):
    home = gsp_jax.home_pose(prismatic)
    # three poses, as the other tests': the same compiled programs
    poses = np.stack([home, home + np.array([0.005, 0, 0, 0, 0.05, 0]), home])
    verdict = gsp_jax.reachable(prismatic, poses)
    assert list(np.asarray(verdict.reachable)) == [True, True, True]
    with pytest.raises(ValueError, match="poses: contains NaN"):
        gsp_jax.reachable(prismatic, home * np.nan)
    result = gsp_jax.nearest_reachable(prismatic, poses)
    assert list(result.status_names) == ["ok", "ok", "ok"]
    np.testing.assert_array_equal(np.asarray(result.poses), poses)
    with pytest.raises(ValueError, match="margin: a fraction"):
        gsp_jax.nearest_reachable(prismatic, poses, margin=1.5)


def test_margin_shrinks_the_range(prismatic):
    """With margin 0.1 the stroke check binds 10 % of the stroke (6 mm) inside its ends."""
    home = gsp_jax.home_pose(prismatic)
    command = home + np.array([0.0, 0.0, 0.05, 0, 0, 0])
    result = gsp_jax.nearest_reachable(prismatic, np.stack([command] * 3), margin=0.1)
    lengths = _lengths(prismatic, np.asarray(result.poses)[0, :3], _rotation(home[3:]))
    np.testing.assert_allclose(lengths.max(), 0.23 - 0.006, atol=1e-9)


def test_rotary_commands_are_clamped_inside_every_check():
    """Random commands about a servo platform's home: the clamped poses pass every check, the
    reasons name the failing ones, and the fractions lie in [0, 1)."""
    platform = desktop_rotary()
    home = gsp_jax.home_pose(platform)
    rng = np.random.default_rng(0)
    commands = home + rng.uniform(-1, 1, (64, 6)) * np.array([0.05, 0.05, 0.05, 0.4, 0.4, 0.4])
    before = gsp_jax.reachable(platform, commands)
    assert 0 < np.mean(np.asarray(before.reachable)) < 0.5
    assert set("+".join(before.reasons).split("+")) - {""} <= set(gsp_jax.CHECKS)
    result = gsp_jax.nearest_reachable(platform, commands)
    status = np.asarray(result.status)
    assert np.array_equal(status == 0, np.asarray(before.reachable))
    after = gsp_jax.reachable(platform, result.poses)
    assert bool(np.all(np.asarray(after.reachable)))
    clamped = status == 1
    assert np.all(
        (np.asarray(result.fraction)[clamped] >= 0) & (np.asarray(result.fraction)[clamped] < 1)
    )
    np.testing.assert_array_equal(
        np.asarray(result.poses)[~clamped], np.asarray(commands)[~clamped]
    )
    assert jnp.asarray(result.poses).dtype == jnp.float64


def test_clamp_command_keeps_the_input_columns(tmp_path, capsys):
    """A roll-pitch-yaw log in degrees, rounded to 0.1 mm: the output has its columns, the
    reachable rows as they were and the clamped ones as the library's, in degrees."""
    from gsp_jax import cli

    platform = desktop_rotary()
    path = tmp_path / "servo.json"
    gsp_jax.write_platform_json(path, platform)
    t = np.arange(64) * 0.003  # 64 rows, as the rotary test's commands: the same programs
    z = 0.1126 + 0.04 * np.sin(2 * np.pi * 2.5 * t)
    pitch = 10.0 * np.sin(2 * np.pi * 5 * t)
    rows = np.column_stack([t, 0 * t, 0 * t, np.round(z, 4), 0 * t, pitch, 0 * t])
    traj = tmp_path / "log.csv"
    np.savetxt(traj, rows, delimiter=",", header="t,x,y,z,roll,pitch,yaw", comments="", fmt="%.4f")
    out = tmp_path / "clamped.csv"
    assert cli.main(["clamp", str(traj), "--platform", str(path), "-o", str(out), "--degrees"]) == 0
    assert "Clamped" in capsys.readouterr().out
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["t", "x", "y", "z", "roll", "pitch", "yaw", "clamped", "limited_by"]
    table = np.genfromtxt(out, delimiter=",", skip_header=1, dtype=None, encoding=None)
    clamped = np.array([row[7] for row in table]) == 1
    poses = np.array([[row[k] for k in range(1, 7)] for row in table], float)
    log = gsp_jax.read_trajectory(traj, degrees=True)
    expected = gsp_jax.nearest_reachable(platform, log.poses, parametrisation="xyz")
    assert 0 < clamped.sum() < len(t)
    np.testing.assert_array_equal(clamped, np.asarray(expected.status) == 1)
    poses[:, 3:] = np.deg2rad(poses[:, 3:])
    np.testing.assert_allclose(poses, np.asarray(expected.poses), atol=1e-12)


def test_datasheet_travel_against_lengths_alone(prismatic, tmp_path, capsys):
    """Where only the stroke binds, each travel end is where a leg length leaves [leg_min,
    leg_max] (NumPy bisection on the lengths: x and yaw to 1e-6 of the range); the command
    writes the issue's JSON keys and a plot."""
    import json

    from gsp_jax import cli

    sheet = gsp_jax.datasheet(prismatic)
    home = sheet.home
    R = _rotation(home[3:])

    def inside(p, rot):
        lengths = _lengths(prismatic, p, rot)
        return np.all((lengths >= 0.17) & (lengths <= 0.23))

    def edge(moved, top):
        lo, hi = 0.0, top
        for _ in range(60):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if moved(mid) else (lo, mid)
        return lo

    x_end = edge(lambda t: inside(home[:3] + [t, 0, 0], R), 0.5)
    c, s = np.cos, np.sin
    yaw_end = edge(
        lambda a: inside(home[:3], np.array([[c(a), -s(a), 0], [s(a), c(a), 0], [0, 0, 1]]) @ R),
        np.pi,
    )
    np.testing.assert_allclose(sheet.travel[0, 1], x_end, atol=1e-6 * x_end)
    np.testing.assert_allclose(sheet.travel[5, 1], yaw_end, atol=1e-6 * yaw_end)
    assert tuple(sheet.limited_by[0]) == ("stroke", "stroke")
    assert sheet.volume > 0 and np.all(sheet.max_tilt > 0)

    path = tmp_path / "desktop.json"
    gsp_jax.write_platform_json(path, prismatic)
    out, plot = tmp_path / "sheet.json", tmp_path / "sheet.png"
    args = ["datasheet", "--platform", str(path), "--json", str(out), "--plot", str(plot)]
    assert cli.main(args) == 0
    assert "Datasheet" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert set(data) == {"home", "pivot", "travel", "tilt", "workspace"}
    assert set(data["travel"]) == {"x", "y", "z", "roll", "pitch", "yaw"}
    assert data["travel"]["x"]["limited_by"] == ["stroke", "stroke"]
    np.testing.assert_allclose(data["travel"]["x"]["range"], sheet.travel[0], rtol=1e-12)
    assert plot.stat().st_size > 10_000
