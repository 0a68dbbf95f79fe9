"""No silent wrong answer and nothing lost, at the command line: every bad option, output
path or input file exits 2 with a message naming it, before any work (no JAX program is
compiled) and with nothing written; Ctrl-C and SIGTERM exit 130 and 143 leaving no partial
file; ``forces --smooth`` and the rate columns reach the library."""

import csv
import json
import os
import shutil
import signal
import threading
import time
from types import SimpleNamespace

import jax.monitoring
import numpy as np
import pytest
from reference import build_fields

import gsp_jax
from gsp_jax import cli

HEADER = "t,x,y,z,psi,theta,phi"
ROWS = "0,0,0,2.5,0,0,0\n1,0.1,0,2.5,0,0.1,0\n2,0.2,0,2.5,0,0.2,0\n"
RATES = ",".join(f"{c}_dot" for c in HEADER.split(",")[1:])
ACCELS = ",".join(f"{c}_ddot" for c in HEADER.split(",")[1:])
ZEROS = ",0,0,0,0,0,0"

_QUAT = "t,x,y,z,qw,qx,qy,qz\n"

#: Extra input files of the catalogue, by name: (file name, text).
FILES = {
    "traj_mm": ("traj_mm.csv", f"{HEADER}\n0,0,0,2500,0,0,0\n1,100,0,2500,0,0.1,0\n"),
    "ros": ("ros.csv", f"{_QUAT}0,0,0,2.5,0,0,0.0499792,0.9987503\n1,0,0,2.5,0,0,0,1\n"),
    "mm_measured": (
        "mm_measured.csv",
        "x,y,z,psi,theta,phi,q1,q2,q3,q4,q5,q6\n"
        + "".join(f"{d},0,2500,0,0,0,{','.join(['2600'] * 6)}\n" for d in (0, 10, 20, 30)),
    ),
    "mm_readings": (
        "mm_readings.csv",
        "x,y,z,psi,theta,phi,q1,q2,q3,q4,q5,q6\n"
        + "".join(f"{d},0,2.5,0,0,0,{','.join(['2600'] * 6)}\n" for d in (0, 0.01, 0.02, 0.03)),
    ),
    "dup": ("dup.csv", "t,x,y,z,psi,theta,phi,z\n0,0,0,2.5,0,0,0,1\n1,0,0,2.5,0,0,0,1\n"),
    "wide": ("wide.csv", f"{HEADER}\n0,0,0,2.5,0,0,0\n1,0,0,2.5,0,0,0,7\n"),
    "half_rates": (
        "half.csv",
        f"{HEADER},x_dot,y_dot,z_dot\n0,0,0,2.5,0,0,0,0,0,0\n1,0,0,2.5,0,0,0,0,0,0\n",
    ),
    "half_accels": (
        "half_acc.csv",
        f"{HEADER},{RATES},x_ddot\n" + "".join(f"{t},0,0,2.5,0,0,0{ZEROS},0\n" for t in (0, 1)),
    ),
    "nan_rate": (
        "nan_rate.csv",
        f"{HEADER},{RATES}\n0,0,0,2.5,0,0,0,0,0,0,0,nan,0\n1,0,0,2.5,0,0,0{ZEROS}\n",
    ),
    "word_accel": (
        "word.csv",
        f"{HEADER},{ACCELS}\n0,0,0,2.5,0,0,0{ZEROS}\n1,0,0,2.5,0,0,0,0,0,fast,0,0,0\n",
    ),
}


def _platform_file(**changes) -> str:
    return json.dumps(gsp_jax.platform_to_dict(gsp_jax.paper_platform()) | changes)


def _toml(**changes) -> str:
    data = gsp_jax.platform_to_dict(gsp_jax.paper_platform()) | changes
    return "".join(f"{k} = {json.dumps(v)}\n" for k, v in data.items())


def _legs_true() -> str:
    legs = {"m1": True, "e1": 0.6, "i1_perp": 0.96, "m2": 4.0, "e2": 0.75, "i2_perp": 0.75}
    return _platform_file(legs=legs)


def _in_mm(scale=1000.0, **changes) -> str:
    """The paper's platform with its lengths multiplied by ``scale`` (in mm: no units key)."""
    data = gsp_jax.platform_to_dict(gsp_jax.paper_platform())
    for key in ("base_anchors", "platform_anchors", "leg_min", "leg_max"):
        data[key] = (np.asarray(data[key]) * scale).tolist()
    return json.dumps(data | changes)


#: A small stage drawn in mm: anchors within 30 mm and strokes within 90 mm (within the
#: 50 m and 100 m that alone would pass), a 0.3 kg plate.
_DESK = 15.0

