"""The report of `gsp-jax paper`, built and formatted in-process (no subprocess)."""

import json

import numpy as np
import pytest

import gsp_jax
from gsp_jax import format_paper_report, paper_report


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    return paper_report(tmp_path_factory.mktemp("paper"), plot=False)


def test_report_is_json_ready_and_without_plot(report):
    assert json.loads(json.dumps(report)) == report
    assert report["plot"] is None
    legs = report["table3"]["full_physics_with_legs"]
    assert legs["legs_source"].startswith("illustrative")
    np.testing.assert_allclose(legs["legs"]["m1"], gsp_jax.ILLUSTRATIVE_LEGS.m1, rtol=1e-15)


def test_table2_difference_in_the_text(report):
    t2 = report["table2"]
    np.testing.assert_allclose(t2["ours"], gsp_jax.PAPER_TABLE2.T, rtol=0, atol=2.5e-4)
    assert 0 < t2["max_abs_difference"] < t2["tolerance"] == 2.5e-4
    text = format_paper_report(report)
    assert f"(max {t2['max_abs_difference']:.2e}, tolerance 2.5e-04" in text


def test_singular_point_in_the_text(report):
    singularity = report["singularity"]
    assert singularity["singular_points"] == [4] == [singularity["expected_singular_point"]]
    assert singularity["cond_twist_homogenised"][3] > 1e5 > singularity["threshold"]
    (flags,) = [line for line in format_paper_report(report).splitlines() if "flag" in line]
    assert flags.split()[1:] == ["ok", "ok", "ok", "SINGULAR", "ok", "ok"]


def test_table3_overall_difference_in_the_text(report):
    overall = report["table3"]["paper_conventions"]["overall_difference_regular_points"]
    assert 0.155 < overall < 0.17  # measured 16.2 %
    assert f"overall over the five regular points: {overall:.1%}" in format_paper_report(report)


def test_text_ends_without_newline_and_names_the_plot(report):
    text = format_paper_report(report)
    assert text.startswith("gsp-jax paper: the example of §7, recomputed\n\nConventions:")
    assert not text.endswith("\n") and "Plot:" not in text
    assert format_paper_report(report | {"plot": "p.png"}).endswith("\nPlot: p.png")


def test_paper_motion_is_the_stated_motion_in_the_pose_dtype():
    rho = gsp_jax.paper_poses()[0]
    motion = gsp_jax.paper_motion(rho)
    np.testing.assert_array_equal(motion.position, rho[:3])
    np.testing.assert_allclose(motion.rotation, gsp_jax.rotation_matrix(rho[3:]), rtol=0, atol=0)
    np.testing.assert_array_equal(motion.velocity, np.zeros(3))
    np.testing.assert_allclose(motion.acceleration, [0.1, 0.01, 0.002], rtol=1e-15)
    np.testing.assert_allclose(motion.omega_body, np.deg2rad([0.8, 0.16, 0.01]), rtol=1e-15)
    np.testing.assert_allclose(motion.epsilon_body, np.deg2rad([0.15, 0.1, 0.01]), rtol=1e-15)
    single = gsp_jax.paper_motion(rho.astype(np.float32))
    assert {x.dtype for x in single} == {np.dtype(np.float32)}
