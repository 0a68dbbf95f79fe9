"""The notebooks run top to bottom without errors (their committed outputs are not compared)."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


def test_notebooks_found():
    expected = {
        "calibration.ipynb",
        "design_optimisation.ipynb",
        "jacobian_crosscheck.ipynb",
        "legs_friction_drives.ipynb",
        "paper_example.ipynb",
        "rotary_servo_platform.ipynb",
        "trajectory_sweep.ipynb",
    }
    assert {p.name for p in NOTEBOOKS} >= expected


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # jupyter_client's own, at start-up
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_executes(path, tmp_path, monkeypatch):
    monkeypatch.setenv("GSP_JAX_SMALL", "1")  # the sweep and design notebooks shrink their runs
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    ).execute()
    errors = [o for c in notebook.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert errors == []
    assert any(
        "image/png" in o.get("data", {}) for c in notebook.cells for o in c.get("outputs", [])
    )


#: What makes a notebook's stored outputs differ run to run, or reach past the public API.
UNREPRODUCIBLE = ("perf_counter", "time.time(", "datetime.now", "np.random.rand", "np.random.seed")
PRIVATE = ("gsp_jax._", "from gsp_jax import _")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_uses_the_public_api_and_no_clock(path):
    notebook = nbformat.read(path, as_version=4)
    code = "\n".join(c.source for c in notebook.cells if c.cell_type == "code")
    assert [p for p in PRIVATE if p in code] == []
    assert [u for u in UNREPRODUCIBLE if u in code] == []
    stored = [o for c in notebook.cells for o in c.get("outputs", [])]
    assert all(o.output_type != "error" for o in stored)
