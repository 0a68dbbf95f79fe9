"""The README's and the documentation's examples run as written, and the API reference lists
every public name."""

import importlib.util
import re
from pathlib import Path

import gsp_jax

ROOT = Path(__file__).resolve().parents[1]


def _run_first_python_block(path: Path, heading: str | None = None) -> dict:
    text = path.read_text()
    section = text if heading is None else text.split(heading, 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, str(path), "exec"), namespace)
    return namespace


def test_readme_example_runs():
    namespace = _run_first_python_block(ROOT / "README.md", "## Example")
    assert namespace["Q"].shape == (6,)
    assert namespace["result"].forces.shape == (10_000, 6)
    assert namespace["result"].ok.shape == (10_000,)
    assert bool(namespace["fk"].converged)


def test_getting_started_example_runs():
    namespace = _run_first_python_block(ROOT / "docs" / "getting-started.md", "## In Python")
    assert namespace["Q"].shape == (6,)
    assert namespace["result"].forces.shape == (10_000, 6)
    assert namespace["grad"].shape == (6, 3)
    assert bool(namespace["fk"].converged)


def test_design_example_runs():
    result = _run_first_python_block(ROOT / "docs" / "design.md")["result"]
    assert result.final.worst_condition < 10 < 1e8 < result.initial.worst_condition[0]
    assert result.history.objective.shape == (300, 4)


def test_every_public_name_has_an_api_entry():
    init = (ROOT / "src" / "gsp_jax" / "__init__.py").read_text()
    public = set(re.findall(r"import (\w+) as \1", init))
    assert public <= set(dir(gsp_jax))
    pages = "".join(p.read_text() for p in (ROOT / "docs" / "api").glob("*.md"))
    documented = set(re.findall(r"^::: gsp_jax\.(\w+)$", pages, re.M))
    assert public - documented == set(), "add these to a page in docs/api/"
    assert documented - public - {"plotting"} == set(), "documented but not public"


def test_cli_reference_renders_every_command():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    page = (ROOT / "docs" / "cli-reference.md").read_text()
    rendered = hooks.on_page_markdown(page, None, None, None)
    assert hooks.MARKER in page and hooks.MARKER not in rendered
    for command in ("paper", "forces", "workspace", "calibrate", "plan-calibration"):
        assert f"## gsp-jax {command}\n" in rendered
        assert f"usage: gsp-jax {command}" in rendered
    assert "(default: 9.80665)" in rendered


def test_mujoco_example_runs(tmp_path, monkeypatch):
    """The MuJoCo page's script: the library's forces drive the exported model along a logged
    trajectory open loop within 1e-4 m over 0.5 s (seen: 5.5e-6 m) and plot the error."""
    monkeypatch.chdir(tmp_path)
    namespace = _run_first_python_block(ROOT / "docs" / "mujoco.md")
    assert max(namespace["error"]) < 1e-4
    assert (tmp_path / "tracking.png").stat().st_size > 5_000