PLATFORMS = {
    "mm_paper": ("mm_paper.json", lambda: _in_mm()),
    "mm_desk": ("mm_desk.json", lambda: _in_mm(_DESK, mass=0.3)),
    "mass_true": ("mass_true.json", lambda: _platform_file(mass=True)),
    "mass_string": ("mass_string.json", lambda: _platform_file(mass="15")),
    "mass_null": ("mass_null.json", lambda: _platform_file(mass=None)),
    "anchor_true": (
        "anchor_true.json",
        lambda: _platform_file(base_anchors=[[1, 0, 0]] * 5 + [[1, 0, True]]),
    ),
    "legs_true": ("legs_true.json", _legs_true),
    "toml_true": ("mass_true.toml", lambda: _toml(mass=True)),
}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The input files, shared by the cases (none of them may change them)."""
    root = tmp_path_factory.mktemp("inputs")
    paths = {"traj": root / "traj.csv", "platform": root / "platform.json"}
    paths["traj"].write_text(f"{HEADER}\n{ROWS}")
    paths["platform"].write_text(_platform_file())
    for key, (name, text) in FILES.items():
        paths[key] = root / name
        paths[key].write_text(text)
    for key, (name, text) in PLATFORMS.items():
        paths[key] = root / name
        paths[key].write_text(text())
    paths["file"] = root / "a_file"
    paths["file"].write_text("not a folder\n")
    paths["folder"] = root / "a_folder"
    paths["folder"].mkdir()
    (root / "busy").mkdir()
    paths["busy"] = root / "busy"
    (root / "busy" / "optimise.png").mkdir()  # an output name taken by a folder
    return paths


@pytest.fixture
def compiles():
    """The JAX programs compiled while the test runs, by name of the event."""
    events = []

    def listener(name, secs, **kwargs):
        if name == "/jax/core/compile/backend_compile_duration":
            events.append(name)

    jax.monitoring.register_event_duration_secs_listener(listener)
    yield events
    jax.monitoring.unregister_event_duration_listener(listener)


FORCES = ["forces", "{traj}", "--platform", "{platform}", "-o", "{out}/f.csv"]
WORKSPACE = ["workspace", "--platform", "{platform}", "-o", "{out}/w.csv"]
PLANE = ["--x", "-1", "1", "--y", "-1", "1", "--z", "2.5", "--n", "3"]
TILT = ["--position", "0", "0", "2.5", "--tilt", "20", "--degrees", "--n", "3"]
OPTIMISE = ["optimise", "--out", "{out}", "--no-plot"]
OPT_PLOT = ["optimise", "--out", "{out}"]

# (id, argv, message regex). Every case exits 2, prints one error line naming what is wrong,
# writes nothing, compiles nothing.
CATALOGUE = [
    # forces: values
    ("gravity-nan", [*FORCES, "--gravity", "nan"], r"--gravity: must be finite, got nan"),
    ("gravity-inf", [*FORCES, "--gravity=-inf"], r"--gravity: must be finite"),
    ("wrench-nan", [*FORCES, "--wrench", "0", "0", "nan", "0", "0", "0"], r"--wrench: must be"),
    ("wrench-inf", [*FORCES, "--wrench", "inf", "0", "0", "0", "0", "0"], r"--wrench: must be"),
    ("dense-0", [*FORCES, "--dense", "0"], r"--dense: must be >= 1, got 0"),
    ("dense-negative", [*FORCES, "--dense", "-3"], r"--dense: must be >= 1, got -3"),
    ("smooth-0", [*FORCES, "--smooth", "0"], r"--smooth: must be a finite number > 0, got 0"),
    ("smooth-negative", [*FORCES, "--smooth", "-5"], r"--smooth: must be a finite number > 0"),
    ("smooth-nan", [*FORCES, "--smooth", "nan"], r"--smooth: must be a finite number > 0"),
    # forces: output paths
    ("output-folder", [*FORCES[:-1], "{folder}"], r"-o/--output: .*a_folder is a folder"),
    ("output-device", [*FORCES[:-1], "/dev/null"], r"-o/--output: /dev/null is not a regular file"),
    (
        "output-under-a-file",
        [*FORCES[:-1], "{file}/sub/f.csv"],
        r"-o/--output: cannot create the folder .*a_file is a file",
    ),
    (
        "output-is-the-trajectory",
        [*FORCES[:-1], "{traj}"],
        r"-o/--output: .*traj.csv is the input trajectory; writing it would destroy",
    ),
    (
        "output-is-the-trajectory-spelt-otherwise",
        [*FORCES[:-1], "{folder}/../traj.csv"],
        r"-o/--output: .*traj.csv is the input trajectory",
    ),
    (
        "output-is-the-platform",
        [*FORCES[:-1], "{platform}"],
        r"-o/--output: .*platform.json is the --platform file",
    ),
    (
        "plot-extension",
        [*FORCES, "--plot", "{out}/f.xyz"],
        r"--plot: .*f.xyz: '.xyz' is no image format matplotlib writes; use one of .*\.png",
    ),
    ("plot-no-extension", [*FORCES, "--plot", "{out}/f"], r"--plot: .*no extension"),
    ("plot-folder", [*FORCES, "--plot", "{folder}"], r"--plot: .*a_folder is a folder"),
    (
        "plot-under-a-file",
        [*FORCES, "--plot", "{file}/f.png"],
        r"--plot: cannot create the folder",
    ),
    ("plot-is-the-output", [*FORCES, "--plot", "{out}/f.csv"], r"--plot: .* is the -o/--output"),
    ("plot-is-the-trajectory", [*FORCES, "--plot", "{traj}"], r"--plot: .* the input trajectory"),
    # forces: the trajectory file
    ("csv-duplicate-column", ["forces", "{dup}", *FORCES[2:]], r"dup.csv: column\(s\) z appear"),
    ("csv-extra-cells", ["forces", "{wide}", *FORCES[2:]], r"wide.csv: row 3: 8 cells but the"),
    (
        "csv-partial-velocities",
        ["forces", "{half_rates}", *FORCES[2:]],
        r"half.csv: the velocities columns .*missing column\(s\) psi_dot, theta_dot, phi_dot",
    ),
    (
        "csv-partial-accelerations",
        ["forces", "{half_accels}", *FORCES[2:]],
        r"half_acc.csv: the accelerations columns .*missing column\(s\) y_ddot, z_ddot",
    ),
    (
        "csv-nan-rate",
        ["forces", "{nan_rate}", *FORCES[2:]],
        r"nan_rate.csv: row 2, column theta_dot: NaN",
    ),
    (
        "csv-word-acceleration",
        ["forces", "{word_accel}", *FORCES[2:]],
        r"word.csv: row 3, column z_ddot: not a number: 'fast'",
    ),
    # forces: the platform file
    (
        "platform-mass-true",
        [*FORCES[:3], "{mass_true}", *FORCES[4:]],
        r"mass_true.json: Platform.mass: .*true \(a boolean\) where a number is expected",
    ),
    (
        "platform-mass-string",
        [*FORCES[:3], "{mass_string}", *FORCES[4:]],
        r"mass_string.json: Platform.mass: .*\"15\" \(a string\)",
    ),
    (
        "platform-mass-null",
        [*FORCES[:3], "{mass_null}", *FORCES[4:]],
        r"mass_null.json: Platform.mass: .*null \(no value\)",
    ),
    (
        "platform-anchor-true",
        [*FORCES[:3], "{anchor_true}", *FORCES[4:]],
        r"anchor_true.json: Platform.base_anchors: .*true \(a boolean\)",
    ),
    (
        "legs-m1-true",
        [*FORCES[:3], "{legs_true}", *FORCES[4:]],
        r"legs_true.json: legs.m1: not a number: true \(a boolean\)",
    ),
    (
        "toml-mass-true",
        [*FORCES[:3], "{toml_true}", *FORCES[4:]],
        r"mass_true.toml: Platform.mass: .*true \(a boolean\)",
    ),
    # workspace
    ("x-nan", [*WORKSPACE, *PLANE[:1], "nan", "1", *PLANE[3:]], r"--x: must be finite"),
    ("x-reversed", [*WORKSPACE, "--x", "1", "-1", *PLANE[3:]], r"--x: MIN must be < MAX, got 1 -1"),
    ("x-empty", [*WORKSPACE, "--x", "1", "1", *PLANE[3:]], r"--x: MIN must be < MAX"),
    ("y-nan", [*WORKSPACE, *PLANE[:4], "0", "nan", *PLANE[6:]], r"--y: must be finite"),
    ("y-reversed", [*WORKSPACE, *PLANE[:4], "2", "1", *PLANE[6:]], r"--y: MIN must be < MAX"),
    ("z-nan", [*WORKSPACE, *PLANE[:7], "nan", *PLANE[8:]], r"--z: must be finite, got nan"),
    ("n-0", [*WORKSPACE, *PLANE[:-1], "0"], r"--n: must be >= 2 \(points per axis of a map\)"),
    ("n-negative", [*WORKSPACE, *PLANE[:-1], "-4"], r"--n: must be >= 2"),
    ("n-1", [*WORKSPACE, *PLANE[:-1], "1"], r"--n: must be >= 2"),
    ("tilt-nan", [*WORKSPACE, *TILT[:5], "nan", *TILT[6:]], r"--tilt: must be a finite number"),
    ("tilt-negative", [*WORKSPACE, *TILT[:5], "-10", *TILT[6:]], r"--tilt: must be a finite"),
    ("position-nan", [*WORKSPACE, *TILT[:2], "nan", *TILT[3:]], r"--position: must be finite"),
    (
        "orientation-nan",
        [*WORKSPACE, *PLANE, "--orientation", "nan", "0", "0"],
        r"--orientation: must be finite",
    ),
    (
        "tilt-radians-beyond-pi",
        [*WORKSPACE, *TILT[:5], "30", "--n", "3"],
        r"--tilt: 30 rad is more than a half turn \(pi\): were they degrees\? use --degrees",
    ),
    ("tilt-and-plane", [*WORKSPACE, *TILT, "--z", "2"], r"--tilt maps .*: --z do not apply"),
    ("tilt-no-position", [*WORKSPACE, "--tilt", "20"], r"--tilt needs --position"),
    ("position-no-tilt", [*WORKSPACE, *PLANE, *TILT[:4]], r"--position .*give --tilt MAX too"),
    ("workspace-output-folder", [*WORKSPACE[:-1], "{folder}", *PLANE], r"-o/--output: .*folder"),
    (
        "workspace-output-is-the-platform",
        [*WORKSPACE[:-1], "{platform}", *PLANE],
        r"-o/--output: .* is the --platform file",
    ),
    (
        "workspace-plot-extension",
        [*WORKSPACE, *PLANE, "--plot", "{out}/map.csv"],
        r"--plot: .*'.csv' is no image format",
    ),
    # optimise
    ("learning-rate-nan", [*OPTIMISE, "--learning-rate", "nan"], r"--learning-rate: must be a"),
    ("learning-rate-0", [*OPTIMISE, "--learning-rate", "0"], r"--learning-rate: must be .* > 0"),
    ("learning-rate-negative", [*OPTIMISE, "--learning-rate", "-0.1"], r"--learning-rate: must"),
    ("steps-negative", [*OPTIMISE, "--steps", "-1"], r"--steps: must be >= 1, got -1"),
    ("starts-0", [*OPTIMISE, "--starts", "0"], r"--starts: must be >= 1"),
    ("samples-0", [*OPTIMISE, "--samples", "0"], r"--samples: must be >= 1"),
    ("check-samples-0", [*OPTIMISE, "--check-samples", "0"], r"--check-samples: must be >= 1"),
    ("force-weight-nan", [*OPTIMISE, "--force-weight", "nan"], r"--force-weight: must be a"),
    ("min-spacing-negative", [*OPTIMISE, "--min-spacing", "-0.1"], r"--min-spacing: .*>= 0"),
    ("stroke-margin-inf", [*OPTIMISE, "--stroke-margin", "inf"], r"--stroke-margin: must be"),
    ("height-tolerance-nan", [*OPTIMISE, "--height-tolerance", "nan"], r"--height-tolerance"),
    ("base-radius-nan", [*OPTIMISE, "--base-radius", "nan", "1"], r"--base-radius: must be"),
    ("optimise-gravity-inf", [*OPTIMISE, "--gravity", "inf"], r"--gravity: must be finite"),
    (
        "optimise-wrench-nan",
        [*OPTIMISE, "--wrench", "0", "0", "0", "0", "nan", "0"],
        r"--wrench: must be finite",
    ),
    ("out-is-a-file", [*OPTIMISE[:2], "{file}", "--no-plot"], r"--out: .*a_file is a file"),
    (
        "out-under-a-file",
        [*OPTIMISE[:2], "{file}/sub", "--no-plot"],
        r"--out: cannot create the folder",
    ),
    ("out-plot-is-a-folder", [*OPT_PLOT[:2], "{busy}"], r"--out \(its optimise.png\): .*folder"),
    (
        "out-holds-the-platform",
        [
            "optimise",
            "--out",
            "{folder}",
            "--no-plot",
            "--platform",
            "{folder}/optimised_platform.json",
        ],
        r"--out \(its optimised_platform.json\): .* is the --platform file",
    ),
    # paper
    ("paper-out-is-a-file", ["paper", "--out", "{file}"], r"--out: .*a_file is a file"),
    # units and scale: the data judged together (issue 43)
    (
        "platform-in-mm",
        [*FORCES[:3], "{mm_paper}", *FORCES[4:]],
        r"mm_paper.json: base_anchors reach .* is the file in mm\? .*\"units\": \"mm\"",
    ),
    (
        "desk-platform-in-mm",
        [*FORCES[:3], "{mm_desk}", *FORCES[4:]],
        r"mm_desk.json: a mass of 0.3 kg spread over a plate of radius 23.99 m .*lighter than paper",
    ),
    (
        "log-in-mm",
        ["forces", "{traj_mm}", *FORCES[2:]],
        r"traj_mm.csv: its positions reach 2502 m, .*is the log in mm\? give --units mm",
    ),
    (
        "clamp-log-in-mm",
        ["clamp", "{traj_mm}", "--platform", "{platform}", "-o", "{out}/c.csv"],
        r"traj_mm.csv: its positions reach .*is the log in mm\? give --units mm",
    ),
    (
        "optimise-log-in-mm",
        [*OPTIMISE, "--trajectory", "{traj_mm}"],
        r"traj_mm.csv: its positions reach 2502 m, .*give --units mm",
    ),
    (
        "optimise-stroke-margin-in-mm",
        [*OPTIMISE, "--stroke-margin", "100"],
        r"--stroke-margin: 100 m leaves no reading of the least stroke \(4.5 m\) within both "
        r"margins: was it typed in mm\?",
    ),
    (
        "optimise-min-spacing-in-mm",
        [*OPTIMISE, "--min-spacing", "500"],
        r"--min-spacing: 500 m is more than any two base anchors can be apart within their "
        r"bounds \(radius <= 2.5 m, .*was it typed in mm\?",
    ),
    (
        "optimise-height-tolerance-in-mm",
        [*OPTIMISE, "--height-tolerance", "50"],
        r"--height-tolerance: 50 m is more than the machine's size \(8 m\): was it typed in mm",
    ),
    (
        "optimise-radius-in-mm",
        [*OPTIMISE, "--base-radius", "1500", "2500"],
        r"--base-radius: the bounds reach 2500 m, .*are they in mm\?",
    ),
    (
        "calibrate-measurements-in-mm",
        ["calibrate", "{mm_measured}", "--platform", "{platform}", "-o", "{out}/cal.json"],
        r"mm_measured.csv: measured_poses: the positions reach 2500 m, .*are they in mm\?",
    ),
    (
        "calibrate-readings-alone-in-mm",
        ["calibrate", "{mm_readings}", "--platform", "{platform}", "-o", "{out}/cal.json"],
        r"mm_readings.csv: leg_readings: the readings reach 2600 m, .*are they in mm\?",
    ),
    (
        "calibrate-instrument-guess-in-degrees",
        ["calibrate", "{mm_measured}", "--platform", "{platform}", "-o", "{out}/cal.json"]
        + ["--instrument", "--instrument-guess", "0", "0", "0", "0", "0", "90"],
        r"--instrument-guess rotation: 90 rad is more than a half turn \(pi\): were they "
        r"degrees\? use --degrees",
    ),
    (
        "tolerance-anchor-tol-in-micrometres",
        ["tolerance", "--platform", "{platform}", "-o", "{out}/t.csv", "--anchor-tol", "50"]
        + ["--leg-tol", "1e-6", *PLANE],
        r"--anchor-tol: 50 m is more than 0.05 of the machine's size .*typed in µm or mm\?",
    ),
    (
        "tolerance-leg-tol-in-micrometres",
        ["tolerance", "--platform", "{platform}", "-o", "{out}/t.csv", "--anchor-tol", "1e-4"]
        + ["--leg-tol", "5", *PLANE],
        r"--leg-tol: 5 m is more than 0.05 of the stroke",
    ),
    (
        "datasheet-home-tilt-in-degrees",
        ["datasheet", "--platform", "{platform}", "--home", "0", "0", "2.5", "0", "20", "0"],
        r"--home theta: 20 rad is more than a half turn \(pi\): were they degrees\? the option "
        r"takes radians",
    ),
    (
        "datasheet-pivot-in-mm",
        ["datasheet", "--platform", "{platform}", "--pivot", "0", "0", "1000"],
        r"--pivot: its coordinates reach 1000 m, 125 times the platform's size",
    ),
    (
        "export-pose-in-mm",
        ["export", "--platform", "{platform}", "--mjcf", "{out}/m.xml"]
        + ["--pose", "0", "0", "2500", "0", "0", "0"],
        r"--pose: the position's coordinates reach 2500 m, .*are they in mm\?",
    ),
    (
        "plan-rotation-in-degrees",
        ["plan-calibration", "--platform", "{platform}", "-o", "{out}/p.csv", "--rotation", "20"],
        r"--rotation: 20 rad is more than a half turn \(pi\): were they degrees\?",
    ),
    # orders
    (
        "quaternion-scalar-last",
        ["forces", "{ros}", *FORCES[2:]],
        r"ros.csv: column qw behaves like a vector part .*--quaternion-order xyzw",
    ),
    # sizes budgeted before work
    (
        "dense-absurd",
        [*FORCES, "--dense", "100000000"],
        r"--dense 100000000: 300,000,000 singularity-check samples, more than this command's "
        r"limit of 50,000,000",
    ),
    (
        "workspace-n-absurd",
        [*WORKSPACE, *PLANE[:-1], "100000"],
        r"--n 100000: 10,000,000,000 grid points, more than this command's limit of 4,000,000",
    ),
    (
        "tolerance-n-absurd",
        ["tolerance", "--platform", "{platform}", "-o", "{out}/t.csv", "--anchor-tol", "1e-4"]
        + ["--leg-tol", "1e-6", *PLANE[:-1], "1000"],
        r"--n 1000: 1,000,000 grid points, more than this command's limit of 250,000",
    ),
    ("steps-absurd", [*OPTIMISE, "--steps", str(10**25)], r"--steps 10{25}: .*limit of 100,000"),
    ("starts-absurd", [*OPTIMISE, "--starts", "100000"], r"--starts 100000: .*limit of 64"),
    ("samples-absurd", [*OPTIMISE, "--samples", "10000000"], r"--samples 10000000: .*of 1,000"),
    (
        "candidates-absurd",
        ["plan-calibration", "--platform", "{platform}", "-o", "{out}/p.csv"]
        + ["--candidates", "100000000"],
        r"--candidates 100000000: 100,000,000 candidates, more than .*limit of 1,000,000",
    ),
    (
        "plan-n-fewer-than-the-parameters",
        ["plan-calibration", "--platform", "{platform}", "-o", "{out}/p.csv", "--n", "2"],
        r"--n: 2 poses give 12 equations \(6 each\) for the 42 parameters identified: at least 7",
    ),
    (
        "plan-n-beyond-candidates",
        ["plan-calibration", "--platform", "{platform}", "-o", "{out}/p.csv", "--n", "50"]
        + ["--candidates", "40"],
        r"--n: 50 poses chosen among --candidates 40",
    ),
    # outputs tried before any work
    (
        "output-in-sys",
        [*FORCES[:-1], "/sys/f.csv"],
        r"-o/--output: cannot write in the folder /sys",
    ),
]


def _fill(argv, inputs, out):
    names = {k: str(v) for k, v in inputs.items()} | {"out": str(out)}
    return [a.format(**names) for a in argv]


def _snapshot(inputs):
    root = inputs["traj"].parent
    return {p: p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.mark.parametrize(
    ("argv", "message"), [c[1:] for c in CATALOGUE], ids=[c[0] for c in CATALOGUE]
)
def test_catalogue_exits_2_naming_it(inputs, compiles, tmp_path, capsys, argv, message):
    import re

    if "{folder}/optimised_platform.json" in argv:  # the platform an earlier run wrote
        shutil.copy(inputs["platform"], inputs["folder"] / "optimised_platform.json")
    before = _snapshot(inputs)
    out = tmp_path / "out"
    start = time.perf_counter()
    code = cli.main(_fill(argv, inputs, out))
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err
    assert code == 2, err
    assert re.search(message, err), err
    assert err.startswith("gsp-jax: error: ") and err.count("\n") == 1, err
    assert not out.exists()  # nothing written, not even a folder
    assert _snapshot(inputs) == before  # no input changed, none added
    assert not compiles, "validation compiled a JAX program"
    assert elapsed < 5.0  # milliseconds in fact; generous for a busy machine


def test_catalogue_size():
    assert len(CATALOGUE) == len({c[0] for c in CATALOGUE}) >= 60


def test_existing_output_kept_when_refused(inputs, tmp_path, capsys):
    out = tmp_path / "f.csv"
    out.write_text("an earlier result\n")
    argv = _fill([*FORCES[:-1], str(out), "--dense", "0"], inputs, tmp_path)
    assert cli.main(argv) == 2
    assert out.read_text() == "an earlier result\n"


def test_orientation_radians_suspected(inputs, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(gsp_jax, "workspace_map", _interrupt)  # stop before the work
    argv = _fill([*WORKSPACE, *PLANE, "--orientation", "0", "20", "0"], inputs, tmp_path)
    assert cli.main(argv) == 130
    err = capsys.readouterr().err
    assert "warning: --orientation THETA 20 rad (1146 deg) is beyond any real tilt" in err
    assert cli.main([*argv, "--degrees"]) == 130
    assert "warning" not in capsys.readouterr().err


def test_unwritable_folder(inputs, tmp_path, capsys):
    """/sys refuses new files even to root, whose permission bits (os.access) say yes: the
    folder is tried before any work, and the message names the user's path."""
    argv = _fill(FORCES, inputs, tmp_path)
    argv[argv.index("-o") + 1] = "/sys/f.csv"
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "-o/--output: cannot write in the folder /sys (Permission denied)" in err
    assert ".tmp" not in err and "Traceback" not in err


