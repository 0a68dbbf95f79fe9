"""Splines: interpolation, C² continuity, derivative consistency; trajectory CSV reading."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

import gsp_jax
from gsp_jax import evaluate_spline, fit_spline, read_trajectory_csv, sample_spline

KNOTS = jnp.array([0.0, 0.5, 1.3, 2.0, 3.1])
VALUES = jnp.stack([jnp.sin(KNOTS), jnp.cos(2 * KNOTS), KNOTS**2], axis=1)


@pytest.mark.parametrize("boundary", ["clamped", "natural"])
def test_spline_interpolates_and_is_c2(boundary):
    spline = fit_spline(KNOTS, VALUES, boundary=boundary)
    y, _, _ = sample_spline(spline, KNOTS)
    np.testing.assert_allclose(y, VALUES, atol=1e-14)
    h = 1e-7
    for k in KNOTS[1:-1]:
        left, right = evaluate_spline(spline, k - h), evaluate_spline(spline, k + h)
        for order in range(3):  # value, slope and curvature continuous (jump ~ h * y''')
            np.testing.assert_allclose(left[order], right[order], atol=1e-5)
    _, v, a = sample_spline(spline, KNOTS[jnp.array([0, -1])])
    if boundary == "clamped":
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
    else:
        np.testing.assert_allclose(a, 0.0, atol=1e-12)


def test_spline_derivatives_are_the_derivatives():
    spline = fit_spline(KNOTS, VALUES)
    for t in [0.1, 0.77, 1.9, 2.5]:
        _, v, a = evaluate_spline(spline, t)
        np.testing.assert_allclose(
            jax.jacfwd(lambda s: evaluate_spline(spline, s)[0])(t), v, rtol=1e-12
        )
        np.testing.assert_allclose(
            jax.jacfwd(lambda s: evaluate_spline(spline, s)[1])(t), a, rtol=1e-12
        )


def test_spline_reproduces_a_cubic_exactly():
    t = jnp.linspace(0.0, 2.0, 7)
    cubic = 1 + 2 * t - t**2 + 0.5 * t**3
    slope = 2 - 2 * t + 1.5 * t**2
    spline = fit_spline(t, cubic[:, None], end_velocities=jnp.stack([slope[:1], slope[-1:]]))
    s = jnp.linspace(0.0, 2.0, 101)
    y, v, a = sample_spline(spline, s)
    np.testing.assert_allclose(y[:, 0], 1 + 2 * s - s**2 + 0.5 * s**3, atol=1e-13)
    np.testing.assert_allclose(a[:, 0], -2 + 3 * s, atol=1e-11)


def test_spline_is_differentiable_in_waypoints():
    def end_acceleration(values):
        return evaluate_spline(fit_spline(KNOTS, values), 1.0)[2].sum()

    check_grads(end_acceleration, (VALUES,), order=1, modes=("fwd", "rev"))


def test_bad_knots():
    with pytest.raises(ValueError, match="must increase strictly"):
        fit_spline(jnp.array([0.0, 1.0, 1.0]), jnp.zeros((3, 6)))
    with pytest.raises(ValueError, match="to match the knots"):
        fit_spline(jnp.array([0.0, 1.0]), jnp.zeros((3, 6)))
    with pytest.raises(ValueError, match="boundary"):
        fit_spline(KNOTS, VALUES, boundary="periodic")


def test_paper_track_passes_the_six_points():
    track = gsp_jax.paper_track(5.0)
    y, v, _ = sample_spline(track, jnp.arange(6.0))
    np.testing.assert_allclose(y, gsp_jax.paper_poses(), atol=1e-14)
    np.testing.assert_allclose(v[jnp.array([0, -1])], 0.0, atol=1e-15)


def _write(path, text):
    path.write_text(text)
    return path


def test_read_csv_degrees_and_column_order(tmp_path):
    path = _write(
        tmp_path / "t.csv", "phi,t,x,y,z,psi,theta,extra\n90,0,1,2,3,0,45,x\n180,1,1,2,3,10,45,y\n"
    )
    t, poses = read_trajectory_csv(path, degrees=True)
    np.testing.assert_allclose(t, [0, 1])
    np.testing.assert_allclose(poses[1], [1, 2, 3, np.deg2rad(10), np.pi / 4, np.pi])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,x,y,z,psi,theta\n0,0,0,2,0,0\n", "missing column.*phi"),
        ("t,x,y,z,psi,theta,phi\n0,0,0,2,0,0,0\n0,0,0,2,0,0,0\n", "row 3: time 0.0 is repeated"),
        ("t,x,y,z,psi,theta,phi\n1,0,0,2,0,0,0\n0,0,0,2,0,0,0\n", "row 3: time 0.0 is decreasing"),
        ("t,x,y,z,psi,theta,phi\n0,0,0,nan,0,0,0\n1,0,0,2,0,0,0\n", "row 2, column z: NaN"),
        (
            "t,x,y,z,psi,theta,phi\n0,0,0,two,0,0,0\n1,0,0,2,0,0,0\n",
            "row 2, column z: not a number",
        ),
        (
            "t,x,y,z,psi,theta,phi\n0,0,0,2,0,0\n1,0,0,2,0,0,0\n",
            r"row 2, column phi: not a number: '\(missing\)'",
        ),
        ("t,x,y,z,psi,theta,phi\n0,0,0,2,0,0,0\n", "at least two rows"),
        ("t,x,y,z,psi,theta,phi,x\n0,0,0,2,0,0,0,1\n1,0,0,2,0,0,0,1\n", r"column\(s\) x appear"),
        ("t,x,y,z,psi,theta,phi\n0,0,0,2,0,0,0\n1,0,0,2,0,0,0,5\n", "row 3: 8 cells but the"),
        ("t,x,y,z,psi,theta,phi\n\n0,0,0,2,0,0,0\n\n0,0,0,2,0,0,0\n", "row 5: time 0.0 is rep"),
    ],
)
def test_read_csv_bad_input(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        read_trajectory_csv(_write(tmp_path / "bad.csv", text))


POSE = "t,x,y,z,psi,theta,phi"
VEL = ",x_dot,y_dot,z_dot,psi_dot,theta_dot,phi_dot"
ACC = ",x_ddot,y_ddot,z_ddot,psi_ddot,theta_ddot,phi_ddot"


def test_read_csv_byte_order_mark_and_trailing_empty_cells(tmp_path):
    path = tmp_path / "excel.csv"
    path.write_bytes(
        b"\xef\xbb\xbf" + f"{POSE}\r\n0,0,0,2,0,0,0,,\r\n1,0,0,2,0,0.1,0,\r\n".encode()
    )
    t, poses = read_trajectory_csv(path)  # the mark is not part of the name "t"
    np.testing.assert_allclose(t, [0, 1])
    np.testing.assert_allclose(poses[1], [0, 0, 2, 0, 0.1, 0])


def test_read_rates_in_degrees(tmp_path):
    from gsp_jax import read_trajectory_rates

    values = {
        "pose": [1, 2, 3, 10, 20, 30],
        "vel": [0.1, 0.2, 0.3, 90, 180, -90],
        "acc": [1, 2, 3, 45, 0, 360],
    }
    # Columns in any order: the accelerations first here.
    header = f"{ACC[1:]},{POSE}{VEL}"
    rows = [
        ",".join(map(str, [*values["acc"], t, *values["pose"], *values["vel"]])) for t in (0, 1)
    ]
    path = _write(tmp_path / "r.csv", "\n".join([header, *rows]) + "\n")
    # Poses at rest beside rates that move: read as given, and the contradiction said.
    with pytest.warns(UserWarning) as said:
        t, poses, vel, acc = read_trajectory_rates(path, degrees=True)
    said = " ".join(str(w.message) for w in said)
    assert "psi_dot integrates to a motion while psi stays put" in said
    assert "psi_ddot integrates to a motion while psi stays put" in said
    np.testing.assert_allclose(t, [0, 1])
    np.testing.assert_allclose(poses[0], [1, 2, 3, *np.deg2rad([10, 20, 30])])
    np.testing.assert_allclose(vel[1], [0.1, 0.2, 0.3, np.pi / 2, np.pi, -np.pi / 2])
    np.testing.assert_allclose(acc[0], [1, 2, 3, np.pi / 4, 0, 2 * np.pi])
    np.testing.assert_array_equal(read_trajectory_csv(path, degrees=True)[1], poses)
    poses_only = _write(tmp_path / "p.csv", f"{POSE}\n0,0,0,2,0,0,0\n1,0,0,2,0,0,0\n")
    assert read_trajectory_rates(poses_only)[2:] == (None, None)
    only_vel = f"{POSE}{VEL}\n0,0,0,2,0,0,0,1,1,1,1,1,1\n1,0,0,2,0,0,0,1,1,1,1,1,1\n"
    _, _, vel, acc = read_trajectory_rates(_write(tmp_path / "v.csv", only_vel))
    assert acc is None and vel.shape == (2, 6)


@pytest.mark.parametrize(
    ("header", "message"),
    [
        (POSE + ",x_dot,y_dot", r"velocities columns .*missing column\(s\) z_dot, psi_dot"),
        (POSE + VEL + ",phi_ddot", r"accelerations columns .*missing column\(s\) x_ddot"),
    ],
)
def test_read_rates_refuses_a_partial_group(tmp_path, header, message):
    from gsp_jax import read_trajectory_rates

    cells = len(header.split(","))
    row = ",".join(["0"] * cells)
    path = _write(tmp_path / "bad.csv", f"{header}\n{row}\n1{row[1:]}\n")
    with pytest.raises(ValueError, match=message):
        read_trajectory_rates(path)
    read_trajectory_csv(path)  # the pose reader ignores the rate columns


def test_read_csv_warns_on_degrees_declared_as_radians(tmp_path):
    path = _write(tmp_path / "deg.csv", "t,x,y,z,psi,theta,phi\n0,0,0,2,0,30,0\n1,0,0,2,0,35,0\n")
    with pytest.warns(UserWarning, match="read as radians"):
        read_trajectory_csv(path)


@pytest.mark.parametrize(
    ("angles", "message"),
    [
        (
            "0,5.0,0",
            r"theta reaches 5 rad \(286 deg\), beyond any real tilt .*were they degrees\? "
            r"use --degrees / degrees=True",
        ),
        ("0,1.7,0", r"theta reaches 1.7 rad"),  # a 1.7-degree tilt logged in degrees
        ("7.0,0,0", r"psi reaches 7 rad \(401 deg\), beyond a full turn: were they degrees"),
        ("0,0,-400", r"phi reaches 400 rad .*not degrees either"),
        (None, None),  # psi and phi up to +-pi, theta 1.05 rad (60 deg): a real motion
    ],
)
def test_read_csv_units_hint(tmp_path, angles, message):
    import warnings

    rows = "0,0,0,2,3.14,1.05,-3.14\n" + (f"1,0,0,2,{angles}\n" if angles else "1,0,0,2,0,0,0\n")
    path = _write(tmp_path / "a.csv", "t,x,y,z,psi,theta,phi\n" + rows)
    if message is None:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            read_trajectory_csv(path)
    else:
        with pytest.warns(UserWarning, match=message):
            read_trajectory_csv(path)
    read_trajectory_csv(path, degrees=True)  # declared degrees: no hint (errors are warnings)


@pytest.mark.parametrize("samples", [0, -3, 2.5, True, "20"])
def test_dense_times_refuses_a_bad_density(samples):
    spline = fit_spline(KNOTS, VALUES)
    with pytest.raises(ValueError, match="samples_per_interval: expected an integer >= 1"):
        gsp_jax.dense_times(spline, samples)
    assert gsp_jax.dense_times(spline, np.int64(2)).shape == (2 * (len(KNOTS) - 1) + 1,)
