"""The pose-taking functions beyond the force solve, in every parametrisation: workspace
grids and maps, their CSV, stiffness, pose sampling, the drawing, the design objective, and
Lagrange's equations with forward dynamics. Each is compared with the same states in Z-X-Z
(or, where Z-X-Z is singular, with the virtual-work forces), on a desktop-scale machine."""

import dataclasses
import json
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import build_fields
from scipy.spatial.transform import Rotation

import gsp_jax
from gsp_jax import PARAMETRISATIONS, cli, convert_pose
from gsp_jax.internal import WORKSPACE_COLUMNS

SAME_STATES = 1e-12
#: Two formulations of the dynamics (Lagrange against virtual work), as in test_lagrange.
AGREEMENT = 1e-9


def _desktop():
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3)
    return platform.replace(mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.26)


HEIGHT = 0.2  # m: P at the desktop machine's mid-stroke


def _converted(poses_zxz, parametrisation):
    """Z-X-Z poses ``(..., 6)`` in ``parametrisation`` (principal branch)."""
    flat = jnp.asarray(poses_zxz).reshape(-1, 6)
    out = jax.vmap(lambda r: convert_pose(r, "zxz", parametrisation))(flat)
    return np.asarray(out).reshape(*np.shape(poses_zxz)[:-1], -1)


@pytest.mark.parametrize("parametrisation", ["quaternion", "xyz"])
def test_tilt_maps_agree_across_parametrisations(parametrisation):
    platform = _desktop()
    position = [0.01, -0.005, HEIGHT]
    grid_zxz, psi, theta = gsp_jax.tilt_grid(position, 0.5, 5)
    grid, psi_p, theta_p = gsp_jax.tilt_grid(position, 0.5, 5, parametrisation=parametrisation)
    assert grid.shape == (5, 5, gsp_jax.pose_size(parametrisation))
    np.testing.assert_array_equal(psi_p, psi)
    np.testing.assert_array_equal(theta_p, theta)
    # The same rotations: Rz(ψ) Rx(θ) Rz(-ψ), compared with SciPy's.
    R = Rotation.from_euler("ZXZ", grid_zxz[..., 3:].reshape(-1, 3)).as_matrix()
    R_p = jax.vmap(lambda c: gsp_jax.rotation_from_coordinates(c, parametrisation))(
        jnp.asarray(grid[..., 3:].reshape(-1, grid.shape[-1] - 3))
    )
    np.testing.assert_allclose(R_p, R, atol=1e-14)
    ours = gsp_jax.workspace_map(platform, grid, parametrisation=parametrisation)
    ref = gsp_jax.workspace_map(platform, grid_zxz)
    assert ours.parametrisation == parametrisation
    np.testing.assert_array_equal(ours.within_stroke, ref.within_stroke)
    assert 0 < ref.within_stroke.mean() < 1  # the map reaches the stroke limits
    np.testing.assert_allclose(ours.condition_number, ref.condition_number, rtol=SAME_STATES)
    np.testing.assert_allclose(
        ours.max_abs_force, ref.max_abs_force, rtol=0, atol=SAME_STATES * ref.max_abs_force.max()
    )
    np.testing.assert_array_equal(ours.near_singular, ref.near_singular)


def test_plane_grid_takes_any_orientation_and_rejects_a_matrix_block():
    orientation_zxz = np.array([0.3, 0.2, -0.1])
    q = _converted(np.r_[0, 0, 0, orientation_zxz], "quaternion")[3:]
    grid, x, y = gsp_jax.plane_grid(q, (-0.02, 0.02), (-0.01, 0.01), HEIGHT, 3)
    assert grid.shape == (3, 3, 7)
    np.testing.assert_array_equal(grid[1, 2, :3], [x[1], y[2], HEIGHT])
    np.testing.assert_array_equal(grid[2, 0, 3:], q)
    with pytest.raises(ValueError, match="orientation"):
        gsp_jax.position_grid(np.eye(3), [0.0], [0.0], [HEIGHT])


