"""Peak memory and time of ``gsp-jax forces`` on long logs: is memory bounded and time linear
in the rows?

Writes a log of each size (the paper's machine, 500 Hz, printed in full precision, a slow motion
within the stroke), runs the command in a fresh process on it (default ``--dense 20``, with a
plot) twice: cold, with an empty compilation cache (a first run: tracing and compiling
included), then warm, with the cache the cold run filled; and reports each run's peak
resident memory (its own ``getrusage``) and wall time. Budgets: 1 GiB for 200,000 rows,
1.5 GiB for 1,000,000, cold and warm. Run from the repository root:
``python benchmarks/forces_memory.py [rows ...]``; results go to
``benchmarks/results_forces_memory.md``.
"""

import os
import platform as host
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import gsp_jax

RATE_HZ = 500.0


def write_log(path: Path, rows: int) -> None:
    t = np.arange(rows) / RATE_HZ
    rho = np.column_stack(
        [
            0.1 * np.sin(0.5 * t),
            0.1 * np.cos(0.3 * t),
            2.3 + 0.05 * np.sin(0.7 * t),
            0.2 + 0 * t,
            0.3 + 0.05 * np.sin(0.2 * t),
            -0.1 + 0 * t,
        ]
    )
    header = "t,x,y,z,psi,theta,phi"
    np.savetxt(path, np.column_stack([t, rho]), delimiter=",", header=header, comments="")


def run(folder: Path, rows: int, cache: Path) -> tuple[float, float]:
    """``(peak GiB, wall s)`` of one ``gsp-jax forces`` run in a child process, with the
    compilation cache ``cache``."""
    log = folder / f"log_{rows}.csv"
    if not log.exists():
        write_log(log, rows)
    argv = ["forces", "--platform", str(folder / "paper.json"), str(log)]
    argv += ["-o", str(folder / f"out_{rows}.csv"), "--plot", str(folder / f"plot_{rows}.png")]
    child = (
        "import resource, sys\n"
        "from gsp_jax import cli\n"
        "code = cli.main(sys.argv[1:])\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n"
        "sys.exit(code)\n"
    )
    start = time.perf_counter()
    environ = os.environ | {"GSP_JAX_CACHE_DIR": str(cache)}
    done = subprocess.run(
        [sys.executable, "-c", child, *argv], capture_output=True, text=True, env=environ
    )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"gsp-jax forces on {rows} rows failed:\n{done.stderr}")
    peak = int(done.stderr.strip().splitlines()[-1])  # KiB
    return peak / 2**20, wall


def main() -> None:
    sizes = sorted(int(x) for x in sys.argv[1:]) or [200_000, 1_000_000]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        gsp_jax.write_platform_json(folder / "paper.json", gsp_jax.paper_platform())
        results = []
        for rows in sizes:
            cache = folder / f"cache_{rows}"  # empty: the cold run fills it for the warm one
            for kind in ("cold", "warm"):
                results.append((rows, kind, *run(folder, rows, cache)))
    lines = [
        "# `gsp-jax forces` on long logs: peak memory and time",
        "",
        f"Machine: {host.machine()}, {host.processor() or 'CPU'}, Python "
        f"{host.python_version()}; `--dense 20`, with `--plot`; one fresh process per run, "
        "cold (an empty compilation cache) then warm (the cache the cold run filled). "
        "Budgets: 1 GiB for 200,000 rows, 1.5 GiB for 1,000,000.",
        "",
        "| rows | cache | dense states | peak memory [GiB] | wall [s] | wall per row [µs] |",
        "| ---: | --- | ---: | ---: | ---: | ---: |",
    ]
    for rows, kind, peak, wall in results:
        dense = 20 * (rows - 1) + 1
        per_row = 1e6 * wall / rows
        lines.append(f"| {rows:,} | {kind} | {dense:,} | {peak:.2f} | {wall:.1f} | {per_row:.0f} |")
    text = "\n".join(lines) + "\n"
    Path(__file__).with_name("results_forces_memory.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
