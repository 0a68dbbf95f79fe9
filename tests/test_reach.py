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
    result = gsp_jax.nearest_reachable(prismatic, commands, refine=0)  # the path's edge alone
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
    """Random commands about a servo platform's home (roll-pitch-yaw, as the clamp command's
    log below: one compiled program for both): the clamped poses pass every check, the reasons
    name the failing ones, the fractions lie in [0, 1), the slide never moves away."""
    platform = desktop_rotary()
    home = gsp_jax.home_pose(platform, "xyz")
    rng = np.random.default_rng(0)
    commands = home + rng.uniform(-1, 1, (64, 6)) * np.array([0.03, 0.03, 0.03, 0.12, 0.12, 0.3])
    before = gsp_jax.reachable(platform, commands, parametrisation="xyz")  # 30 % reachable
    assert 0 < np.mean(np.asarray(before.reachable)) < 0.5
    assert set("+".join(before.reasons).split("+")) - {""} <= set(gsp_jax.CHECKS)
    result = gsp_jax.nearest_reachable(platform, commands, parametrisation="xyz")
    status = np.asarray(result.status)
    assert np.array_equal(status == 0, np.asarray(before.reachable))
    after = gsp_jax.reachable(platform, result.poses, parametrisation="xyz")
    assert bool(np.all(np.asarray(after.reachable)))
    clamped = status == 1
    assert np.all(
        (np.asarray(result.fraction)[clamped] >= 0) & (np.asarray(result.fraction)[clamped] < 1)
    )
    np.testing.assert_array_equal(
        np.asarray(result.poses)[~clamped], np.asarray(commands)[~clamped]
    )
    assert jnp.asarray(result.poses).dtype == jnp.float64
    distance, path = np.asarray(result.distance), np.asarray(result.path_distance)
    assert np.all(distance <= path * (1 + 1e-12))  # equal where no step was kept (to rounding)
    assert np.mean(distance[clamped] < 0.99 * path[clamped]) > 0.5  # most slide 1 % or more


def test_nearest_pose_against_slsqp_on_the_lengths(prismatic):
    """Commands past the stroke in position and orientation together: the slide along the edge
    ends where SciPy's SLSQP, minimising the metric under the twelve stroke constraints of the
    NumPy leg lengths (started from the command, home and a third of the way), does, to 1e-6
    of the distance and 5 nm, and nearer than the path's edge."""
    from scipy.optimize import minimize

    home = gsp_jax.home_pose(prismatic)
    ell = float(gsp_jax.characteristic_length(prismatic))
    offsets = np.array([[0.04, 0.0, 0.0, 0.0, 0.25, 0.0], [0.0, 0.05, 0.03, 0.2, 0.0, 0.3]])
    commands = np.concatenate([home + offsets, [home]])  # three poses: the shared program
    result = gsp_jax.nearest_reachable(prismatic, commands)
    assert list(result.status_names) == ["clamped", "clamped", "ok"]
    for k in range(2):
        p_c, R_c = commands[k, :3], _rotation(commands[k, 3:])

        def margins(y, p_c=p_c, R_c=R_c):
            lengths = _lengths(prismatic, p_c + y[:3], _rotvec(y[3:] / ell) @ R_c)
            return np.concatenate([lengths - 0.17, 0.23 - lengths])

        def chart(pose, p_c=p_c, R_c=R_c):
            turn = _rotation(pose[3:]) @ R_c.T
            angle = np.arccos(np.clip((np.trace(turn) - 1) / 2, -1, 1))
            axis = np.array(
                [turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]]
            )
            w = axis * angle / (2 * np.sin(angle)) if angle > 1e-12 else np.zeros(3)
            return np.concatenate([pose[:3] - p_c, ell * w])

        starts = [np.zeros(6), chart(home), chart(home + 0.3 * offsets[k])]
        best = min(
            np.linalg.norm(fit.x)
            for fit in (
                minimize(
                    lambda y: y @ y,
                    start,
                    jac=lambda y: 2 * y,
                    constraints=[{"type": "ineq", "fun": margins}],
                    method="SLSQP",
                    options={"maxiter": 500, "ftol": 1e-16},
                )
                for start in starts
            )
            if fit.success and np.all(margins(fit.x) >= -1e-10)
        )
        got = chart(np.asarray(result.poses[k]))
        assert np.all(margins(got) >= 0)
        # the library's pose lies inside the edge by twice the √eps floor (2e-9 m here)
        np.testing.assert_allclose(np.linalg.norm(got), best, rtol=1e-6, atol=5e-9)
        np.testing.assert_allclose(float(result.distance[k]), best, rtol=1e-6, atol=5e-9)
        assert float(result.distance[k]) < 0.95 * float(result.path_distance[k])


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
    # The same log in mm with --units mm: the output in mm, kept rows exactly as given.
    rows[:, 1:4] *= 1e3
    fmt = ["%.3f", "%.1f", "%.1f", "%.1f", "%.4f", "%.4f", "%.4f"]
    np.savetxt(traj, rows, delimiter=",", header="t,x,y,z,roll,pitch,yaw", comments="", fmt=fmt)
    argv = ["clamp", str(traj), "--platform", str(path), "-o", str(out), "--degrees"]
    assert cli.main([*argv, "--units", "mm"]) == 0, capsys.readouterr().err
    in_mm = np.genfromtxt(out, delimiter=",", skip_header=1, usecols=range(1, 8))
    np.testing.assert_array_equal(in_mm[:, 6] == 1, clamped)
    np.testing.assert_array_equal(in_mm[~clamped, :3], np.round(rows[~clamped, 1:4], 1))
    # 112.6 mm * 1e-3 and 0.1126 m differ by an ulp; the refinement's stopping leaves 1e-10 m
    np.testing.assert_allclose(in_mm[:, :3] * 1e-3, poses[:, :3], atol=1e-9)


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
    path.write_text(json.dumps(gsp_jax.platform_to_dict(prismatic) | RATED))
    out, plot = tmp_path / "sheet.json", tmp_path / "sheet.png"
    args = ["datasheet", "--platform", str(path), "--json", str(out), "--plot", str(plot)]
    assert cli.main(args) == 0
    assert "Datasheet" in capsys.readouterr().out
    data = json.loads(out.read_text())
    rated = {"load", "stiffness", "resolution", "speed"}
    assert set(data) == {"home", "pivot", "travel", "tilt", "workspace", "unjudged"} | rated
    assert data["unjudged"] == ["joint", "clearance"]
    assert set(data["travel"]) == {"x", "y", "z", "roll", "pitch", "yaw"}
    assert data["travel"]["x"]["limited_by"] == ["stroke", "stroke"]
    np.testing.assert_allclose(data["travel"]["x"]["range"], sheet.travel[0], rtol=1e-12)
    assert plot.stat().st_size > 10_000