@pytest.mark.parametrize("parametrisation", ["quaternion", "zyx", "matrix"])
def test_workspace_csv_names_the_parametrisation_columns(tmp_path, parametrisation):
    size = gsp_jax.pose_size(parametrisation)
    poses = _converted(np.array([[[0.0, 0.0, HEIGHT, 0.3, 0.2, -0.1]] * 2]), parametrisation)
    result = gsp_jax.WorkspaceMap(
        poses=poses,
        condition_number=np.array([[4.0, 5.0]]),
        max_abs_force=np.array([[1.0, 2.0]]),
        within_stroke=np.array([[True, False]]),
        near_singular=np.array([[False, True]]),
        **build_fields((1, 2)),
        parametrisation=parametrisation,
    )
    path = gsp_jax.write_workspace_csv(tmp_path / "map.csv", poses, result)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:size] == list(gsp_jax.pose_columns(parametrisation))
    assert header[size:] == list(WORKSPACE_COLUMNS)
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(rows[:, :size], poses.reshape(-1, size))
    # Poses of another size than the result's parametrisation names: refused, none written.
    wrong = "matrix" if size != 12 else "zxz"
    with pytest.raises(
        ValueError, match=rf"poses: expected \(\.\.\., {3 + 9 if size != 12 else 6}\)"
    ):
        gsp_jax.write_workspace_csv(
            tmp_path / "bad.csv", poses, dataclasses.replace(result, parametrisation=wrong)
        )
    assert not (tmp_path / "bad.csv").exists()


def test_zyx_columns_read_back_as_the_same_rotation(tmp_path):
    """A Z-Y-X pose written under its names (yaw, pitch, roll) reads back as roll-pitch-yaw:
    the same matrix."""
    pose_zyx = _converted(np.array([0.0, 0.0, HEIGHT, 0.3, 0.2, -0.1]), "zyx")
    names = gsp_jax.pose_columns("zyx")
    path = tmp_path / "log.csv"
    rows = [f"{t}," + ",".join(map(repr, map(float, pose_zyx))) for t in (0.0, 0.1)]
    path.write_text("t," + ",".join(names) + "\n" + "\n".join(rows) + "\n")
    log = gsp_jax.read_trajectory(path)
    assert log.parametrisation == "xyz"
    np.testing.assert_allclose(
        gsp_jax.rotation_from_coordinates(log.poses[0, 3:], "xyz"),
        gsp_jax.rotation_from_coordinates(pose_zyx[3:], "zyx"),
        atol=1e-15,
    )


def test_stiffness_is_the_same_in_every_parametrisation():
    platform = _desktop()
    rho = np.array([0.01, -0.02, HEIGHT, 0.4, 0.15, -0.2])
    k = np.linspace(2e6, 3e6, 6)
    for frame in ("body", "world"):
        ref = gsp_jax.cartesian_stiffness(platform, rho, k, frame=frame)
        for parametrisation in PARAMETRISATIONS[1:]:
            pose = _converted(rho, parametrisation)
            K = gsp_jax.cartesian_stiffness(
                platform, pose, k, frame=frame, parametrisation=parametrisation
            )
            np.testing.assert_allclose(K, ref, atol=SAME_STATES * np.abs(ref).max())
    C = gsp_jax.cartesian_compliance(
        platform, _converted(rho, "rotvec"), k, frame="world", parametrisation="rotvec"
    )
    np.testing.assert_allclose(C @ ref, np.eye(6), atol=1e-12)  # ref: the world frame's K
    with pytest.raises(ValueError, match="rho"):
        gsp_jax.cartesian_stiffness(platform, rho, k, parametrisation="quaternion")


def test_sampled_poses_lie_in_their_box():
    center_zxz = jnp.array([0.0, 0.0, HEIGHT, 0.4, 0.3, -0.2])
    key = jax.random.key(3)
    half_turn, half_shift = 0.1, 0.02
    for parametrisation in PARAMETRISATIONS:
        center = jnp.asarray(_converted(center_zxz, parametrisation))
        poses = gsp_jax.sample_poses(
            key,
            200,
            center,
            translation=half_shift,
            rotation=half_turn,
            parametrisation=parametrisation,
        )
        assert poses.shape == (200, gsp_jax.pose_size(parametrisation))
        assert np.all(np.abs(poses[:, :3] - center[None, :3]) <= half_shift)
        if parametrisation in ("quaternion", "matrix"):
            # R = R_center exp(δ), each |δ_i| within the box, and a unit quaternion.
            R_center = gsp_jax.rotation_from_coordinates(center[3:], parametrisation)
            R = jax.vmap(lambda c, p=parametrisation: gsp_jax.rotation_from_coordinates(c, p))(
                poses[:, 3:]
            )
            delta = Rotation.from_matrix(np.einsum("ji,njk->nik", R_center, R)).as_rotvec()
            assert np.all(np.abs(delta) <= half_turn + 1e-12)
            assert np.abs(delta).max() > 0.8 * half_turn  # the box is filled
            if parametrisation == "quaternion":
                np.testing.assert_allclose(np.linalg.norm(poses[:, 3:], axis=1), 1, atol=1e-14)
        else:
            assert np.all(np.abs(poses[:, 3:] - center[None, 3:]) <= half_turn)
    single = gsp_jax.sample_poses(key, 3, center_zxz.astype(jnp.float32), parametrisation="zxz")
    assert single.dtype == jnp.float32  # dtype follows the centre