def test_plot_format_matplotlib_cannot_render(inputs, tmp_path, capsys, monkeypatch):
    """A listed format whose writer fails here (.pgf without LaTeX) is refused up front."""
    from matplotlib.figure import Figure

    def no_latex(self, *args, **kwargs):
        raise RuntimeError("'xelatex' not found")

    monkeypatch.setattr(Figure, "savefig", no_latex)
    argv = _fill([*FORCES, "--plot", "{out}/f.pgf"], inputs, tmp_path / "out")
    assert cli.main(argv) == 2
    assert "--plot: " in (err := capsys.readouterr().err) and "cannot write .pgf here" in err


# Ctrl-C and SIGTERM: exit 130 and 143, one line, no partial file, no temporary file.


def _interrupt(*args, **kwargs):
    raise KeyboardInterrupt


@pytest.fixture(autouse=True)
def _main_thread():
    """A SIGTERM handler can only be installed from the main thread: elsewhere the signal
    these tests send would end the test run."""
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals need the main thread")


def _sigterm(*args, **kwargs):
    os.kill(os.getpid(), signal.SIGTERM)  # the handler of main raises at the next bytecode
    time.sleep(5)
    raise AssertionError("SIGTERM was not handled")


@pytest.mark.parametrize(
    ("raiser", "code", "line"),
    [(_interrupt, 130, "gsp-jax: interrupted\n"), (_sigterm, 143, "gsp-jax: terminated\n")],
    ids=["ctrl-c", "sigterm"],
)
def test_interrupted_workspace(inputs, tmp_path, capsys, monkeypatch, raiser, code, line):
    monkeypatch.setattr(gsp_jax, "workspace_map", raiser)
    handler = signal.getsignal(signal.SIGTERM)
    argv = _fill([*WORKSPACE, *PLANE, "--plot", "{out}/w.png"], inputs, tmp_path)
    assert cli.main(argv) == code
    assert capsys.readouterr().err == line
    assert os.listdir(tmp_path) == []
    assert signal.getsignal(signal.SIGTERM) == handler  # main put the old handler back


