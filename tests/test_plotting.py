"""Plots a user can read: the axis scales chosen, ticks as plain numbers, the legends (legs,
shading, threshold, starts), the drive panels, and nothing drawn outside the axes or the
figure. Small arrays and duck-typed inputs: one JAX computation (the 3-D drawing's legs)."""

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.text import Text
from mpl_toolkits.mplot3d.art3d import Text3D
from scipy.spatial.transform import Rotation

import gsp_jax
from gsp_jax import plotting
from gsp_jax.internal import condition_scale, force_scale

T = np.linspace(0.0, 4.0, 81)
#: Forces of a desktop machine: a narrow positive range, N, ``(81, 6)``.
NARROW = 3.5 + 1.5 * np.sin(np.pi * T[:, None] + np.arange(6)[None, :])
#: Condition numbers near 4.5, far below the threshold.
LOW_CONDITION = 4.5 + 0.2 * np.sin(np.pi * T)


def _drawn_texts_inside(fig) -> None:
    """Every text drawn (titles, axis and tick labels, legends, annotations) lies inside the
    figure. Tick labels are judged through their axis's drawn extent: the ticks outside the
    view keep labels that are not drawn. A 3-D text's 2-D extent is not where it is drawn
    (matplotlib projects it only while drawing): the anchors' labels are left out, placed at
    points that lie within the axes' limits."""
    fig.draw_without_rendering()
    renderer = fig._get_renderer()  # the one draw_without_rendering used
    box = fig.bbox
    tick_labels = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis, *([ax.zaxis] if hasattr(ax, "zaxis") else [])):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                tick_labels |= {tick.label1, tick.label2}
            extent = axis.get_tightbbox(renderer)
            if extent is not None:
                assert box.x0 - 1 <= extent.x0 and extent.x1 <= box.x1 + 1, axis
                assert box.y0 - 1 <= extent.y0 and extent.y1 <= box.y1 + 1, axis
    for text in fig.findobj(Text):
        if text in tick_labels or isinstance(text, Text3D) or not text.get_text().strip():
            continue
        if not text.get_visible():
            continue
        extent = text.get_window_extent(renderer)
        assert box.x0 - 1 <= extent.x0 and extent.x1 <= box.x1 + 1, text.get_text()
        assert box.y0 - 1 <= extent.y0 and extent.y1 <= box.y1 + 1, text.get_text()


