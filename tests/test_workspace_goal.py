"""The workspace goal: the good poses of a set as the design objective counts them (margins
from the objective's own path) against the flags of :func:`gsp_jax.workspace_map` (the force
analysis' stroke, joint and clearance checks and its condition number: a second path), the
smooth measure's limit and gradient, the pose box, and an optimised desktop design whose
good workspace grows by the independent map."""

import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import gsp_jax
from gsp_jax import cli, design_terms
from gsp_jax.internal import log_good_fraction

BOX = dict(x_range=(-0.05, 0.05), y_range=(-0.05, 0.05), z_range=(0.17, 0.22))
TILT = np.deg2rad(12)


def _desktop():
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.2, 0.8)
    return platform.replace(
        mass=2.0,
        inertia=0.005 * np.eye(3),
        leg_min=0.15,
        leg_max=0.25,
        base_joint_limit=np.deg2rad(40),
        platform_joint_limit=np.deg2rad(45),
        leg_diameter=0.012,
    )


HOME = np.array([[0.0, 0.0, 0.19, 0.0, 0.0, 0.0]])


@pytest.fixture(scope="module")
def desktop_problem():
    platform = _desktop()
    workspace = gsp_jax.workspace_box(**BOX, max_tilt=TILT, n=5)
    problem = gsp_jax.design_problem(platform, poses=HOME, workspace=workspace)
    return platform, workspace, problem


@pytest.mark.parametrize("limit", [1e3, 60.0])
def test_good_fraction_of_the_objective_matches_the_workspace_map(desktop_problem, limit):
    """The objective's hard fraction (its margins ≥ 0) and the map's (its flags) agree pose
    for pose, on a box that is partly out of reach; the smooth measure tends to it."""
    platform, workspace, problem = desktop_problem
    layout = gsp_jax.initial_layout("free", platform, problem.home_z)
    good_map = gsp_jax.workspace_map(platform, workspace, condition_limit=limit)
    assert 0.2 < good_map.good.mean() < 0.95  # neither all in nor all out: a real test
    objective = gsp_jax.DesignObjective(workspace_condition=limit, workspace_softness=1e-4)
    terms = gsp_jax.evaluate_design(layout, problem, objective)
    assert float(terms.workspace_fraction) == pytest.approx(good_map.good.mean(), abs=1e-12)
    # Softness 1e-4: only poses within 1e-3 of a bound (in margin units) are weighted
    # between 0 and 1: the measure is the fraction to within a few poses in 875.
    smooth = float(np.exp(terms.log_workspace_fraction))
    assert smooth == pytest.approx(good_map.good.mean(), abs=3 / len(workspace))
    # The map reports the same smooth measure at the same softness.
    again = gsp_jax.workspace_map(platform, workspace, condition_limit=limit, softness=1e-4)
    assert again.smooth_good_fraction == pytest.approx(smooth, rel=1e-9)
    assert f"{good_map.good.mean():.1%} of the grid" in good_map.summary


def test_good_fraction_gradient_matches_finite_differences(desktop_problem):
    platform, workspace, problem = desktop_problem
    problem = dataclasses.replace(problem, workspace=problem.workspace[::5])
    layout = gsp_jax.initial_layout("free", platform, problem.home_z)
    objective = gsp_jax.DesignObjective(
        condition_weight=0.0, penalty_weight=0.0, workspace_weight=1.0, workspace_condition=60.0
    )

    @jax.jit
    def f(layout):
        return design_terms(layout, problem, objective).objective

    grad = jax.jit(jax.grad(f))(layout)
    rng = np.random.default_rng(3)
    direction = jax.tree_util.tree_map(lambda x: jnp.asarray(rng.normal(size=x.shape)), layout)
    h = 1e-6
    step = jax.tree_util.tree_map(lambda x, d: x + h * d, layout, direction)
    back = jax.tree_util.tree_map(lambda x, d: x - h * d, layout, direction)
    numeric = (f(step) - f(back)) / (2 * h)
    analytic = sum(
        float(jnp.sum(g * d))
        for g, d in zip(
            jax.tree_util.tree_leaves(grad), jax.tree_util.tree_leaves(direction), strict=True
        )
    )
    assert abs(analytic) > 1e-3  # the term moves the anchors
    assert analytic == pytest.approx(float(numeric), rel=1e-5)


def test_smooth_measure_survives_poses_out_of_reach():
    """An infinite or NaN condition number is a pose outside, with a finite measure and a
    finite gradient; every pose outside still has a gradient (summed in logs)."""
    margins = jnp.array([[0.3, 0.2], [-jnp.inf, 0.1], [jnp.nan, 0.5]])
    value, grad = jax.value_and_grad(log_good_fraction)(margins)
    assert np.isfinite(value) and np.all(np.isfinite(grad))
    # The first pose weighs σ(0.3 / 0.05) σ(0.2 / 0.05); the others e^-50 at most.
    expected = float(jax.nn.sigmoid(6.0) * jax.nn.sigmoid(4.0)) / 3
    assert float(np.exp(value)) == pytest.approx(expected, rel=1e-12)
    outside = jnp.full((4, 3), -0.5)
    value, grad = jax.value_and_grad(log_good_fraction)(outside)
    assert float(value) == pytest.approx(3 * np.log(jax.nn.sigmoid(-10.0)), rel=1e-6)
    assert np.all(np.asarray(grad) > 0)


