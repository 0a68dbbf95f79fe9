"""`gsp-jax optimise`: the paper's layout moved clear of singularity, JSON and text output."""

import json

import numpy as np
import pytest

import gsp_jax
from gsp_jax import cli


@pytest.fixture(scope="module")
def optimise_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("optimise")
    args = ["optimise", "--json", "--steps", "60", "--samples", "10", "--check-samples", "40"]
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = cli.main([*args, "--out", str(out)])
    assert code == 0
    return json.loads(buffer.getvalue()), out


def test_json_reports_layouts_condition_and_force(optimise_json):
    data, out = optimise_json
    before, after = data["before"], data["after"]
    paper = gsp_jax.paper_platform()
    np.testing.assert_allclose(before["base_anchors"], paper.base_anchors)
    np.testing.assert_allclose(before["platform_anchors"], paper.platform_anchors)
    assert np.shape(after["base_anchors"]) == (6, 3) == np.shape(after["platform_anchors"])
    assert before["max_condition_number"] > 1e8 and before["near_singular_intervals"]
    assert after["max_condition_number"] < 100 and not after["near_singular_intervals"]
    assert after["peak_force"] < 1e-5 * before["peak_force"]
    assert after["within_stroke"] and len(after["stroke_used"]) == 6
    # The independent check (4x denser) and the optimiser agree on the optimised design to
    # the extent that denser sampling can only find a worse state.
    reported = data["optimiser_reported"]
    assert reported["objective_final"] < reported["objective_start"]
    assert after["max_condition_number"] >= reported["max_condition_number"] * (1 - 1e-12)
    assert after["max_condition_number"] < 1.05 * reported["max_condition_number"]


def test_platform_file_and_plot_written(optimise_json):
    data, out = optimise_json
    platform = gsp_jax.load_platform(data["platform_file"])
    np.testing.assert_allclose(platform.base_anchors, data["after"]["base_anchors"], rtol=1e-15)
    np.testing.assert_allclose(platform.mass, gsp_jax.paper_platform().mass)
    with open(data["plot"], "rb") as f:
        assert f.read(4) == b"\x89PNG"


def test_text_output_on_a_user_platform(tmp_path, capsys):
    platform = tmp_path / "platform.json"
    platform.write_text(json.dumps(gsp_jax.platform_to_dict(gsp_jax.paper_platform())))
    args = ["optimise", "--platform", str(platform), "--layout", "symmetric", "--steps", "10"]
    code = cli.main(
        [*args, "--samples", "5", "--check-samples", "10", "--no-plot", "--out", str(tmp_path)]
    )
    captured = capsys.readouterr()
    assert "worst condition number" in captured.out and "peak |Q| [N]" in captured.out
    assert "symmetric layout (12 parameters)" in captured.err
    assert "Plot:" not in captured.out
    # The exit code and the files follow the verdict the report prints: after 10 steps the
    # soft height penalty may not yet have brought every anchor back within its bounds.
    broken = "BROKEN" in captured.out
    assert code == (1 if broken else 0), captured.err
    assert ("no better design: the best design breaks" in captured.err) == broken
    assert (tmp_path / "optimised_platform.json").exists() == (not broken)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--steps", "0"], "must be >= 1"),
        (["--base-radius", "2", "1"], "--base-radius: expected"),
        (["--platform", "missing.json"], "missing.json"),
    ],
)
def test_bad_input_exits_2(tmp_path, capsys, extra, message):
    code = cli.main(["optimise", "--out", str(tmp_path), *extra])
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "optimised_platform.json").exists()


def test_default_objective_bounds_around_the_start():
    from gsp_jax import default_objective

    platform = gsp_jax.paper_platform()
    weights = dict(peak_force_weight=0.1, stroke_margin=0.05, min_spacing=0.3)
    objective = default_objective(platform, **weights, height_tolerance=0.1)
    for name, points in [("base", platform.base_anchors), ("platform", platform.platform_anchors)]:
        points = np.asarray(points)
        r, z = np.hypot(points[:, 0], points[:, 1]), points[:, 2]
        low, high = getattr(objective, f"{name}_radius")
        assert low == pytest.approx(0.5 * r.min(), rel=1e-12)
        assert high == pytest.approx(1.25 * r.max(), rel=1e-12)
        low, high = getattr(objective, f"{name}_height")
        assert low == pytest.approx(z.min() - 0.1, abs=1e-12)
        assert high == pytest.approx(z.max() + 0.1, abs=1e-12)
    passed = (objective.peak_force_weight, objective.stroke_margin, objective.min_spacing)
    assert passed == pytest.approx((0.1, 0.05, 0.3))
    given = default_objective(
        platform, **weights, height_tolerance=0.2, base_radius=(1.0, 2.0), platform_radius=[0.5, 1]
    )
    assert given.base_radius == pytest.approx((1.0, 2.0))
    assert given.platform_radius == pytest.approx((0.5, 1.0))
    z = np.asarray(platform.base_anchors)[:, 2]
    assert given.base_height == pytest.approx((z.min() - 0.2, z.max() + 0.2), abs=1e-12)
    with pytest.raises(ValueError, match="base_radius: expected"):
        default_objective(platform, **weights, height_tolerance=0.1, base_radius=(2.0, 1.0))
