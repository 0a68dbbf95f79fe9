"""The library's report formatters, from hand-made inputs (no solve): the workspace map's
summary, the warnings of a logged trajectory's dense check, and the design comparison."""

import dataclasses

import numpy as np
from reference import build_fields

import gsp_jax


def test_workspace_summary_counts_the_grid():
    within = np.array([[True, True], [True, False]])
    result = gsp_jax.WorkspaceMap(
        poses=np.zeros((2, 2, 6)),
        condition_number=np.array([[3.0, 2000.0], [5.0, 1e9]]),
        max_abs_force=np.array([[10.0, 400.0], [20.0, 1e7]]),
        within_stroke=within,
        near_singular=np.array([[False, True], [False, True]]),
        **build_fields((2, 2), joints_ok=[[True, False], [True, True]]),
    )
    text = result.summary
    assert "4 poses, 75.0% within stroke, 50.0% also within the joint limits" in text
    assert "0.0% near-singular and reachable" in text  # 2e3 is beyond a joint limit
    # The ranges cover the reachable poses only (out of stroke: 1e9 and 1e7; beyond a joint
    # limit: 2e3 and 400 are left out).
    assert "condition number where reachable: 3 to 5; max |Q| up to 20 N" in text
    assert "good (reachable, condition number <= 1000): 50.0% of the grid" in text
    tighter = dataclasses.replace(result, condition_limit=4.0)
    assert "good (reachable, condition number <= 4): 25.0% of the grid" in tighter.summary
    nowhere = dataclasses.replace(result, within_stroke=~within & False)
    assert "where reachable" not in nowhere.summary
    assert "good (reachable, condition number <= 1000): 0.0% of the grid" in nowhere.summary
    unset = dict(base_joint_limit=False, platform_joint_limit=False, leg_diameter=False)
    unjudged = dataclasses.replace(result, limits_given=unset)
    assert "75.0% within stroke, joint limits and leg_diameter not given (not judged)" in (
        unjudged.summary
    )
    legs_only = dataclasses.replace(result, limits_given=unset | {"leg_diameter": True})
    assert "50.0% also with the legs clear;" in legs_only.summary


def test_trajectory_warnings_name_the_stretches():
    check = gsp_jax.TrajectoryCheck(
        knots=np.linspace(0, 1, 5),
        samples_per_interval=1,
        condition_number=np.array([3.0, 5e3, 4e3, 3.0, 3.0]),
        analysis=None,
        near_singular_intervals=[[0.25, 0.5]],
        out_of_stroke_intervals=[],
        joint_limit_intervals=[[0.75, 1.0]],
    )
    result = gsp_jax.TrajectoryForces(np.zeros(2), None, None, check, 20)
    assert result.warnings == [
        "trajectory near-singular at t = 0.25-0.5 s (checked 20 samples per interval)",
        "trajectory beyond a passive joint's limit at t = 0.75-1 s (checked 20 samples per "
        "interval)",
    ]


def test_design_comparison_table():
    def summary(cond, force, spans, used):
        return {
            "max_condition_number": cond,
            "peak_force": force,
            "near_singular_intervals": spans,
            "stroke_used": used,
        }

    text = gsp_jax.format_design_comparison(
        {
            "before": summary(173.0, 1070.0, [[0.1, 0.2]], [0.5] * 6),
            "after": summary(2.9, 4.3, [], [0.25] * 6),
        },
        "heave.csv",
        200,
    )
    lines = text.splitlines()
    assert lines[0] == "Design on heave.csv (checked at 200 samples per interval)"
    assert lines[1].split() == ["before", "after"]
    assert lines[2].split()[-2:] == ["173", "2.9"]
    assert "near-singular before: 0.1-0.2 s" in text and "near-singular after: none" in text
    assert "stroke used per leg after    25%" in text