class _Boom:
    """A force value whose conversion interrupts the write part-way."""

    def __init__(self, exc):
        self.exc = exc

    def __float__(self):
        if self.exc is KeyboardInterrupt:
            raise KeyboardInterrupt
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
        raise AssertionError("SIGTERM was not handled")


@pytest.mark.parametrize(
    ("exc", "code"), [(KeyboardInterrupt, 130), (None, 143)], ids=["ctrl-c", "sigterm"]
)
def test_interrupted_write_leaves_the_old_file(inputs, tmp_path, capsys, monkeypatch, exc, code):
    n = 3
    forces = np.ones((n, 6), dtype=object)
    forces[-1, 0] = _Boom(exc)  # the first rows are written, then the write is interrupted
    analysis = SimpleNamespace(
        forces=forces,
        condition_number=np.ones(n),
        near_singular=np.zeros(n, bool),
        within_stroke=np.ones(n, bool),
        **build_fields((n,)),
    )
    fake = SimpleNamespace(analysis=analysis, check=None, warnings=[])
    monkeypatch.setattr(gsp_jax, "trajectory_forces", lambda *a, **k: fake)
    out = tmp_path / "f.csv"
    out.write_text("an earlier result\n")
    assert cli.main(_fill(FORCES, inputs, tmp_path)) == code
    assert capsys.readouterr().err.endswith(("interrupted\n", "terminated\n"))
    assert out.read_text() == "an earlier result\n"
    assert os.listdir(tmp_path) == ["f.csv"]  # no temporary file left beside it


