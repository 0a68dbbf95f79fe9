"""What a user analysing several logs of different lengths waits for: eager ``force_analysis``
on each, compilation included, with batches of nearby sizes sharing one compiled program
(``gsp_jax.internal.bucket_size``) against one program per size (the sharing off), in one
process, each side from empty caches.

    python benchmarks/nearby_sizes.py [--out benchmarks]

The logs: a desktop hexapod (radii 0.15 / 0.10 m, legs about 0.2 m) moving slowly, sampled at
500 Hz for 0.9-2.4 s, poses rounded to 0.1 mm and 1 mrad as a CSV holds them. Checks that the
two sides give the same forces and flags. Writes ``results_nearby_sizes.md``.
"""

import argparse
import os
import platform as host
import time
from pathlib import Path

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)
import gsp_jax  # noqa: E402
from gsp_jax import internal  # noqa: E402

#: Rows of the logs: 0.9-2.4 s at 500 Hz.
LENGTHS = (450, 500, 640, 700, 960, 1000, 1001, 1200)


def desktop():
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.2, 0.8)
    return platform.replace(mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25)


def log(n, rate=500.0):
    """A slow circle with a sway, sampled at ``rate`` Hz; poses and their rates rounded."""
    t = np.arange(n) / rate
    w = 2 * np.pi * 0.5
    rho = np.stack(
        [
            0.01 * np.cos(w * t),
            0.01 * np.sin(w * t),
            0.19 + 0.005 * np.sin(2 * w * t),
            0.0 * t,
            0.05 * np.sin(w * t),
            0.0 * t,
        ],
        axis=1,
    )
    rho_dot = np.gradient(rho, t, axis=0)
    rho_ddot = np.gradient(rho_dot, t, axis=0)
    return tuple(np.round(x, 4) for x in (rho, rho_dot, rho_ddot))


def run_logs(platform, logs):
    """Each log's analysis and the seconds each took (compilation included)."""
    out, seconds = [], []
    for states in logs:
        start = time.perf_counter()
        analysis = jax.block_until_ready(gsp_jax.force_analysis(platform, *states))
        seconds.append(time.perf_counter() - start)
        out.append(analysis)
    return out, seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=os.path.dirname(__file__))
    args = parser.parse_args()
    platform = desktop()
    logs = [log(n) for n in LENGTHS]
    gsp_jax.force_analysis(platform, *log(3))  # import-time work and one-op programs
    sides = {}
    saved = internal.buckets.SHARED_SIZE_MAX_STATES
    for name, limit in (("one program per size", 0), ("nearby sizes share", saved)):
        jax.clear_caches()
        internal.buckets.SHARED_SIZE_MAX_STATES = limit
        try:
            sides[name] = run_logs(platform, logs)
        finally:
            internal.buckets.SHARED_SIZE_MAX_STATES = saved
    (base, base_s), (shared, shared_s) = sides.values()
    for a, b in zip(base, shared, strict=True):
        scale = np.abs(np.asarray(a.forces)).max()
        np.testing.assert_allclose(a.forces, b.forces, rtol=1e-12, atol=1e-12 * scale)
        np.testing.assert_array_equal(a.ok, b.ok)
    programs = sorted({internal.bucket_size(n) for n in LENGTHS})
    lines = [
        "# Logs of nearby lengths: one compiled program per size bucket",
        "",
        f"Machine: {host.processor() or host.machine()}, {os.cpu_count()} CPUs, "
        f"{jax.devices()[0].device_kind}; jax {jax.__version__}, float64.",
        "",
        f"Eager `force_analysis` of {len(LENGTHS)} logs of a desktop hexapod (500 Hz, rounded),"
        " one after another in one process, each side from empty caches; seconds per log,"
        " compilation included.",
        "",
        "| rows | one program per size | nearby sizes share (bucket) |",
        "|---:|---:|---:|",
    ]
    for n, a, b in zip(LENGTHS, base_s, shared_s, strict=True):
        lines.append(f"| {n:,} | {a:.2f} | {b:.2f} ({internal.bucket_size(n):,}) |")
    lines += [
        f"| all | {sum(base_s):.1f} | {sum(shared_s):.1f} |",
        "",
        f"Programs compiled: {len(LENGTHS)} against {len(programs)} (sizes {programs}); "
        f"ratio of totals {sum(base_s) / sum(shared_s):.2f}. Forces equal to 1e-12 of the "
        "largest, every flag the same.",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    Path(args.out, "results_nearby_sizes.md").write_text(text)


if __name__ == "__main__":
    main()
