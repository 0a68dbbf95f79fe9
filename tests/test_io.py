"""Result files: the workspace CSV round trip, the platform JSON, and atomic replacement (a
failed write leaves an existing file as it was)."""

import csv
import os
import stat
from types import SimpleNamespace

import numpy as np
import pytest
from reference import build_fields

import gsp_jax
from gsp_jax import write_platform_json, write_workspace_csv
from gsp_jax.internal import BUILD_COLUMNS

OLD = "an earlier result\n"


def _workspace(shape=(3, 4)):
    rng = np.random.default_rng(0)
    return gsp_jax.WorkspaceMap(
        poses=rng.normal(size=(*shape, 6)),
        condition_number=rng.uniform(1.0, 1e4, shape),
        max_abs_force=rng.uniform(0.0, 1e3, shape),
        within_stroke=rng.uniform(size=shape) > 0.3,
        near_singular=rng.uniform(size=shape) > 0.7,
        **build_fields(shape, joints_ok=rng.uniform(size=shape) > 0.5),
    )


def test_workspace_csv_round_trip(tmp_path):
    result = _workspace()
    path = write_workspace_csv(tmp_path / "sub" / "map.csv", result.poses, result)
    assert path == tmp_path / "sub" / "map.csv"
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == [
        "x",
        "y",
        "z",
        "psi",
        "theta",
        "phi",
        "condition_number",
        "max_abs_force",
        "within_stroke",
        "near_singular",
        *BUILD_COLUMNS,
    ]
    data = np.array(rows[1:], float)
    assert data.shape == (12, 15)
    np.testing.assert_allclose(data[:, :6], result.poses.reshape(-1, 6), rtol=1e-15, atol=0)
    np.testing.assert_allclose(data[:, 6], result.condition_number.ravel(), rtol=1e-15)
    np.testing.assert_allclose(data[:, 7], result.max_abs_force.ravel(), rtol=1e-15)
    flags = [result.within_stroke, result.near_singular, result.joints_ok, result.legs_clear]
    np.testing.assert_array_equal(data[:, 8:12], np.stack([f.ravel() for f in flags], -1))
    np.testing.assert_allclose(data[:, 12], 0.6, rtol=1e-15)  # the largest base joint angle
    np.testing.assert_allclose(data[:, 13], 0.3, rtol=1e-15)
    np.testing.assert_allclose(data[:, 14], result.leg_clearance.ravel(), rtol=1e-15)


def test_platform_json_round_trip(tmp_path):
    platform = gsp_jax.paper_platform()
    loaded = gsp_jax.load_platform(write_platform_json(tmp_path / "p.json", platform))
    for name in ("base_anchors", "platform_anchors", "inertia", "leg_min", "leg_max"):
        np.testing.assert_allclose(getattr(loaded, name), getattr(platform, name), rtol=1e-15)


def _existing(tmp_path):
    path = tmp_path / "result.csv"
    path.write_text(OLD)
    return path


def _bad_forces(n=4):
    """An analysis whose last row cannot be written: rows before it are, then the write
    fails part-way."""
    forces = np.ones((n, 6), dtype=object)
    forces[-1, 2] = "not a number"
    return SimpleNamespace(
        forces=forces,
        condition_number=np.full(n, 10.0),
        near_singular=np.zeros(n, bool),
        within_stroke=np.ones(n, bool),
        **build_fields((n,)),
    )


def test_failed_forces_write_leaves_the_existing_file(tmp_path):
    path = _existing(tmp_path)
    with pytest.raises(ValueError, match="not a number"):
        gsp_jax.write_forces_csv(path, np.arange(4.0), _bad_forces())
    assert path.read_text() == OLD
    assert os.listdir(tmp_path) == ["result.csv"]  # no partial file left beside it


def test_failed_workspace_write_leaves_the_existing_file(tmp_path):
    path = _existing(tmp_path)
    result = _workspace()
    condition = result.condition_number.astype(object)
    condition[-1, -1] = "not a number"
    with pytest.raises(ValueError, match="not a number"):
        write_workspace_csv(
            path, result.poses, SimpleNamespace(**(vars(result) | {"condition_number": condition}))
        )
    assert path.read_text() == OLD
    assert os.listdir(tmp_path) == ["result.csv"]


def test_successful_write_replaces_with_an_ordinary_file(tmp_path):
    path = _existing(tmp_path)
    result = _workspace((2, 2))
    write_workspace_csv(path, result.poses, result)
    assert path.read_text().startswith("x,y,z,")
    assert os.listdir(tmp_path) == ["result.csv"]
    plain = tmp_path / "plain"
    plain.write_text("")  # the permissions open() gives (umask applied), not a temp file's
    assert stat.S_IMODE(path.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode)


