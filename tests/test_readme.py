"""The README's examples run as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _run_first_python_block(heading: str) -> dict:
    section = README.read_text().split(heading, 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    return namespace


def test_readme_example_runs():
    namespace = _run_first_python_block("## Example")
    assert namespace["Q"].shape == (6,)
    assert namespace["result"].forces.shape == (10_000, 6)
    assert bool(namespace["fk"].converged)


def test_readme_design_example_runs():
    result = _run_first_python_block("## Design optimisation")["result"]
    assert result.final.worst_condition < 10 < 1e8 < result.initial.worst_condition[0]
    assert result.history.objective.shape == (300, 4)