def test_workspace_box_poses():
    poses = gsp_jax.workspace_box((-0.1, 0.1), (0.0, 0.0), (1.0, 2.0), 0.2, 3)
    assert poses.shape == (3 * 1 * 3 * 7, 6)
    np.testing.assert_allclose(np.unique(poses[:, 0]), [-0.1, 0.0, 0.1])
    np.testing.assert_array_equal(np.unique(poses[:, 1]), [0.0])
    R = Rotation.from_euler("ZXZ", poses[:7, 3:]).as_matrix()
    tilt = np.arccos(np.clip(R[:, 2, 2], -1, 1))  # the platform's z axis from the world's
    np.testing.assert_allclose(tilt, [0.0] + [0.2] * 6, atol=1e-12)
    # No twist: the tilt axis lies in the plane, so R is symmetric about it (R_xy = R_yx).
    np.testing.assert_allclose(R[:, 0, 1], R[:, 1, 0], atol=1e-12)
    quaternions = gsp_jax.workspace_box((0, 0), (0, 0), (1, 1), 0.2, 2, parametrisation="xyz")
    np.testing.assert_allclose(
        Rotation.from_euler("xyz", quaternions[:, 3:]).as_matrix(), R, atol=1e-12
    )
    with pytest.raises(ValueError, match="z_range: expected \\(min, max\\) with min <= max"):
        gsp_jax.workspace_box((0, 1), (0, 1), (2, 1))
    with pytest.raises(ValueError, match="max_tilt"):
        gsp_jax.workspace_box((0, 1), (0, 1), (1, 2), max_tilt=2.0)


def test_optimised_desktop_design_enlarges_its_good_workspace(desktop_problem):
    """The desktop machine reaches none of the box with the condition number below 10; a
    design optimised for the workspace term alone reaches most of it by the independent map,
    with every pose of the box that is good judged by the force analysis' flags."""
    platform, workspace, problem = desktop_problem
    problem = dataclasses.replace(
        problem, workspace=gsp_jax.workspace_box(**BOX, max_tilt=TILT, n=3)
    )
    objective = dataclasses.replace(
        gsp_jax.default_objective(platform, peak_force_weight=0.0),
        condition_weight=0.0,
        workspace_weight=1.0,
        workspace_condition=10.0,
    )
    start = gsp_jax.workspace_map(platform, problem.workspace, condition_limit=10.0)
    assert start.good.mean() == 0
    result = gsp_jax.optimise_design(
        problem,
        gsp_jax.initial_layout("free", platform, problem.home_z),
        objective,
        gsp_jax.Optimiser(learning_rate=0.0125, steps=100),
        length_scale=float(gsp_jax.characteristic_length(platform)),
    )
    final = gsp_jax.workspace_map(result.platform, problem.workspace, condition_limit=10.0)
    assert final.good.mean() > 0.5
    assert float(result.final.workspace_fraction) == pytest.approx(final.good.mean())


def test_optimise_refuses_bad_workspace_options(tmp_path, capsys):
    """Before any work; the report of a run with a workspace is checked with the desktop
    defaults in ``test_buildability``."""
    platform_file = tmp_path / "desktop.json"
    platform_file.write_text(json.dumps(gsp_jax.platform_to_dict(_desktop())))
    argv = ["optimise", "--platform", str(platform_file), "--out", str(tmp_path / "out")]
    box = ["--workspace-box", "-0.05", "0.05", "-0.05", "0.05", "0.17", "0.22"]
    for extra, message in [
        (["--workspace-tilt", "0.1"], "--workspace-tilt: set the workspace with --workspace-box"),
        ([*box[:5], "0.22", "0.17"], "--workspace-box: ZMIN 0.22 is above ZMAX 0.17"),
        ([*box, "--workspace-condition", "1"], "--workspace-condition: must be a condition"),
        ([*box, "--workspace-tilt", "12"], "--workspace-tilt: 12 is a tilt of 90 deg or more"),
        ([*box, "--workspace-n", "0"], "--workspace-n: must be >= 1"),
    ]:
        assert cli.main([*argv, *extra]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_optimise_reports_the_good_workspace_of_each_design(tmp_path, capsys):
    """The before and after good fractions of the report are those of the independent
    workspace map of the start and of the written design (a short heave, a few steps)."""
    platform_file = tmp_path / "desktop.json"
    platform_file.write_text(json.dumps(gsp_jax.platform_to_dict(_desktop())))
    log = tmp_path / "heave.csv"
    t = np.linspace(0, 1, 11)
    rows = [f"{a:.3f},0,0,{0.19 + 0.01 * np.sin(np.pi * a):.5f},0,0,0" for a in t]
    log.write_text("t,x,y,z,roll,pitch,yaw\n" + "\n".join(rows) + "\n")
    box = [-0.05, 0.05, -0.05, 0.05, 0.17, 0.22]
    out = tmp_path / "out"
    argv = ["optimise", "--platform", str(platform_file), "--trajectory", str(log)]
    argv += ["--workspace-box", *map(str, box), "--workspace-condition", "60"]
    argv += ["--steps", "10", "--starts", "1", "--check-samples", "2", "--json", "--no-plot"]
    code = cli.main([*argv, "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "workspace goal: 125 poses of --workspace-box" in captured.err
    data = json.loads(captured.out)
    workspace = gsp_jax.workspace_box(box[:2], box[2:4], box[4:])
    designs = [
        gsp_jax.load_platform(platform_file),
        gsp_jax.load_platform(out / data["platform_file"]),
    ]
    for key, end, design in [("before", "start", designs[0]), ("after", "final", designs[1])]:
        good = gsp_jax.workspace_map(design, workspace, condition_limit=60).good.mean()
        assert data[key]["workspace_good_fraction"] == pytest.approx(good)
        assert data["terms"]["workspace_fraction"][end] == pytest.approx(good)
    assert data["after"]["workspace_good_fraction"] > data["before"]["workspace_good_fraction"]
    assert "good workspace shrank" not in captured.err  # said only when it does
