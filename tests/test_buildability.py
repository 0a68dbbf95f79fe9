"""Buildability: passive-joint angles, leg clearance and the layout's sanity, each checked
against a computation straight from the geometry (SciPy's rotations, brute-force distances,
a dense search for crossing edges), never through the library's own formulas; the platform
file's keys; and optimised designs at two scales that keep every constraint."""

import json
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import gsp_jax
from gsp_jax import cli, layout_check, polygon_crossings
from gsp_jax.internal import LEG_PAIRS, segment_distances_sq

#: spacing of the points, ``(|d1| + |d2|) / (2 (POINTS - 1))``, which the checks subtract.
POINTS = 401


def _desktop(**limits):
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.2, 0.8)
    return platform.replace(
        mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25, **limits
    )


#: SciPy's names of the orientation coordinates: intrinsic z, x', z'' (the paper's) and roll,
#: pitch, yaw about the fixed axes.
SCIPY_EULER = {"zxz": "ZXZ", "xyz": "xyz"}


def _world_anchors(platform, pose, parametrisation="zxz"):
    """A_i and B_i in the world frame at a pose, the rotation by SciPy."""
    R = Rotation.from_euler(SCIPY_EULER[parametrisation], pose[3:]).as_matrix()
    top = pose[:3] + np.asarray(platform.platform_anchors) @ R.T
    return np.asarray(platform.base_anchors), top, R


def _angles(platform, pose, parametrisation="zxz"):
    base, top, R = _world_anchors(platform, pose, parametrisation)
    u = (top - base) / np.linalg.norm(top - base, axis=-1, keepdims=True)
    axes_base = np.asarray(platform.base_joint_axes)
    axes_top = np.asarray(platform.platform_joint_axes) @ R.T
    cos_base = np.sum(u * axes_base, -1) / np.linalg.norm(axes_base, axis=-1)
    cos_top = -np.sum(u * axes_top, -1) / np.linalg.norm(axes_top, axis=-1)
    return np.arccos(np.clip(cos_base, -1, 1)), np.arccos(np.clip(cos_top, -1, 1))


def _grid_closest(a, b, c, d) -> tuple[int, int, float]:
    """The closest two of `POINTS` evenly spaced points along the segments ab and cd: their
    indices along each (0 and ``POINTS - 1`` are the ends) and their squared distance."""
    s = np.linspace(0, 1, POINTS)[:, None]
    P, Q = a + s * (b - a), c + s * (d - c)
    squared = np.sum((P[:, None] - Q[None]) ** 2, -1)
    k, m = np.unravel_index(np.argmin(squared), squared.shape)
    return int(k), int(m), float(squared[k, m])


def _brute_distance(a, b, c, d) -> float:
    """Least distance between the segments ab and cd, by points along each, less the points'
    spacing: never above the true distance, at most that spacing below it."""
    dense = np.sqrt(_grid_closest(a, b, c, d)[2])
    return dense - (np.linalg.norm(b - a) + np.linalg.norm(d - c)) / (2 * (POINTS - 1))


def _brute_clearance(starts, ends) -> float:
    """:func:`_brute_distance`, least over the 15 pairs of legs."""
    return min(
        _brute_distance(starts[i], ends[i], starts[j], ends[j])
        for i, j in zip(*LEG_PAIRS, strict=True)
    )


def _edges_apart(points) -> float:
    """Least distance between two non-neighbouring edges of the closed polygon (z ignored),
    by points along each, less their spacing: > 0 only for a simple polygon."""
    xy = np.asarray(points, dtype=float)[:, :2]
    n = len(xy)
    return min(
        _brute_distance(xy[k], xy[(k + 1) % n], xy[m], xy[(m + 1) % n])
        for k in range(n)
        for m in range(k + 2, n - (k == 0))
    )


def _poses(platform, n, seed):
    home = 0.2 if float(gsp_jax.characteristic_length(platform)) < 1 else 2.5
    size = 0.03 if home < 1 else 0.4
    return np.asarray(
        gsp_jax.sample_poses(
            jax.random.key(seed),
            n,
            jnp.array([0.0, 0.0, home, 0.1, 0.3, -0.1]),
            translation=size,
            rotation=0.3,
        )
    )


