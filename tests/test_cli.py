"""`gsp-jax paper`, the main job, through the installed console script."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gsp_jax
from gsp_jax import cli


@pytest.fixture(scope="module")
def paper_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    # The script sits beside the interpreter running the tests (the project's venv).
    exe = shutil.which("gsp-jax", path=str(Path(sys.executable).parent)) or shutil.which("gsp-jax")
    assert exe is not None, "the console script is not installed"
    run = subprocess.run(
        [exe, "paper", "--json", "--out", str(out)], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def test_table2_in_json(paper_json):
    ours = np.asarray(paper_json["table2"]["ours"])
    np.testing.assert_allclose(ours, gsp_jax.PAPER_TABLE2.T, rtol=0, atol=2.5e-4)
    assert paper_json["table2"]["max_abs_difference"] < 2.5e-4


def test_point4_flagged_singular(paper_json):
    singularity = paper_json["singularity"]
    assert singularity["singular_points"] == [4]
    assert singularity["cond_dpsi_drho"][3] > 1e5
    assert max(singularity["cond_dpsi_drho"][:3] + singularity["cond_dpsi_drho"][4:]) < 200


def test_table3_differences_reported(paper_json):
    conventions = paper_json["table3"]["paper_conventions"]
    # Measured: 16.2 % over the five regular points; the paper's table is not reproducible.
    assert 0.10 < conventions["overall_difference_regular_points"] < 0.25
    assert paper_json["table3"]["full_physics"]["overall_difference_regular_points"] > 10
    forces = np.asarray(conventions["forces"])
    paper = np.asarray(paper_json["table3"]["paper"])
    regular = [0, 1, 2, 4, 5]
    # Sign pattern agrees wherever the printed force is not near zero.
    large = np.abs(paper[regular]) > 1.0
    np.testing.assert_array_equal(np.sign(forces[regular])[large], np.sign(paper[regular])[large])


def test_plot_written(paper_json):
    with open(paper_json["plot"], "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_text_output(capsys, tmp_path):
    assert cli.main(["paper", "--out", str(tmp_path), "--no-plot"]) == 0
    text = capsys.readouterr().out
    assert "SINGULAR" in text and "Table 3" in text and "16.2%" in text


def test_bad_usage_exits_2():
    with pytest.raises(SystemExit) as exc:
        cli.main(["nonsense"])
    assert exc.value.code == 2


def test_table3_with_legs(paper_json, tmp_path, capsys):
    with_legs = paper_json["table3"]["full_physics_with_legs"]
    assert with_legs["legs"]["m1"] == 8.0 and with_legs["legs_source"].startswith("illustrative")
    change = np.asarray(with_legs["change_vs_legless_per_point"])
    assert np.all(change[[0, 1, 2, 4, 5]] > 1.0)  # measured 1.5-2.1: the legs dominate
    massless = tmp_path / "massless.toml"
    massless.write_text("m1 = 0.0\nm2 = 0.0\n")
    assert cli.main(["paper", "--json", "--no-plot", "--legs", str(massless)]) == 0
    report = json.loads(capsys.readouterr().out)
    data = report["table3"]
    ours = np.asarray(data["full_physics_with_legs"]["forces"])
    ref = np.asarray(data["full_physics"]["forces"])
    regular = [0, 1, 2, 4, 5]
    np.testing.assert_allclose(ours[regular], ref[regular], rtol=1e-12)
    # Point 4 is singular: two programs that differ only by zero-mass terms round differently
    # (XLA fuses each its own way), and the condition number amplifies it.
    cond = report["singularity"]["cond_twist_homogenised"][3]
    scale = np.abs(ref[3]).max()
    assert np.abs(ours[3] - ref[3]).max() <= 100 * cond * np.finfo(float).eps * scale
    assert data["full_physics_with_legs"]["legs_source"] == "file"
    bad = tmp_path / "bad.toml"
    bad.write_text("m1 = -8.0\n")
    assert cli.main(["paper", "--no-plot", "--legs", str(bad)]) == 2
    assert "legs.m1: must be >= 0" in capsys.readouterr().err
