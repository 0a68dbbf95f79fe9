"""`gsp-jax forces` and `gsp-jax workspace` on users' own files, and their bad input."""

import csv
import json
import re

import jax
import numpy as np
import pytest

import gsp_jax
from gsp_jax import cli
from gsp_jax.internal import BUILD_COLUMNS


@pytest.fixture
def files(tmp_path):
    platform = tmp_path / "platform.json"
    platform.write_text(json.dumps(gsp_jax.platform_to_dict(gsp_jax.paper_platform())))
    t = np.linspace(0.0, 5.0, 26)
    poses, _, _ = gsp_jax.sample_spline(gsp_jax.paper_track(5.0), t)
    poses = np.asarray(poses)
    traj = tmp_path / "traj.csv"
    with traj.open("w") as f:
        f.write("t,x,y,z,psi,theta,phi\n")
        for ti, p in zip(t, poses, strict=True):
            f.write(",".join(repr(float(v)) for v in [ti, *p[:3], *np.rad2deg(p[3:])]) + "\n")
    return tmp_path, platform, traj, t, poses


def test_forces_command(files, capsys):
    tmp, platform, traj, t, poses = files
    out, plot = tmp / "out.csv", tmp / "f.png"
    code = cli.main(
        [
            "forces",
            str(traj),
            "--platform",
            str(platform),
            "-o",
            str(out),
            "--plot",
            str(plot),
            "--degrees",
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    assert "Actuator sizing" in captured.out
    assert "near-singular at t =" in captured.err  # the dense check reports the crossings
    with out.open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == [
        "t",
        *[f"Q{i}" for i in range(1, 7)],
        "condition_number",
        "near_singular",
        "within_stroke",
        *BUILD_COLUMNS,
    ]
    data = np.array(rows[1:], float)
    np.testing.assert_allclose(data[:, 0], t)
    spline = gsp_jax.fit_spline(t, poses, boundary="natural")
    rho, rho_dot, rho_ddot = gsp_jax.sample_spline(spline, t)
    ref = gsp_jax.force_analysis(gsp_jax.paper_platform(), rho, rho_dot, rho_ddot)
    np.testing.assert_allclose(data[:, 1:7], ref.forces, rtol=1e-9)
    np.testing.assert_array_equal(data[:, 8], np.asarray(ref.near_singular, float))
    np.testing.assert_array_equal(data[:, 9], np.asarray(ref.within_stroke, float))
    np.testing.assert_array_equal(data[:, 10:12], 1.0)  # no joint limits nor leg diameter set
    np.testing.assert_allclose(data[:, 12], np.max(ref.base_joint_angles, -1), rtol=1e-12)
    np.testing.assert_allclose(data[:, 14], ref.leg_clearance, rtol=1e-12)
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_workspace_command(files, capsys):
    tmp, platform, *_ = files
    out, plot = tmp / "map.csv", tmp / "map.png"
    args = ["workspace", "--platform", str(platform), "-o", str(out), "--plot", str(plot)]
    assert cli.main([*args, "--x", "-1", "1", "--y", "-1", "1", "--z", "2.5", "--n", "7"]) == 0
    with out.open() as f:
        rows = list(csv.reader(f))
    assert len(rows) == 1 + 49 and rows[0][6] == "condition_number"
    assert plot.read_bytes()[:4] == b"\x89PNG"
    tilt = ["--position", "0", "0", "2.5", "--tilt", "30", "--degrees", "--n", "5"]
    assert cli.main([*args, *tilt]) == 0
    assert "Workspace map: 25 poses" in capsys.readouterr().out


def _bad(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("platform_text", "suffix", "message"),
    [
        (
            '{"base_anchors": [[1,0,0],[0,1,0],[-1,0,0],[0,-1,0],[1,1,0]], "platform_anchors": [[0,0,0]]}',
            ".json",
            r"Platform.base_anchors: expected shape \(6, 3\), got \(5, 3\)",
        ),
        (None, ".json", "Platform.inertia: not positive-definite"),
        ('{"base_anchors": 1', ".json", "not valid JSON"),
        ('{"base_anchor": []}', ".json", "unknown key"),
        ("mass = 3.0\n", ".toml", "missing required key"),
    ],
)
def test_bad_platform_file_exits_2_and_writes_nothing(
    files, capsys, platform_text, suffix, message
):
    tmp, platform, traj, *_ = files
    if platform_text is None:
        data = json.loads(platform.read_text())
        data["inertia"] = [[1, 0, 0], [0, -1, 0], [0, 0, 1]]
        platform_text = json.dumps(data)
    bad = _bad(tmp, "bad" + suffix, platform_text)
    out = tmp / "never.csv"
    assert cli.main(["forces", str(traj), "--platform", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert "Traceback" not in err
    assert not out.exists()


def test_toml_platform(files, capsys):
    tmp, platform, traj, *_ = files
    data = json.loads(platform.read_text())
    lines = [f"{k} = {json.dumps(v)}" for k, v in data.items()]
    toml = _bad(tmp, "p.toml", "\n".join(lines) + "\n")
    assert (
        cli.main(
            ["forces", str(traj), "--platform", str(toml), "-o", str(tmp / "o.csv"), "--degrees"]
        )
        == 0
    )


def test_bad_trajectory_exits_2(files, capsys):
    tmp, platform, *_ = files
    bad = _bad(tmp, "bad.csv", "t,x,y,z,psi,theta\n0,0,0,2,0,0\n")
    out = tmp / "never.csv"
    assert cli.main(["forces", str(bad), "--platform", str(platform), "-o", str(out)]) == 2
    assert "missing column(s) phi" in capsys.readouterr().err
    assert not out.exists()


def test_degrees_declared_as_radians_warns(files, capsys):
    tmp, platform, traj, *_ = files
    assert (
        cli.main(["forces", str(traj), "--platform", str(platform), "-o", str(tmp / "o.csv")]) == 0
    )
    assert "read as radians" in capsys.readouterr().err


def test_console_script_exit_status_for_usage(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["forces"])
    assert exc.value.code == 2


def test_load_platform_round_trip(tmp_path):
    platform = gsp_jax.paper_platform()
    path = tmp_path / "p.json"
    path.write_text(json.dumps(gsp_jax.platform_to_dict(platform)))
    loaded = gsp_jax.load_platform(path)
    for a, b in zip(
        jax.tree_util.tree_leaves(loaded), jax.tree_util.tree_leaves(platform), strict=True
    ):
        np.testing.assert_array_equal(a, b)


def test_tilt_grid_tilts_without_net_twist():
    from gsp_jax import tilt_grid

    position = np.array([0.1, -0.2, 2.5])
    poses, psi, theta = tilt_grid(position, 0.5, 5)
    assert poses.shape == (5, 5, 6)
    np.testing.assert_allclose(psi, np.linspace(-np.pi, np.pi, 5), rtol=1e-15)
    np.testing.assert_allclose(theta, [0.0, 0.125, 0.25, 0.375, 0.5], rtol=1e-15)
    np.testing.assert_allclose(poses[..., :3], np.broadcast_to(position, (5, 5, 3)), rtol=1e-15)
    np.testing.assert_allclose(poses[..., 3], psi[:, None] + 0 * theta, rtol=1e-15)
    np.testing.assert_allclose(poses[..., 4], theta + 0 * psi[:, None], rtol=1e-15)
    np.testing.assert_allclose(poses[..., 5], -poses[..., 3], rtol=1e-15)  # φ = -ψ
    for i, j in [(0, 0), (1, 4), (3, 2)]:
        R = np.asarray(gsp_jax.rotation_matrix(poses[i, j, 3:]))
        assert R[2, 2] == pytest.approx(np.cos(theta[j]), abs=1e-12)  # z tilted by θ
        assert R[1, 0] - R[0, 1] == pytest.approx(0.0, abs=1e-12)  # no turn about z


def test_plane_grid_positions_at_one_orientation():
    from gsp_jax import plane_grid

    orientation = np.array([0.1, 0.2, -0.3])
    poses, x, y = plane_grid(orientation, (-1.0, 1.0), (0.0, 0.5), 2.5, 3)
    assert poses.shape == (3, 3, 6)
    np.testing.assert_allclose(x, [-1.0, 0.0, 1.0], rtol=1e-15)
    np.testing.assert_allclose(y, [0.0, 0.25, 0.5], rtol=1e-15)
    np.testing.assert_allclose(poses[..., 0], x[:, None] + 0 * y, rtol=1e-15)
    np.testing.assert_allclose(poses[..., 1], y + 0 * x[:, None], rtol=1e-15)
    np.testing.assert_allclose(poses[..., 2], 2.5, rtol=1e-15)
    np.testing.assert_allclose(poses[..., 3:], np.broadcast_to(orientation, (3, 3, 3)), rtol=1e-15)
