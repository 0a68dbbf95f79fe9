"""Latency and throughput of nearest_reachable, the clamp a motion rig's loop would call.

    python benchmarks/reach.py [--sizes 1 100 1000 10000] [--repeats 7] [--out benchmarks]

On the desktop servo platform of ``tests/rotary_machines.py`` and the paper's machine: random
commands about home, a third or more beyond reach. Per-call latency of the jitted call for one
pose (home given, as a loop computes it once: `home_pose` alone runs forward kinematics) and
the batched throughput; medians after compilation, compile time apart. Writes
``results_reach.md``. Not a test.
"""

import argparse
import platform as host
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import gsp_jax

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from rotary_machines import desktop_rotary  # noqa: E402


def main() -> int:
    jax.config.update("jax_enable_x64", True)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 100, 1000, 10000])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--out", default=str(Path(__file__).parent))
    args = parser.parse_args()
    lines = [
        "# nearest_reachable: latency and throughput",
        "",
        f"Machine: {host.machine()}, {jax.device_count()} JAX device(s); jax {jax.__version__}; "
        "float64. Run: `python benchmarks/reach.py`.",
        "",
        "| machine | poses per call | compile s | median s per call | poses/s | clamped |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, platform in [
        ("desktop servo", desktop_rotary()),
        ("paper", gsp_jax.paper_platform()),
    ]:
        home = gsp_jax.home_pose(platform)
        length = float(gsp_jax.characteristic_length(platform))
        rng = np.random.default_rng(0)
        half = np.array([length, length, length, 0.5, 0.5, 0.5]) * 0.6
        for n in args.sizes:
            poses = jnp.asarray(home + rng.uniform(-1, 1, (n, 6)) * half)
            start = time.perf_counter()
            result = gsp_jax.nearest_reachable(platform, poses, home=home)
            jax.block_until_ready(result.poses)
            compile_s = time.perf_counter() - start
            times = []
            for _ in range(args.repeats):
                start = time.perf_counter()
                jax.block_until_ready(gsp_jax.nearest_reachable(platform, poses, home=home).poses)
                times.append(time.perf_counter() - start)
            median = float(np.median(times))
            clamped = float(np.mean(np.asarray(result.status) == 1))
            print(f"{name}, N = {n}: {median * 1e3:.2f} ms per call, {n / median:,.0f} poses/s")
            lines.append(
                f"| {name} | {n:,} | {compile_s:.1f} | {median:.4g} | {n / median:,.0f} | "
                f"{clamped:.0%} |"
            )
    lines += [
        "",
        "Batches are padded to the bucket sizes of the batching layer; "
        "the checks run 33 + 32 times per pose.",
    ]
    out = Path(args.out) / "results_reach.md"
    out.write_text("\n".join(lines) + "\n")
    print(f"Results: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