@pytest.mark.parametrize("scale", ["desktop", "paper"])
def test_joint_angles_and_clearance_from_the_geometry(scale):
    """Tilted joint axes, per-leg limits that some poses break, a leg diameter that some
    poses break: angles, clearances and flags as the geometry gives them."""
    rng = np.random.default_rng(3)
    tilt = np.c_[rng.normal(scale=0.2, size=(6, 2)), np.ones(6)]
    start = _desktop() if scale == "desktop" else gsp_jax.paper_platform()
    platform = start.replace(
        base_joint_axes=tilt,  # not unit: normalised on construction
        platform_joint_axes=-tilt[::-1],
        base_joint_limit=np.deg2rad([40, 45, 50, 55, 60, 65]),
        platform_joint_limit=np.deg2rad(55),
    )
    poses = _poses(platform, 64, seed=1)
    zeros = np.zeros_like(poses)
    analysis = gsp_jax.force_analysis(platform, poses, zeros, zeros)
    clearances = []
    for k, pose in enumerate(poses):
        base, top = _angles(platform, pose)
        np.testing.assert_allclose(analysis.base_joint_angles[k], base, rtol=0, atol=1e-12)
        np.testing.assert_allclose(analysis.platform_joint_angles[k], top, rtol=0, atol=1e-12)
        within = np.all(base <= platform.base_joint_limit) & np.all(
            top <= platform.platform_joint_limit
        )
        assert bool(analysis.joints_ok[k]) == within
        A, B, _ = _world_anchors(platform, pose)
        clearance = float(analysis.leg_clearance[k])
        brute = _brute_clearance(A, B)
        assert brute <= clearance + 1e-12 <= brute + 2 * np.max(np.linalg.norm(B - A)) / POINTS
        clearances.append(clearance)
    assert 0 < analysis.joints_ok.mean() < 1  # both outcomes are exercised
    diameter = float(np.median(clearances))
    clashing = gsp_jax.force_analysis(platform.replace(leg_diameter=diameter), poses, zeros, zeros)
    np.testing.assert_array_equal(clashing.legs_clear, np.asarray(clearances) >= diameter)
    np.testing.assert_array_equal(
        clashing.ok, analysis.ok & clashing.legs_clear
    )  # ok: finite, within stroke, not near-singular, joints within limits and legs clear


def test_segment_distances_in_special_positions():
    """Parallel, collinear, crossing and anchor-sharing legs, against distances worked out by
    hand."""
    starts = np.zeros((6, 3))
    ends = np.tile([0.0, 0.0, 1.0], (6, 1))
    starts[1], ends[1] = [0.3, 0, 0.5], [0.3, 0, 1.5]  # parallel to leg 0, overlapping in z
    starts[2], ends[2] = [0.0, 0, 2.0], [0.0, 0, 3.0]  # collinear with leg 0, a gap of 1
    starts[3], ends[3] = [-1.0, 0.5, 0.5], [1.0, 0.5, 0.5]  # skew, closest inside both
    starts[4], ends[4] = [-1.0, 0, 0.25], [1.0, 0, 0.25]  # crosses leg 0
    starts[5], ends[5] = [0.0, 0, 1.0], [0.5, 0, 1.5]  # shares leg 0's upper end
    pairs = list(zip(*LEG_PAIRS, strict=True))
    d = dict(zip(pairs, np.sqrt(segment_distances_sq(starts, ends)), strict=True))
    assert d[0, 1] == pytest.approx(0.3, abs=1e-15)
    assert d[0, 2] == pytest.approx(1.0, abs=1e-15)
    assert d[0, 3] == pytest.approx(0.5, abs=1e-15)
    assert d[0, 4] == pytest.approx(0.0, abs=1e-15)
    assert d[0, 5] == pytest.approx(0.0, abs=1e-15)
    for (i, j), value in d.items():
        brute = _brute_distance(starts[i], ends[i], starts[j], ends[j])
        assert brute <= value + 1e-15 <= brute + 2 * np.sqrt(2) / (POINTS - 1)