def test_a_killed_runs_leftover_is_removed_by_the_next_write(tmp_path):
    """A SIGKILLed writer leaves its hidden temporary file: the next write of the same output
    removes it; a live process's file (a concurrent run's) stays."""
    import signal
    import subprocess
    import sys

    path = _existing(tmp_path)
    code = (
        "import sys, time; from pathlib import Path; from gsp_jax.io._atomic import replacing\n"
        "with replacing(Path(sys.argv[1])) as f:\n    f.write('part'); f.flush()\n"
        "    print('writing', flush=True); time.sleep(60)\n"
    )
    writer = subprocess.Popen([sys.executable, "-c", code, str(path)], stdout=subprocess.PIPE)
    assert writer.stdout.readline() == b"writing\n"
    writer.send_signal(signal.SIGKILL)
    writer.wait()
    writer.stdout.close()
    (left,) = [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    live = tmp_path / f".result.csv.{os.getpid()}-0123456789ab.tmp"
    live.write_text("a concurrent run's")
    result = _workspace((2, 2))
    write_workspace_csv(path, result.poses, result)
    assert not left.exists() and live.exists()
    assert sorted(os.listdir(tmp_path)) == [live.name, "result.csv"]


def test_forces_csv_flags(tmp_path):
    analysis = SimpleNamespace(
        forces=np.arange(18.0).reshape(3, 6),
        condition_number=np.array([10.0, 2e3, 30.0]),
        near_singular=np.array([False, True, False]),
        within_stroke=np.array([True, True, False]),
        **build_fields((3,), legs_clear=[True, False, True]),
    )
    path = gsp_jax.write_forces_csv(tmp_path / "f.csv", np.arange(3.0), analysis)
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0][7:] == ["condition_number", "near_singular", "within_stroke", *BUILD_COLUMNS]
    data = np.array(rows[1:], float)
    np.testing.assert_array_equal(data[:, 1:7], analysis.forces)
    np.testing.assert_array_equal(data[:, 8:12], [[0, 1, 1, 1], [1, 1, 1, 0], [0, 0, 1, 1]])
    np.testing.assert_allclose(data[:, 12:], [[0.6, 0.3, 0.05]] * 3, rtol=1e-15)


def _platform_json(tmp_path, **changes):
    import json

    data = gsp_jax.platform_to_dict(gsp_jax.paper_platform()) | changes
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"mass": True}, r"p.json: Platform.mass: not a numeric array: true \(a boolean\)"),
        ({"mass": "15"}, r"Platform.mass: .*\"15\" \(a string\) where a number is expected"),
        ({"com": [0, None, 0]}, r"Platform.com: .*null \(no value\)"),
        ({"leg_max": {"all": 3}}, r"Platform.leg_max: .*\(a table\)"),
        ({"friction": {"viscous": False}}, r"friction.viscous: not a number: false \(a boolean"),
    ],
)
def test_non_numbers_refused(tmp_path, changes, message):
    with pytest.raises(ValueError, match=message):
        gsp_jax.load_machine(_platform_json(tmp_path, **changes))


def test_millimetres_judged_and_declared(tmp_path):
    """A file without ``units`` whose sizes are implausible for metres is refused naming the
    file and the likely unit: the paper's machine in mm (anchors beyond 50 m), and a desktop
    stage in mm whose anchors (45 mm) alone would pass but whose 0.3 kg plate would be lighter
    than paper; declared ``"mm"``, both read as the same machine in metres."""
    paper = gsp_jax.platform_to_dict(gsp_jax.paper_platform())
    lengths = ("base_anchors", "platform_anchors", "leg_min", "leg_max")
    mm = {k: (np.asarray(paper[k]) * 1000).tolist() for k in (*lengths, "com")}
    mm["inertia"] = (np.asarray(paper["inertia"]) * 1e6).tolist()  # kg mm²
    with pytest.raises(ValueError, match=r"p.json: base_anchors reach .* is the file in mm\?"):
        gsp_jax.load_platform(_platform_json(tmp_path, **mm))
    declared = gsp_jax.load_platform(_platform_json(tmp_path, **mm, units="mm"))
    for key in (*lengths, "com", "inertia"):
        np.testing.assert_allclose(getattr(declared, key), paper[key], rtol=1e-15, atol=1e-15)
    vouched = gsp_jax.load_platform(_platform_json(tmp_path, leg_max=150.0, units="m"))
    assert float(vouched.leg_max[0]) == 150.0  # "m" said: taken as given
    radius = np.sqrt(np.mean(np.sum(np.asarray(paper["platform_anchors"]) ** 2, axis=-1)))
    desk_m = {k: (np.asarray(paper[k]) * 0.045 / radius).tolist() for k in lengths}
    desk_m |= {"mass": 0.3, "inertia": np.diag([1.5e-4, 1.5e-4, 3e-4]).tolist()}
    desk_mm = {k: (np.asarray(desk_m[k]) * 1000).tolist() for k in lengths}
    desk_mm |= {"mass": 0.3, "inertia": np.diag([150.0, 150.0, 300.0]).tolist()}  # kg mm²
    with pytest.raises(ValueError, match=r"a mass of 0.3 kg spread over a plate of radius 45 m"):
        gsp_jax.load_platform(_platform_json(tmp_path, **desk_mm))
    in_mm = gsp_jax.load_platform(_platform_json(tmp_path, **desk_mm, units="mm"))
    in_m = gsp_jax.load_platform(_platform_json(tmp_path, **desk_m))
    pose = np.array([0.0, 0.0, 0.05, 0.1, 0.05, 0.0])
    np.testing.assert_allclose(
        gsp_jax.leg_lengths(in_mm, pose), gsp_jax.leg_lengths(in_m, pose), rtol=1e-14
    )
    np.testing.assert_allclose(in_mm.inertia, in_m.inertia, rtol=1e-14)
    mixed = desk_mm | {"inertia": desk_m["inertia"]}  # kg m² beside lengths in mm
    with pytest.raises(ValueError, match=r"radius of gyration .* different units \(units 'mm'\)"):
        gsp_jax.load_platform(_platform_json(tmp_path, **mixed, units="mm"))
    legs = {"m1": 1.0, "e1": 0.1, "i1_perp": 0.01, "m2": 1.0, "e2": 0.1, "i2_perp": 0.01}
    with pytest.raises(ValueError, match=r"units 'mm' converts .*; legs must then be given"):
        gsp_jax.load_platform(_platform_json(tmp_path, **desk_mm, units="mm", legs=legs))
    with pytest.raises(ValueError, match=r"units: expected one of 'm', 'mm', got 'inch'"):
        gsp_jax.load_platform(_platform_json(tmp_path, units="inch"))
    gsp_jax.load_platform(_platform_json(tmp_path))  # the paper's platform, in metres
