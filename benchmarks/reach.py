"""Latency and throughput of nearest_reachable, the clamp a motion rig's loop would call.

    python benchmarks/reach.py [--sizes 1 100 1000 10000] [--repeats 7] [--out benchmarks]

On the desktop servo platform of ``tests/rotary_machines.py`` and the paper's machine: random
commands about home, scaled per machine until about half are beyond reach. Per-call latency of
the jitted call for one pose (home given, as a loop computes it once: `home_pose` alone runs
forward kinematics) and the batched throughput, for the path's edge alone (``refine=0``) and
the nearest pose (the default ``refine``), side by side in one process; medians after
compilation, compile time apart; and how much nearer the slide along the edge came. Writes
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
from gsp_jax.internal import REFINE_STEPS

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
        "| machine | refine | poses per call | compile s | median s per call | poses/s | "
        "clamped | distance / path's |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, platform in [
        ("desktop servo", desktop_rotary()),
        ("paper", gsp_jax.paper_platform()),
    ]:
        home = gsp_jax.home_pose(platform)
        half = _half_range(platform, home)
        rng = np.random.default_rng(0)
        for n in args.sizes:
            poses = jnp.asarray(home + rng.uniform(-1, 1, (n, 6)) * half)
            for refine in (0, REFINE_STEPS):
                row = _timed(platform, poses, home, refine, args.repeats)
                print(f"{name}, refine {refine}, N = {n}: {row}")
                lines.append(f"| {name} | {refine} | {n:,} | {row} |")
    lines += [
        "",
        "Batches are padded to the bucket sizes of the batching layer; the checks run 33 + 32 "
        "times per pose for the path's edge, and three times more per step of the slide (with "
        "one forward-mode Jacobian of the checks' margins). Distance / path's: the median, "
        "over the clamped poses, of the result's distance from the command over the path "
        "edge's.",
    ]
    out = Path(args.out) / "results_reach.md"
    out.write_text("\n".join(lines) + "\n")
    print(f"Results: {out}")
    return 0


def _half_range(platform, home):
    """Offsets about home (a share of the characteristic length, and of 0.5 rad) doubled
    until about half of 256 random commands fail a check."""
    length = float(gsp_jax.characteristic_length(platform))
    half = np.array([length, length, length, 0.5, 0.5, 0.5]) * 0.05
    rng = np.random.default_rng(1)
    for _ in range(12):
        poses = home + rng.uniform(-1, 1, (256, 6)) * half
        if np.mean(np.asarray(gsp_jax.reachable(platform, poses).reachable)) < 0.5:
            return half
        half = 1.5 * half
    return half


def _timed(platform, poses, home, refine, repeats) -> str:
    n = poses.shape[0]
    start = time.perf_counter()
    result = gsp_jax.nearest_reachable(platform, poses, home=home, refine=refine)
    jax.block_until_ready(result.poses)
    compile_s = time.perf_counter() - start
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call = gsp_jax.nearest_reachable(platform, poses, home=home, refine=refine)
        jax.block_until_ready(call.poses)
        times.append(time.perf_counter() - start)
    median = float(np.median(times))
    clamped = np.asarray(result.status) == 1
    ratio = (
        np.median(np.asarray(result.distance)[clamped] / np.asarray(result.path_distance)[clamped])
        if clamped.any()
        else float("nan")
    )
    return (
        f"{compile_s:.1f} | {median:.4g} | {n / median:,.0f} | {np.mean(clamped):.0%} | {ratio:.3f}"
    )


if __name__ == "__main__":
    sys.exit(main())