def test_segment_distance_derivatives_match_finite_differences():
    """The distances' first derivatives (taken at the closest points held fixed) and second
    derivatives against central differences of the distances themselves, for pairs whose
    closest points are inside both segments, at an end of one, and at an end of each; forward
    and reverse mode agree."""
    rng = np.random.default_rng(7)
    starts = rng.normal(size=(6, 3))
    ends = starts + rng.normal(size=(6, 3))
    starts, ends = jnp.asarray(starts), jnp.asarray(ends)
    direction = jnp.asarray(rng.normal(size=(2, 6, 3)))
    h = 1e-6

    def along(step):
        return segment_distances_sq(starts + step * direction[0], ends + step * direction[1])

    jvp = jax.jvp(along, (0.0,), (1.0,))[1]
    differences = (along(h) - along(-h)) / (2 * h)
    np.testing.assert_allclose(jvp, differences, rtol=1e-6, atol=1e-8)
    vjp = jax.jacrev(along)(0.0)
    np.testing.assert_allclose(vjp, jvp, rtol=1e-12, atol=1e-14)
    # Second derivatives differentiate the rule with the closest points moving (holding them
    # fixed would be wrong where they are interior): forward over forward and forward over
    # reverse against second central differences (h = 1e-4: truncation ~h², round-off
    # ~eps/h² of O(1) distances).
    h2 = 1e-4
    second = (along(h2) - 2 * along(0.0) + along(-h2)) / h2**2
    for twice in (jax.jacfwd(jax.jacfwd(along)), jax.jacfwd(jax.jacrev(along))):
        np.testing.assert_allclose(twice(0.0), second, rtol=1e-5, atol=1e-6)
    # The pairs cover every kind of closest point (interior / an end / both ends).
    starts_np, ends_np = np.asarray(starts), np.asarray(ends)
    kinds = set()
    for i, j in zip(*LEG_PAIRS, strict=True):
        k, m, _ = _grid_closest(starts_np[i], ends_np[i], starts_np[j], ends_np[j])
        kinds.add(sum(index in (0, POINTS - 1) for index in (k, m)))
    assert kinds == {0, 1, 2}


def test_polygon_crossings_and_layout():
    platform = _desktop()
    assert polygon_crossings(platform.base_anchors) == []
    assert _edges_apart(platform.base_anchors) > 0
    swapped = np.asarray(platform.platform_anchors)[[0, 2, 1, 3, 4, 5]]
    assert polygon_crossings(swapped) != [] and _edges_apart(swapped) <= 0
    check = layout_check(platform, home_z=0.2)
    assert check.ok and check.vertical_gap == pytest.approx(0.2)
    assert not layout_check(platform, home_z=-0.01).base_below_platform


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("base_joint_limit", 40, r"base_joint_limit: a cone half-angle in \(0, pi\] .*degrees\?"),
        ("platform_joint_limit", [0.5] * 5, "platform_joint_limit"),
        ("leg_diameter", -0.01, "leg_diameter: must be >= 0"),
        ("base_joint_axes", [[0, 0, 1]] * 5 + [[0, 0, 0]], "base_joint_axes: axis 6 has zero"),
    ],
)
def test_platform_file_keys_refused_by_name(tmp_path, key, value, message):
    data = gsp_jax.platform_to_dict(_desktop()) | {key: value}
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=message):
        gsp_jax.load_platform(path)


def test_platform_file_keys_round_trip(tmp_path):
    path = tmp_path / "p.json"
    data = {k: v for k, v in gsp_jax.platform_to_dict(_desktop()).items() if "joint" not in k}
    data |= {"base_joint_limit": 0.7, "platform_joint_axes": [[0, 0, -2]] * 6}
    path.write_text(json.dumps(data | {"leg_diameter": 0.012}))
    platform = gsp_jax.load_platform(path)
    np.testing.assert_array_equal(platform.base_joint_limit, [0.7] * 6)
    np.testing.assert_array_equal(platform.platform_joint_limit, [np.pi] * 6)
    np.testing.assert_array_equal(platform.platform_joint_axes, [[0, 0, -1]] * 6)
    np.testing.assert_array_equal(platform.base_joint_axes, [[0, 0, 1]] * 6)
    again = gsp_jax.load_platform(gsp_jax.write_platform_json(tmp_path / "q.json", platform))
    assert float(again.leg_diameter) == 0.012