def test_drawing_is_the_same_in_every_parametrisation():
    from gsp_jax import plotting

    platform = _desktop()
    rho = np.array([0.01, -0.02, HEIGHT, 0.4, 0.15, -0.2])

    def drawn(pose, parametrisation):
        fig = plotting.plot_platform(platform, pose, parametrisation=parametrisation)
        (ax,) = fig.axes
        return [np.asarray(line.get_data_3d()) for line in ax.lines]

    ref = drawn(rho, "zxz")
    for parametrisation in ("quaternion", "matrix"):
        for a, b in zip(drawn(_converted(rho, parametrisation), parametrisation), ref, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-14)


def test_design_objective_and_gradient_agree_across_parametrisations():
    """The same static poses as a quaternion problem and a Z-X-Z one: the same objective and
    the same gradient with respect to the layout."""
    platform = _desktop()
    poses_zxz = gsp_jax.sample_poses(
        jax.random.key(0),
        12,
        jnp.array([0.0, 0.0, HEIGHT, 0.3, 0.2, -0.3]),
        translation=0.02,
        rotation=0.15,
    )
    objective = gsp_jax.DesignObjective(peak_force_weight=0.1, min_spacing=0.02)
    layout = gsp_jax.FreeLayout.from_platform(platform)
    results = {}
    for parametrisation in ("zxz", "quaternion"):
        problem = gsp_jax.design_problem(
            platform,
            poses=_converted(poses_zxz, parametrisation),
            external_wrench=jnp.array([1.0, -2.0, 3.0, 0.1, 0.0, -0.2]),
            parametrisation=parametrisation,
        )
        assert problem.parametrisation == parametrisation
        results[parametrisation] = jax.value_and_grad(gsp_jax.design_objective)(
            layout, problem, objective
        )
    (value, grad), (value_q, grad_q) = results["zxz"], results["quaternion"]
    np.testing.assert_allclose(value_q, value, rtol=SAME_STATES)
    for g, g_q in zip(jax.tree.leaves(grad), jax.tree.leaves(grad_q), strict=True):
        np.testing.assert_allclose(g_q, g, atol=1e-10 * np.abs(g).max())
    with pytest.raises(ValueError, match="poses"):
        gsp_jax.design_problem(platform, poses=poses_zxz, parametrisation="quaternion")
    with pytest.raises(ValueError, match="trajectory"):
        gsp_jax.design_problem(platform, gsp_jax.paper_track(), parametrisation="quaternion")


def _through_level(t):
    """Roll-pitch-yaw heave and tilt through the level pose (Z-X-Z is singular at t = 0)."""
    return jnp.stack(
        [
            0.004 * jnp.sin(5 * t),
            -0.003 * jnp.sin(3 * t),
            HEIGHT + 0.01 * jnp.cos(4 * t),
            0.12 * jnp.sin(4 * t),
            -0.08 * jnp.sin(6 * t),
            0.1 * jnp.sin(2 * t),
        ]
    )


@partial(jax.jit, static_argnums=(0, 2))
def _states(parametrisation, times, order=2):
    """:func:`_through_level` in ``parametrisation`` at ``times`` with its derivatives up to
    ``order`` (compiled: op by op, a second derivative costs seconds)."""

    def pose(t):
        return convert_pose(_through_level(t), "xyz", parametrisation)

    return tuple(
        jax.vmap(f)(times)
        for f in (pose, jax.jacfwd(pose), jax.jacfwd(jax.jacfwd(pose)))[: order + 1]
    )