def _legend_texts(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _tick_labels(axis) -> list[str]:
    """The labels of the ticks drawn in view."""
    lo, hi = sorted(axis.get_view_interval())
    ticks = zip(axis.get_majorticklocs(), axis.get_majorticklabels(), strict=False)
    return [label.get_text() for loc, label in ticks if lo <= loc <= hi and label.get_text()]


@pytest.mark.parametrize(
    ("values", "scale"),
    [
        (np.array([2.89446, 3.5, 4.71161]), "linear"),  # the two odd ticks
        (NARROW, "linear"),
        (np.sin(np.linspace(0, 10, 50)), "linear"),  # through zero, no spike
        (np.geomspace(1.0, 1e5, 50), "log"),
        (np.concatenate([np.geomspace(1.0, 1e5, 50), [0.0]]), "symlog"),  # a zero: no log
        (np.concatenate([300 * np.sin(np.linspace(0, 10, 99)), [3e9]]), "symlog"),
        (-np.geomspace(1.0, 1e5, 50), "symlog"),
        (np.array([np.nan, np.inf]), "linear"),
        (np.zeros(4), "linear"),
    ],
)
def test_force_scale(values, scale):
    assert force_scale(values) == scale


def test_condition_scale():
    assert condition_scale(LOW_CONDITION) == "linear"
    assert condition_scale(np.array([24.0, 1e3, 6e8])) == "log"
    assert condition_scale(np.array([3.0, 3.0])) == "linear"


def test_narrow_forces_get_linear_axes_with_plain_ticks_and_no_threshold_stretch():
    fig = plotting.plot_forces_and_condition(T, NARROW, LOW_CONDITION, title="desktop")
    ax_q, ax_c = fig.axes
    fig.draw_without_rendering()
    assert ax_q.get_yscale() == "linear" and ax_c.get_yscale() == "linear"
    for axis in (ax_q.yaxis, ax_c.yaxis):
        labels = _tick_labels(axis)
        assert len(labels) >= 3
        for label in labels:
            float(label.replace("\N{MINUS SIGN}", "-"))  # a plain number, no ×10^k
    assert ax_c.get_ylim()[1] < 10  # the threshold at 1000 does not drive the axis
    assert "threshold 1000 (above the axis)" in _legend_texts(ax_c)
    assert not any("near-singular" in t for t in _legend_texts(ax_c))  # nothing shaded
    _drawn_texts_inside(fig)


def test_six_legs_distinct_in_colour_and_style_with_a_legend():
    fig = plotting.plot_forces_and_condition(T, NARROW, LOW_CONDITION)
    ax_q = fig.axes[0]
    pairs = {(line.get_color(), line.get_linestyle()) for line in ax_q.lines[:6]}
    assert len(pairs) == 6
    assert len({colour for colour, _ in pairs}) == 6
    assert len({style for _, style in pairs}) >= 3
    assert _legend_texts(ax_q) == [f"leg {i}" for i in range(1, 7)]


def test_spiky_forces_symlog_shading_and_threshold_in_the_legend():
    forces = 300 * np.sin(np.pi * T[:, None] + np.arange(6)[None, :])
    forces[40] = 3e9  # the singular point of the paper's track
    cond = 50 + 0 * T
    cond[38:43] = [2e3, 1e5, 6e8, 1e5, 2e3]
    fig = plotting.plot_forces_and_condition(T, forces, cond)
    ax_q, ax_c = fig.axes
    assert ax_q.get_yscale() == "symlog" and ax_c.get_yscale() == "log"
    assert "threshold 1000" in _legend_texts(ax_c)  # within the data's range: drawn
    assert "near-singular (condition > 1000)" in _legend_texts(ax_c)
    fig.draw_without_rendering()
    assert len(_tick_labels(ax_q.yaxis)) <= 9  # not every decade of both signs
    _drawn_texts_inside(fig)


def test_drive_panels():
    speed = 100 * np.cos(np.pi * T[:, None] + np.arange(6)[None, :])  # rad/s
    drive = gsp_jax.DriveRequirements(
        speed=speed, torque=NARROW / 500, current=NARROW / 50, voltage=None, electrical_power=None
    )
    fig = plotting.plot_forces_and_condition(
        T, NARROW, LOW_CONDITION, drive=drive, title="with a drive"
    )
    assert len(fig.axes) == 5
    labels = [ax.get_ylabel() for ax in fig.axes[1:4]]
    assert labels == ["motor torque [N·m]", "motor speed [rpm]", "motor current [A]"]
    np.testing.assert_allclose(fig.axes[2].lines[0].get_ydata(), speed[:, 0] * 60 / (2 * np.pi))
    for ax in fig.axes[1:4]:  # the legs' styles as in the forces' panel
        assert [(line.get_color(), line.get_linestyle()) for line in ax.lines[:6]] == [
            (line.get_color(), line.get_linestyle()) for line in fig.axes[0].lines[:6]
        ]
    _drawn_texts_inside(fig)
    assert len(plotting.plot_forces_and_condition(T, NARROW, LOW_CONDITION).axes) == 2
    with pytest.raises(ValueError, match="drive.torque"):
        plotting.plot_forces_and_condition(
            T, NARROW, LOW_CONDITION, drive=drive._replace(torque=NARROW[:3])
        )


def test_design_history_legend_per_start():
    steps = np.arange(5.0)[:, None]
    history = SimpleNamespace(
        objective=2.0 + np.exp(-steps) * np.array([[1.0, 2.0, 3.0]]),
        worst_condition=3.0 + 300 * np.exp(-steps) * np.ones((1, 3)),  # 303 to 8.5
    )
    fig = plotting.plot_design_history(history, chosen_start=1, title="history")
    ax_o, ax_c = fig.axes
    assert _legend_texts(ax_o) == ["start 1", "start 2 (chosen)", "start 3"]
    assert len(ax_c.lines) == 3
    assert ax_o.get_yscale() == "linear" and ax_c.get_yscale() == "log"
    fig.draw_without_rendering()
    for label in _tick_labels(ax_c.yaxis):  # 3, 10, 30: not 3×10^0
        float(label)
    assert all(float(t).is_integer() for t in ax_c.get_xticks())  # steps, not 2.5
    narrow = SimpleNamespace(
        objective=history.objective, worst_condition=3.0 + 0.2 * steps * np.ones((1, 3))
    )
    fig = plotting.plot_design_history(narrow)
    assert fig.axes[1].get_yscale() == "linear"  # 3 to 3.8: a log axis would show two ticks
    _drawn_texts_inside(fig)


def test_design_comparison_scales_follow_the_data():
    def analysis(scale):
        return SimpleNamespace(condition_number=scale * LOW_CONDITION, forces=scale * NARROW)

    fig = plotting.plot_design_comparison(T, analysis(1.0), analysis(1.1))
    ax_c, ax_q = fig.axes
    assert ax_c.get_yscale() == "linear" and ax_q.get_yscale() == "linear"
    assert _legend_texts(ax_c) == ["before", "after", "threshold 1000 (above the axis)"]
    spiky = SimpleNamespace(condition_number=np.geomspace(20, 6e8, 81), forces=NARROW * 1e6)
    fig = plotting.plot_design_comparison(T, spiky, analysis(1.0))
    assert fig.axes[0].get_yscale() == "log" and fig.axes[1].get_yscale() == "log"
    _drawn_texts_inside(fig)


def test_workspace_maps_side_by_side():
    x, y = np.linspace(-0.05, 0.05, 5), np.linspace(-0.04, 0.04, 4)
    cond = 10 ** (1 + np.add.outer(x, y) * 40)  # 10^-0.6 .. 10^4.6
    force = 5 + np.add.outer(x, y)
    mask = np.zeros((5, 4), bool)
    mask[0, 0] = True
    fig = plotting.plot_workspace_maps(
        x, y, cond, force, xlabel="x [m]", ylabel="y [m]", mask=mask, title="z = 0.2 m fixed"
    )
    ax_c, ax_q = fig.axes[:2]
    assert fig.get_suptitle() == "z = 0.2 m fixed"
    assert ax_c.collections[0].norm.__class__.__name__ == "LogNorm"
    assert ax_q.collections[0].norm.__class__.__name__ == "Normalize"  # 4.9 .. 5.1 N
    assert "(red line: 1000)" in ax_c.get_title() and len(ax_c.collections) == 2  # contour
    drawn = np.ma.masked_invalid(ax_q.collections[0].get_array())  # [j, i] at (x[i], y[j])
    assert np.ma.getmaskarray(drawn).sum() == 1 and drawn[0, 0] is np.ma.masked  # blank
    _drawn_texts_inside(fig)


def test_workspace_colour_scale_by_range_and_a_long_title_kept_inside():
    x, y = np.linspace(-1.0, 1.0, 4), np.linspace(-1.0, 1.0, 3)
    narrow = 21 + np.add.outer(x, y)
    title = "worst-case position error, x, y, z = 0, 0, 0.2 m fixed, tilts without twist about z"
    fig = plotting.plot_workspace(x, y, narrow, xlabel="x [m]", ylabel="y [m]", title=title)
    assert fig.axes[0].collections[0].norm.__class__.__name__ == "Normalize"
    _drawn_texts_inside(fig)  # wrapped, not cut at the figure's edges
    wide = 10 ** (1 + np.add.outer(x, y))
    fig = plotting.plot_workspace(x, y, wide, xlabel="x [m]", ylabel="y [m]")
    assert fig.axes[0].collections[0].norm.__class__.__name__ == "LogNorm"
    fig = plotting.plot_workspace(x, y, wide, xlabel="x [m]", ylabel="y [m]", log=False)
    assert fig.axes[0].collections[0].norm.__class__.__name__ == "Normalize"


def test_platform_triad_within_the_axes_on_a_small_platform():
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3)  # 0.1 m plate
    pose = np.array([0.005, -0.005, 0.22, 0.1, 0.3, -0.1])
    fig = plotting.plot_platform(platform, pose, title="desktop")
    ax = fig.axes[0]
    R = Rotation.from_euler("ZXZ", pose[3:]).as_matrix()
    tips = pose[None, :3] + 0.5 * 0.1 * R.T  # rows: the frame's axes' tips, world frame
    for k, limits in enumerate([ax.get_xlim(), ax.get_ylim(), ax.get_zlim()]):
        assert limits[0] <= tips[:, k].min() and tips[:, k].max() <= limits[1]
    _drawn_texts_inside(fig)