RATED = {"force_limit": 50.0, "speed_limit": 0.02, "leg_stiffness": 2e6, "encoder_resolution": 1e-6}


@pytest.fixture(scope="module")
def rated(prismatic, tmp_path_factory):
    """The desktop positioner's file with every actuator rating, read back, and its datasheet."""
    import json

    path = tmp_path_factory.mktemp("rated") / "rated.json"
    path.write_text(json.dumps(gsp_jax.platform_to_dict(prismatic) | RATED))
    machine = gsp_jax.load_machine(path)
    return machine, gsp_jax.datasheet(machine.platform, ratings=machine.ratings)


def test_ratings_are_read_checked_and_written_back(rated, tmp_path):
    """The file's keys become six values each, written back as they came; the other kind's
    key and a bad value are refused by name; a servo's and a drive's motor rate the cranks and
    the legs where no key does."""
    import json

    machine, _ = rated
    np.testing.assert_array_equal(machine.ratings.force_limit, np.full(6, 50.0))
    assert machine.ratings.sources["stiffness"] == "leg_stiffness"
    assert gsp_jax.machine_to_dict(machine)["encoder_resolution"] == [1e-6] * 6
    base = gsp_jax.platform_to_dict(machine.platform)
    for extra, message in [
        ({"torque_limit": 1.0}, "torque_limit: a rotary leg's rating on a prismatic platform"),
        ({"speed_limit": -1.0}, "speed_limit: expected a number or six, all > 0"),
        ({"force_limit": [1.0, 2.0]}, "force_limit: expected a number or six"),
    ]:
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(base | extra))
        with pytest.raises(ValueError, match=message):
            gsp_jax.load_machine(path)
    servo = gsp_jax.Servo(stall_torque=0.98, no_load_speed=8.7, gear_ratio=2.0, efficiency=0.8)
    cranks = gsp_jax.actuator_ratings("rotary", {"torque_limit": np.array(1.2)}, servo=servo)
    np.testing.assert_allclose(cranks.force_limit, 1.2)  # the key wins over the servo
    np.testing.assert_allclose(cranks.speed_limit, 8.7 / 2.0)
    assert cranks.sources == {"force_limit": "torque_limit", "speed_limit": "servo"}
    with pytest.raises(ValueError, match="servo: not a prismatic leg's motor"):
        gsp_jax.actuator_ratings("prismatic", {}, servo=servo)
    with pytest.raises(ValueError, match="ratings: a rotary leg's ratings"):
        gsp_jax.datasheet(machine.platform, ratings=cranks)
    drive = gsp_jax.BallScrewDrive(0.005, 0.9, 1e-5, 1e-6, 0.05, 1.0, peak_torque=0.3)
    legs = gsp_jax.actuator_ratings("prismatic", {}, drive=drive)
    np.testing.assert_allclose(legs.force_limit, 2 * np.pi * 0.9 * 0.3 / 0.005)
    assert legs.speed_limit is None and legs.stiffness is None


