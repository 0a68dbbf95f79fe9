"""The README's example runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs():
    text = README.read_text()
    example = text.split("## Example", 1)[1]
    code = re.search(r"```python\n(.*?)```", example, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert namespace["Q"].shape == (6,)
    assert namespace["result"].forces.shape == (10_000, 6)
    assert bool(namespace["fk"].converged)


def test_readme_design_example_runs():
    text = README.read_text()
    section = text.split("## Design optimisation", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    result = namespace["result"]
    assert result.final.worst_condition < 10 < 1e8 < result.initial.worst_condition[0]
    assert result.history.objective.shape == (300, 4)
