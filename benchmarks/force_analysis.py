"""``force_analysis`` (forces, condition numbers, flags) beside NumPy doing the same work.

    python benchmarks/force_analysis.py [--sizes 100000 1000000] [--out benchmarks]

The NumPy side is ``run.py``'s vectorised forces plus ``np.linalg.svd`` of each state's
homogenised twist Jacobian (LAPACK's batched SVD), its condition number and the near-singular
flag at the library's threshold: what ``force_analysis`` returns, computed the way a NumPy
user would. The library side is ``force_analysis`` under both evaluators (``vmap`` and
``entrywise``, which ``backend="auto"`` picks at these sizes), compiled once, timed in turns
with NumPy, compile time apart. Checks that both give NumPy's flags and condition numbers.
Writes ``results_force_analysis.md``.
"""

import argparse
import os
import platform as host
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)
from run import _numpy_parts, states, timed_together  # noqa: E402

import gsp_jax  # noqa: E402


def numpy_analysis(platform, threshold, rho, rho_dot, rho_ddot):
    """Forces, homogenised condition numbers and near-singular flags in stacked NumPy."""
    U, F1 = _numpy_parts(platform, rho, rho_dot, rho_ddot)
    forces = -np.linalg.solve(np.swapaxes(U, 1, 2), F1[..., None])[..., 0]
    # U's rows are (u_i, b_i × Rᵀu_i): the twist Jacobian's rows divided by 2 q_i.
    length = np.sqrt(np.mean(np.sum(np.asarray(platform.platform_anchors) ** 2, axis=-1)))
    scale = np.array([1.0, 1, 1, 1 / length, 1 / length, 1 / length])
    sigma = np.linalg.svd(U * scale, compute_uv=False)
    cond = sigma[:, 0] / sigma[:, -1]
    return forces, cond, ~(cond <= threshold)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", default=str(Path(__file__).parent))
    args = parser.parse_args()
    platform = gsp_jax.paper_platform()
    threshold = gsp_jax.NEAR_SINGULAR_CONDITION
    speed_rows, agree_rows, compile_rows = [], [], []
    for n in args.sizes:
        rho, rd, rdd = states(n, "float64")
        call = tuple(jnp.asarray(x) for x in (rho, rd, rdd))
        ref_forces, ref_cond, ref_flags = numpy_analysis(platform, threshold, rho, rd, rdd)
        candidates = {
            "numpy (solve + svd)": (
                lambda *a: numpy_analysis(platform, threshold, *a),
                (rho, rd, rdd),
            )
        }
        for backend in ("vmap", "entrywise"):
            fn = jax.jit(lambda *a, b=backend: gsp_jax.force_analysis(platform, *a, backend=b))
            start = time.perf_counter()
            compiled = fn.lower(*call).compile()
            compile_rows.append((n, backend, time.perf_counter() - start))
            out = compiled(*call)
            name = f"force_analysis, {backend}"
            candidates[name] = (compiled, call)
            forces, cond = np.asarray(out.forces), np.asarray(out.condition_number)
            agree = np.max(np.abs(forces - ref_forces)) / np.max(np.abs(ref_forces))
            cond_diff = np.max(np.abs(cond / ref_cond - 1))
            flags_differ = int(np.sum(np.asarray(out.near_singular) != ref_flags))
            agree_rows.append((n, name, agree, cond_diff, flags_differ))
            print(
                f"N={n:,} {name}: forces {agree:.1e}, cond {cond_diff:.1e}, "
                f"flags differing {flags_differ}",
                flush=True,
            )
        seconds = timed_together(candidates, args.repeats if n < 1e6 else 3)
        base = seconds["numpy (solve + svd)"]
        for name in candidates:
            rate = n / seconds[name]
            print(
                f"N={n:,} {name}: {rate:,.0f} states/s, × NumPy {base / seconds[name]:.2f}",
                flush=True,
            )
            speed_rows.append((n, name, rate, base / seconds[name], int(np.sum(ref_flags))))
    cpu = host.processor() or host.machine()
    lines = [
        "# force_analysis against NumPy doing the same work (float64)",
        "",
        f"Machine: {cpu}, {os.cpu_count()} cores, {host.system()} {host.release()}; python "
        f"{host.python_version()}, jax {jax.__version__}, numpy {np.__version__}.",
        "NumPy: vectorised forces plus np.linalg.svd of the homogenised Jacobian, condition "
        "number and flag. Median of repeats after compilation, timed in turns.",
        "",
        "| N | implementation | states/s | × NumPy | near-singular states |",
        "| ---: | --- | ---: | ---: | ---: |",
    ]
    for n, name, rate, ratio, flagged in speed_rows:
        lines.append(f"| {n:,} | {name} | {rate:,.0f} | {ratio:.2f} | {flagged:,} |")
    lines += [
        "",
        "Agreement with NumPy (max rel. diff of forces and condition numbers; flags that differ):",
        "",
        "| N | implementation | forces | cond | flags differing |",
        "| ---: | --- | ---: | ---: | ---: |",
    ]
    for n, name, agree, cond_diff, differ in agree_rows:
        lines.append(f"| {n:,} | {name} | {agree:.1e} | {cond_diff:.1e} | {differ} |")
    lines += ["", "Compile time:", ""] + [
        f"- N = {n:,}, {backend}: {s:.2f} s" for n, backend, s in compile_rows
    ]
    path = Path(args.out) / "results_force_analysis.md"
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    print(path)


if __name__ == "__main__":
    main()