def test_load_capacity_against_forces_by_brute_force(rated):
    """The largest force at the pivot every actuator carries within 50 N, by bisection on the
    library's force solve over 2,000 directions: none below the datasheet's worst case, the
    least within 0.5 % of it, and its worst direction's (and straight down's) to 1e-8."""
    machine, sheet = rated
    load = sheet.load
    home = sheet.home
    directions = _sphere(2000)
    directions = np.concatenate([directions, [load.worst_direction, [0.0, 0.0, -1.0]]])

    def carries(f):
        Q = gsp_jax.actuator_forces_batch(
            machine.platform,
            np.tile(home, (len(f), 1)),
            np.zeros((len(f), 6)),
            np.zeros((len(f), 6)),
            external_wrench=np.concatenate([f[:, None] * directions, np.zeros((len(f), 3))], -1),
        )
        return np.all(np.abs(np.asarray(Q)) <= 50.0, axis=-1)

    lo, hi = np.zeros(len(directions)), np.full(len(directions), 20 * load.vertical)
    for _ in range(60):
        mid = (lo + hi) / 2
        ok = carries(mid)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    assert lo[:-2].min() >= load.worst * (1 - 1e-8)
    assert lo[:-2].min() <= load.worst * 1.005
    np.testing.assert_allclose(lo[-2:], [load.worst, load.vertical], rtol=1e-8)
    assert load.travel_worst <= load.worst and not load.own_weight_limited
    np.testing.assert_allclose(load.payload_kg, load.vertical / gsp_jax.STANDARD_GRAVITY)
    assert 0 < load.worst < load.vertical


def _sphere(n):
    """``n`` unit vectors spread over the sphere (a Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    azimuth = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z**2)
    return np.stack([r * np.cos(azimuth), r * np.sin(azimuth), z], -1)


def test_stiffness_speed_and_resolution_against_independent_routes(rated):
    """Stiffness against the Cartesian compliance (world frame, about P: the default pivot);
    speed and the encoders' step against leg-length rates by central differences of the NumPy
    lengths along each axis; the pose uncertainty against the tolerance analysis's worst case
    for the encoders alone (half a step each, anchors exact)."""
    machine, sheet = rated
    home = sheet.home
    compliance = gsp_jax.cartesian_compliance(machine.platform, home, 2e6, frame="world")
    np.testing.assert_allclose(sheet.stiffness, 1 / np.diag(np.asarray(compliance)), rtol=1e-9)
    R = _rotation(home[3:])
    h = 1e-6

    def lengths(t):
        turn = _rotvec(t[3:])
        return _lengths(machine.platform, home[:3] + t[:3], turn @ R)

    rates = np.stack(
        [(lengths(h * e) - lengths(-h * e)) / (2 * h) for e in np.eye(6)], -1
    )  # (legs, axes)
    np.testing.assert_allclose(sheet.speed, np.min(0.02 / np.abs(rates), 0), rtol=1e-7)
    np.testing.assert_allclose(sheet.resolution, np.min(1e-6 / np.abs(rates), 0), rtol=1e-7)
    S = np.asarray(gsp_jax.pose_sensitivity(machine.platform, home))
    np.testing.assert_allclose(sheet.uncertainty, np.abs(S[:, 36:]).sum(1) * 0.5e-6, rtol=1e-9)
    data = sheet.to_dict()
    assert data["stiffness"]["units"]["roll"] == "N m/rad"
    assert set(data["resolution"]) == {"step", "uncertainty"}


def _rotvec(w):
    angle = np.linalg.norm(w)
    if angle == 0:
        return np.eye(3)
    k = w / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