def test_map_titles_name_the_fixed_coordinates():
    from argparse import Namespace

    from gsp_jax.internal import map_fixed

    plane = Namespace(tilt=None, parametrisation="zxz", degrees=False, z=0.2, orientation=None)
    assert map_fixed(plane) == "z = 0.2 m, ψ = 0, θ = 0, φ = 0 rad fixed"
    plane.orientation, plane.degrees, plane.z = [0.0, 10.0, 0.0], True, 0.185876
    assert map_fixed(plane) == "z = 0.1859 m, ψ = 0, θ = 10, φ = 0 deg fixed"
    plane.parametrisation, plane.orientation = "quaternion", None
    assert map_fixed(plane) == "z = 0.1859 m, qw = 1, qx = 0, qy = 0, qz = 0 fixed"
    tilt = Namespace(tilt=30.0, position=[0.0, 0.0, 2.5])
    assert map_fixed(tilt) == "x, y, z = 0, 0, 2.5 m fixed, tilts without twist about z"


def test_forces_command_plots_the_drive(tmp_path, monkeypatch):
    """``gsp-jax forces`` on a machine with a drive draws its torque, speed and current."""
    import json

    from gsp_jax import cli

    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3).replace(
        mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25
    )
    drive = {"lead": 0.004, "efficiency": 0.9, "motor_inertia": 5e-6, "screw_inertia": 2e-6}
    drive |= {"torque_constant": 0.05, "resistance": 2.0}
    machine = tmp_path / "desktop.json"
    machine.write_text(json.dumps(gsp_jax.platform_to_dict(platform) | {"drive": drive}))
    t = np.linspace(0.0, 1.0, 11)
    rows = np.column_stack(
        [t, 0.01 * np.sin(np.pi * t), 0 * t, 0.2 + 0 * t, 0 * t, 0.05 * t, 0 * t]
    )
    trajectory = tmp_path / "traj.csv"
    np.savetxt(trajectory, rows, delimiter=",", header="t,x,y,z,psi,theta,phi", comments="")
    figures = []
    monkeypatch.setattr(plotting, "save", lambda fig, path: figures.append(fig) or path)
    argv = ["forces", str(trajectory), "--platform", str(machine), "--dense", "2"]
    assert cli.main([*argv, "-o", str(tmp_path / "f.csv"), "--plot", str(tmp_path / "f.png")]) == 0
    (fig,) = figures
    assert [ax.get_ylabel().split(" [")[0] for ax in fig.axes] == [
        "actuator force Q",
        "motor torque",
        "motor speed",
        "motor current",
        "condition number",
    ]