def _independent_check(platform, poses, home_z, parametrisation) -> dict:
    """The optimised design's buildability over the problem's poses, from the geometry."""
    angles = [_angles(platform, pose, parametrisation) for pose in poses]
    clearance = min(
        _brute_clearance(*_world_anchors(platform, pose, parametrisation)[:2]) for pose in poses
    )
    return {
        "base_angle": max(float(np.max(a[0] - platform.base_joint_limit)) for a in angles),
        "top_angle": max(float(np.max(a[1] - platform.platform_joint_limit)) for a in angles),
        "clearance": clearance - float(platform.leg_diameter),
        "base_edges": _edges_apart(platform.base_anchors),
        "top_edges": _edges_apart(platform.platform_anchors),
        "gap": float(np.min(np.asarray(platform.platform_anchors)[:, 2]) + home_z)
        - float(np.max(np.asarray(platform.base_anchors)[:, 2])),
    }


@pytest.fixture(scope="module")
def desktop_files(tmp_path_factory):
    """The desktop machine with joint limits and a leg diameter in its file, and a 2 s
    heave-and-roll log at 500 Hz printed to 5 decimals (the start reaches 22° at the base
    joints, 26° at the platform's, and keeps its legs 0.059 m apart)."""
    folder = tmp_path_factory.mktemp("desktop")
    limits = {"base_joint_limit": 0.52, "platform_joint_limit": 0.61, "leg_diameter": 0.02}
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3).replace(
        mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25
    )
    platform_file = folder / "desktop.json"
    platform_file.write_text(json.dumps(gsp_jax.platform_to_dict(platform) | limits))
    t = np.arange(1001) / 500
    z = 0.2 + 0.01 * np.sin(2 * np.pi * t)
    roll = np.deg2rad(5) * np.sin(np.pi * t)
    rows = ["t,x,y,z,roll,pitch,yaw"]
    rows += [f"{a:.5f},0,0,{b:.5f},{c:.5f},0,0" for a, b, c in zip(t, z, roll, strict=True)]
    log = folder / "heave_roll.csv"
    log.write_text("\n".join(rows) + "\n")
    return platform_file, log


def _optimise(argv, out, capsys):
    code = cli.main([*argv, "--json", "--no-plot", "--out", str(out)])
    captured = capsys.readouterr()
    return code, captured