@pytest.mark.parametrize("parametrisation, with_legs", [("xyz", True), ("rotvec", False)])
def test_lagrange_equals_virtual_work_through_the_level_pose(parametrisation, with_legs):
    platform = _desktop()
    legs = gsp_jax.Legs(m1=0.05, e1=0.04, i1_perp=2e-5, m2=0.03, e2=0.05, i2_perp=1e-5)
    states = _states(parametrisation, jnp.linspace(-0.3, 0.3, 7))
    options = dict(
        external_wrench=jnp.array([0.5, -1.0, 2.0, 0.02, 0.0, -0.01]),
        legs=legs if with_legs else None,
        parametrisation=parametrisation,
    )
    ours = jax.vmap(
        lambda r, rd, rdd: gsp_jax.actuator_forces_lagrange(platform, r, rd, rdd, **options)
    )(*states)
    ref = gsp_jax.actuator_forces_batch(platform, *states, **options)
    np.testing.assert_allclose(ours, ref, atol=AGREEMENT * np.abs(ref).max())


def test_lagrange_refuses_non_minimal_coordinates():
    platform = _desktop()
    pose = _converted(np.array([0.0, 0.0, HEIGHT, 0.3, 0.2, -0.1]), "quaternion")
    for call in (
        lambda: gsp_jax.actuator_forces_lagrange(
            platform, pose, 0 * pose, 0 * pose, parametrisation="quaternion"
        ),
        lambda: gsp_jax.mass_matrix(platform, pose, parametrisation="quaternion"),
        lambda: gsp_jax.forward_dynamics(
            platform,
            pose,
            0 * pose,
            lambda t: jnp.zeros(6),
            dt=1e-3,
            steps=2,
            parametrisation="quaternion",
        ),
    ):
        with pytest.raises(ValueError, match="minimal coordinates.*'quaternion' has 4"):
            call()


def test_forward_dynamics_in_roll_pitch_yaw_through_the_level_pose():
    """Virtual-work forces along a motion through the level pose, integrated in roll, pitch,
    yaw by the Lagrangian: the motion comes back, to RK4's error (fourth order)."""
    platform = _desktop()

    def forces(t):
        rho, rho_dot, rho_ddot = (f(t) for f in _motion_functions())
        return gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot, parametrisation="xyz")

    t0 = -0.1
    rho0, rho_dot0 = _through_level(t0), jax.jacfwd(_through_level)(t0)
    errors = []
    for dt, every in [(2e-3, 1), (1e-3, 2)]:  # the same steps: one compiled integrator
        t, rho, _ = gsp_jax.forward_dynamics(
            platform, rho0, rho_dot0, forces, dt=dt, steps=100, t0=t0, parametrisation="xyz"
        )
        t, rho = t[::every][:51], rho[::every][:51]  # to t0 + 0.1 s, at the same times
        errors.append(float(np.max(np.abs(np.asarray(rho - jax.vmap(_through_level)(t))))))
    assert errors[1] < 1e-8  # m and rad, after 0.1 s through the level pose
    assert 10 < errors[0] / errors[1] < 22  # fourth order


def _motion_functions():
    return _through_level, jax.jacfwd(_through_level), jax.jacfwd(jax.jacfwd(_through_level))


def _write_log(path, times, poses, names):
    lines = ["t," + ",".join(names)]
    for t, pose in zip(times, poses, strict=True):
        lines.append(f"{t:.4f}," + ",".join(f"{v:.9f}" for v in pose))
    path.write_text("\n".join(lines) + "\n")


def test_workspace_command_maps_in_the_chosen_parametrisation(tmp_path, capsys):
    platform_file = tmp_path / "desktop.json"
    platform_file.write_text(json.dumps(gsp_jax.platform_to_dict(_desktop())))
    common = ["workspace", "--platform", str(platform_file), "--n", "4"]
    tilt = ["--position", "0", "0", str(HEIGHT), "--tilt", "20", "--degrees"]
    maps = {}
    for parametrisation in ("zxz", "quaternion"):
        out = tmp_path / f"{parametrisation}.csv"
        argv = [*common, *tilt, "-o", str(out), "--parametrisation", parametrisation]
        assert cli.main(argv) == 0
        maps[parametrisation] = np.genfromtxt(out, delimiter=",", names=True)
    assert maps["quaternion"].dtype.names[3:7] == ("qw", "qx", "qy", "qz")
    np.testing.assert_allclose(
        maps["quaternion"]["condition_number"], maps["zxz"]["condition_number"], rtol=1e-12
    )
    # A level position map given as roll, pitch, yaw in degrees.
    out = tmp_path / "plane.csv"
    plane = ["--x", "-0.01", "0.01", "--y", "-0.01", "0.01", "--z", str(HEIGHT)]
    argv = [*common, *plane, "-o", str(out), "--parametrisation", "xyz"]
    assert cli.main([*argv, "--orientation", "5", "0", "0", "--degrees"]) == 0
    table = np.genfromtxt(out, delimiter=",", names=True)
    np.testing.assert_allclose(table["roll"], np.deg2rad(5.0), rtol=1e-15)
    capsys.readouterr()
    assert cli.main([*argv, "--orientation", "1", "0", "0", "--parametrisation", "quaternion"]) == 2
    assert "'quaternion' orientations have 4 coordinates (qw, qx, qy, qz), got 3" in (
        capsys.readouterr().err
    )
    assert cli.main([*argv, "--parametrisation", "euler"]) == 2
    assert "--parametrisation: expected one of zxz" in capsys.readouterr().err