def test_interrupted_plot_leaves_the_old_image(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    path = tmp_path / "plot.png"
    path.write_bytes(b"an earlier plot")

    def half_written(self, f, **kwargs):
        f.write(b"\x89PNG half")
        raise KeyboardInterrupt

    fig = Figure()
    monkeypatch.setattr(Figure, "savefig", half_written)
    with pytest.raises(KeyboardInterrupt):
        gsp_jax.plotting.save(fig, path)
    assert path.read_bytes() == b"an earlier plot"
    assert os.listdir(tmp_path) == ["plot.png"]


def test_plot_save_replaces_atomically_in_its_format(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    fig.subplots().plot([0, 1])
    path = tmp_path / "sub" / "plot.svg"
    assert gsp_jax.plotting.save(fig, path) == path
    assert b"<svg" in path.read_bytes()[:400]
    assert gsp_jax.plotting.save(fig, path.with_suffix(".png")).read_bytes()[:4] == b"\x89PNG"
    assert sorted(os.listdir(path.parent)) == ["plot.png", "plot.svg"]


# forces --smooth and the rate columns reach trajectory_forces (cheap: the shapes of the 26-row
# trajectory of test_cli_user, so the programs compiled there are reused).


@pytest.fixture
def log(tmp_path):
    platform = tmp_path / "platform.json"
    platform.write_text(_platform_file())
    t = np.linspace(0.0, 5.0, 26)
    poses, rates, accels = (np.asarray(a) for a in gsp_jax.sample_spline(gsp_jax.paper_track(), t))
    return tmp_path, platform, t, poses, rates, accels


def _write_log(path, t, columns):
    header = ["t", *[n for names, _ in columns for n in names]]
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        for i, ti in enumerate(t):
            writer.writerow([repr(float(ti)), *[repr(float(v)) for _, a in columns for v in a[i]]])


def _forces(path):
    with path.open() as f:
        rows = list(csv.reader(f))
    return np.array(rows[1:], float)[:, 1:7]


def test_smooth_reaches_the_library(log, capsys):
    tmp, platform, t, poses, *_ = log
    traj = tmp / "traj.csv"
    _write_log(traj, t, [(HEADER.split(",")[1:], poses)])
    out = tmp / "out.csv"
    argv = ["forces", str(traj), "--platform", str(platform), "-o", str(out), "--smooth", "1.5"]
    assert cli.main(argv) == 0, capsys.readouterr().err
    from gsp_jax import rates_from_samples

    rho, rho_dot, rho_ddot = rates_from_samples(t, poses, cutoff_hz=1.5)
    ref = gsp_jax.force_analysis(gsp_jax.paper_platform(), rho, rho_dot, rho_ddot)
    np.testing.assert_allclose(_forces(out), ref.forces, rtol=1e-9)
    # 2.5 Hz is the Nyquist frequency of rows 0.2 s apart: refused naming the option.
    assert cli.main([*argv[:-1], "2.5"]) == 2
    err = capsys.readouterr().err
    assert "--smooth 2.5 on" in err and "Nyquist" in err and "Traceback" not in err


def test_rate_columns_used_as_given(log, capsys):
    tmp, platform, t, poses, rates, accels = log
    deg = np.array([1.0, 1.0, 1.0, *[180 / np.pi] * 3])  # m and degrees in the file
    names = HEADER.split(",")[1:]
    columns = [(names, poses * deg), (RATES.split(","), rates * deg)]
    traj = tmp / "rates.csv"
    _write_log(traj, t, [*columns, (ACCELS.split(","), 2 * accels * deg)])
    out = tmp / "out.csv"
    argv = ["forces", str(traj), "--platform", str(platform), "-o", str(out), "--degrees"]
    assert cli.main(argv) == 0, capsys.readouterr().err
    ref = gsp_jax.force_analysis(gsp_jax.paper_platform(), poses, rates, 2 * accels)
    np.testing.assert_allclose(_forces(out), ref.forces, rtol=1e-8)


def test_forces_of_a_log_in_mm_with_units_mm(tmp_path, capsys):
    """``--units mm``: the log's positions and their rates in mm give the metre log's forces."""
    t = np.linspace(0.0, 1.0, 11)
    poses = np.column_stack([0.1 * t, 0 * t, 2.5 + 0.05 * t**2, 0 * t, 0.2 * t, 0 * t])
    rates = np.column_stack([0.1 + 0 * t, 0 * t, 0.1 * t, 0 * t, 0.2 + 0 * t, 0 * t])
    platform = tmp_path / "paper.json"
    gsp_jax.write_platform_json(platform, gsp_jax.paper_platform())
    outputs = []
    for unit, scale in (("m", 1.0), ("mm", 1e3)):
        lengths = np.r_[np.full(3, scale), np.ones(3)]
        traj = tmp_path / f"log_{unit}.csv"
        _write_log(
            traj, t, [(HEADER.split(",")[1:], poses * lengths), (RATES.split(","), rates * lengths)]
        )
        outputs.append(tmp_path / f"f_{unit}.csv")
        argv = ["forces", str(traj), "--platform", str(platform), "-o", str(outputs[-1])]
        assert cli.main([*argv, "--units", unit]) == 0, capsys.readouterr().err
    np.testing.assert_allclose(_forces(outputs[1]), _forces(outputs[0]), rtol=1e-12)


#: The catalogue's cases of issue 43 run again as real processes: the exit status and the one
#: error line as a user sees them.
AS_PROCESSES = (
    "platform-in-mm",
    "desk-platform-in-mm",
    "log-in-mm",
    "calibrate-measurements-in-mm",
    "tolerance-anchor-tol-in-micrometres",
    "optimise-log-in-mm",
    "optimise-min-spacing-in-mm",
    "plan-rotation-in-degrees",
    "quaternion-scalar-last",
    "dense-absurd",
    "workspace-n-absurd",
    "steps-absurd",
    "output-in-sys",
)


def test_catalogue_cases_as_real_processes(inputs, tmp_path):
    import re
    import subprocess
    import sys

    cases = {c[0]: c[1:] for c in CATALOGUE}
    runs = {}
    for name in AS_PROCESSES:
        argv, _ = cases[name]
        command = [sys.executable, "-m", "gsp_jax.cli", *_fill(argv, inputs, tmp_path / name)]
        runs[name] = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    for name, run in runs.items():
        out, err = (s.decode() for s in run.communicate(timeout=300))
        assert run.returncode == 2, (name, err)
        assert re.search(cases[name][1], err), (name, err)
        assert err.startswith("gsp-jax: error: ") and "Traceback" not in err, (name, err)
        assert not (tmp_path / name).exists(), name


def test_pose_options_in_degrees_are_warned_of(capsys):
    """A pose option's ψ beyond a full turn or θ beyond any real tilt (degrees typed for
    radians) is warned of, naming the option, and the command goes on."""
    from gsp_jax.cli._inputs import check_pose_options

    args = SimpleNamespace(home=[0, 0, 2.5, 90, 0, 0], pose=[[0, 0, 2.5, 0, 1.7, 0]])
    check_pose_options(args, gsp_jax.paper_platform(), "home", "pose")
    err = capsys.readouterr().err
    assert "--home psi 90 rad (5157 deg) is more than a full turn: were they degrees?" in err
    assert "--pose theta 1.7 rad (97 deg) is beyond any real tilt" in err
    quiet = SimpleNamespace(home=[0, 0, 2.5, 3.0, 0.3, -3.0], pose=None)
    check_pose_options(quiet, gsp_jax.paper_platform(), "home", "pose")
    assert capsys.readouterr().err == ""