def _assert_buildable(platform_file, trajectory, parametrisation):
    """Every constraint of the written design holds by the independent check."""
    design = gsp_jax.load_platform(platform_file)
    poses, _, _ = gsp_jax.sample_spline(trajectory, gsp_jax.dense_times(trajectory, 4))
    poses = np.asarray(poses)[:: max(1, len(poses) // 150)]
    home_z = float(np.mean(np.asarray(trajectory.values)[:, 2]))
    margins = _independent_check(design, poses, home_z, parametrisation)
    assert margins["base_angle"] <= 0 and margins["top_angle"] <= 0, margins
    assert margins["clearance"] >= 0 and margins["gap"] > 0, margins
    assert margins["base_edges"] > 0 and margins["top_edges"] > 0, margins


def test_desktop_defaults_keep_a_buildable_design(desktop_files, tmp_path, capsys):
    platform_file, log = desktop_files
    out = tmp_path / "out"
    argv = ["optimise", "--platform", str(platform_file), "--trajectory", str(log)]
    code, captured = _optimise([*argv, "--steps", "60", "--smooth", "10"], out, capsys)
    assert code == 0, captured.err
    data = json.loads(captured.out)
    assert "L = 0.1 m" in captured.err and "least anchor spacing 0.02955 m" in captured.err
    assert "base joints: within 29.79 to 29.79 deg of their axes" in captured.err
    assert "legs: axes at least 0.02 m apart (leg_diameter)" in captured.err
    assert data["states"] == 1000 and data["sampling"] == "by content"
    assert data["check_samples_per_interval"] == 20
    assert data["improved"] and all(c["met"] for c in data["constraints"].values())
    for name in ("base_joint_angle", "platform_joint_angle", "leg_clearance"):
        assert name in data["constraints"]
    assert data["after"]["max_condition_number"] < 0.8 * data["before"]["max_condition_number"]
    log_data = gsp_jax.read_trajectory(log)
    spline = gsp_jax.fit_spline(log_data.times, log_data.poses, boundary="natural")
    _assert_buildable(out / "optimised_platform.json", spline, "xyz")


def test_paper_scale_defaults_keep_a_buildable_design(tmp_path, capsys):
    """The paper's machine and track with joint limits its start just meets (42° and 62°
    reached) and legs 0.1 m thick: the start goes near-singular; the design does not, and
    stays buildable."""
    limits = {"base_joint_limit": 0.785, "platform_joint_limit": 1.134, "leg_diameter": 0.1}
    platform_file = tmp_path / "paper.json"
    data = gsp_jax.platform_to_dict(gsp_jax.paper_platform()) | limits
    platform_file.write_text(json.dumps(data))
    argv = ["optimise", "--platform", str(platform_file), "--steps", "60"]
    code, captured = _optimise([*argv, "--check-samples", "40"], tmp_path / "out", capsys)
    assert code == 0, captured.err
    report = json.loads(captured.out)
    assert report["improved"] and all(c["met"] for c in report["constraints"].values())
    assert (
        report["before"]["near_singular_intervals"]
        and not report["after"]["near_singular_intervals"]
    )
    _assert_buildable(tmp_path / "out" / "optimised_platform.json", gsp_jax.paper_track(), "zxz")


def test_a_joint_limit_no_layout_meets_exits_1_and_writes_nothing(desktop_files, tmp_path, capsys):
    """Platform joints held within 1° of their axes while the platform rolls 5°: the axes
    turn with the platform, the legs hardly do, so no layout meets it."""
    platform_file, log = desktop_files
    strict = tmp_path / "strict.json"
    strict.write_text(
        json.dumps(json.loads(platform_file.read_text()) | {"platform_joint_limit": 0.0175})
    )
    out = tmp_path / "out"
    argv = ["optimise", "--platform", str(strict), "--trajectory", str(log), "--steps", "5"]
    assert cli.main([*argv, "--out", str(out)]) == 1
    captured = capsys.readouterr()
    assert "noise" in captured.err  # the 5-decimal log's accelerations, unsmoothed
    assert re.search(
        r"no better design: the best design breaks [a-z_, ]*platform_joint_angle", captured.err
    )
    assert "platform_joint_angle      BROKEN" in captured.out
    assert not out.exists() or not any(out.iterdir())


def test_buildability_plot_draws_each_design_and_its_limits(tmp_path):
    """One curve per design and axis, one dashed line per distinct limit (the designs share
    the platform limits here, so one black line each), and the polygons from above."""
    from gsp_jax import plotting

    platform = _desktop(base_joint_limit=0.6, leg_diameter=0.02)
    other = platform.replace(platform_anchors=0.9 * np.asarray(platform.platform_anchors))
    poses = _poses(platform, 5, seed=2)
    zeros = np.zeros_like(poses)
    designs = {
        name: (p, gsp_jax.force_analysis(p, poses, zeros, zeros))
        for name, p in [("start", platform), ("other", other)]
    }
    fig = plotting.plot_buildability(np.arange(5.0), designs, title="t")
    ax_base, ax_top_joint, ax_clear, ax_plan = fig.axes
    dashed = [line for line in ax_base.lines if line.get_linestyle() == "--"]
    assert len(ax_base.lines) == 3 and len(dashed) == 1
    assert dashed[0].get_ydata()[0] == pytest.approx(np.rad2deg(0.6))
    assert len(ax_top_joint.lines) == 2  # no platform limit set: none drawn
    np.testing.assert_allclose(
        ax_clear.lines[0].get_ydata(), 1e3 * np.asarray(designs["start"][1].leg_clearance)
    )
    assert len(ax_plan.lines) == 4  # two polygons per design
    assert plotting.save(fig, tmp_path / "b.png").read_bytes()[:4] == b"\x89PNG"