def test_optimise_command_reads_a_quaternion_log(tmp_path, capsys):
    """A quaternion log at 100 Hz, rounded to 9 decimals: the optimiser's "before" check
    equals the library's check of the same motion in Z-X-Z (the splines in the two
    coordinates differ by their interpolation error only)."""
    platform = _desktop()
    platform_file = tmp_path / "desktop.json"
    platform_file.write_text(json.dumps(gsp_jax.platform_to_dict(platform)))
    times = np.arange(0.0, 0.5, 0.01)

    def tilted(t):  # Z-X-Z regular: θ away from 0
        return convert_pose(_through_level(t) + jnp.array([0, 0, 0, 0.2, 0.15, 0.0]), "xyz", "zxz")

    poses_zxz = np.asarray(jax.vmap(tilted)(jnp.asarray(times)))
    log = tmp_path / "log.csv"
    _write_log(log, times, _converted(poses_zxz, "quaternion"), gsp_jax.pose_columns("quaternion"))
    out = tmp_path / "out"
    argv = ["optimise", "--platform", str(platform_file), "--trajectory", str(log), "--json"]
    argv += ["--steps", "2", "--samples", "2", "--check-samples", "4", "--no-plot"]
    argv += ["--out", str(out), "--min-spacing", "0.01", "--stroke-margin", "0.002"]
    argv += ["--height-tolerance", "0.01"]
    assert cli.main(argv) == 0
    captured = capsys.readouterr()
    assert "orientation as 'quaternion'" in captured.err
    before = json.loads(captured.out)["before"]
    spline = gsp_jax.fit_spline(times, poses_zxz, boundary="natural")
    check = gsp_jax.check_trajectory(platform, spline, samples_per_interval=4)
    np.testing.assert_allclose(
        before["max_condition_number"], check.condition_number.max(), rtol=1e-6
    )
    peak = np.abs(check.analysis.forces).max()
    np.testing.assert_allclose(before["peak_force"], peak, rtol=1e-4)


def test_platform_sweep_and_smoothing_take_quaternions():
    paper, desktop = gsp_jax.paper_platform(), _desktop()
    scale = paper.replace(
        base_anchors=paper.base_anchors * 0.1,
        platform_anchors=paper.platform_anchors * 0.1,
        leg_min=paper.leg_min * 0.1,
        leg_max=paper.leg_max * 0.1,
    )
    platforms = gsp_jax.stack_platforms([desktop, scale])
    times = jnp.linspace(-0.2, 0.2, 5)
    # The vmap backend: the same parametrisation path as the default's, and quicker to compile.
    ref = gsp_jax.platform_sweep(
        platforms, *_states("xyz", times), parametrisation="xyz", backend="vmap"
    )
    ours = gsp_jax.platform_sweep(
        platforms, *_states("quaternion", times), parametrisation="quaternion", backend="vmap"
    )
    assert ours.forces.shape == (2, 5, 6)
    np.testing.assert_allclose(ours.forces, ref.forces, atol=SAME_STATES * np.abs(ref.forces).max())
    # A quaternion log with sign flips smooths as the log without them.
    t = np.arange(200) / 200.0
    (log,) = (np.asarray(x) for x in _states("quaternion", jnp.asarray(t), 0))
    flipped = log.copy()
    flipped[1::3, 3:] *= -1  # the first row keeps its sign: it sets the others'
    smooth = gsp_jax.smooth_samples(t, flipped, 20.0, parametrisation="quaternion")
    np.testing.assert_allclose(
        smooth, gsp_jax.smooth_samples(t, log, 20.0, parametrisation="quaternion"), atol=1e-12
    )
    np.testing.assert_allclose(smooth[20:-20], log[20:-20], atol=1e-4)  # 20 Hz keeps the motion
    with pytest.raises(ValueError, match="poses"):
        gsp_jax.smooth_samples(t, log, 20.0)  # seven columns are no Z-X-Z pose
