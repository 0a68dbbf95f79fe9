"""``check_jacobian``'s platform form beside the sample-by-sample check it replaces.

    python benchmarks/jacobian_check.py [--poses 1000] [--repeats 3] [--out benchmarks]

The hand Jacobian is the classic world-frame inverse Jacobian, rows (u_i, (R b_i) × u_i),
written twice: in jnp (traceable, so checked in one vmapped call) and in NumPy (called pose by
pose). Each is checked with ``convention="auto"`` (every convention and every slip tried) and,
as the baseline, with the explicit-reference form looping a jitted ``reference_jacobian`` over
the poses in Python as the checker used to. The first call of each is timed apart (it
compiles); the rest are the median of the repeats. Writes ``results_jacobian_check.md``.
"""

import argparse
import os
import platform as host
import statistics
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)
import gsp_jax  # noqa: E402


def _zxz(psi, theta, phi):
    def rz(a):
        return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

    c, s = np.cos(theta), np.sin(theta)
    return rz(psi) @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ rz(phi)


def classic_numpy(platform, rho):
    """NumPy only, as a NumPy user writes it (a JAX call per pose would cost milliseconds)."""
    rho = np.asarray(rho)
    R = _zxz(*rho[3:])
    b = np.asarray(platform.platform_anchors)
    legs = rho[:3] + b @ R.T - np.asarray(platform.base_anchors)
    u = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    return np.concatenate([u, np.cross(b @ R.T, u)], axis=1)


def classic_jnp(platform, rho):
    R = gsp_jax.rotation_matrix(rho[3:])
    legs = rho[:3] + platform.platform_anchors @ R.T - platform.base_anchors
    u = legs / jnp.linalg.norm(legs, axis=1, keepdims=True)
    return jnp.concatenate([u, jnp.cross(platform.platform_anchors @ R.T, u)], axis=1)


def timed(call, repeats):
    start = time.perf_counter()
    report = call()
    first = time.perf_counter() - start
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        runs.append(time.perf_counter() - start)
    return report, first, statistics.median(runs)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(Path(__file__).parent))
    args = parser.parse_args()
    platform = jax.device_get(gsp_jax.paper_platform())
    center = jnp.asarray(gsp_jax.paper_poses()[0])
    poses = np.asarray(gsp_jax.sample_poses(jax.random.key(0), args.poses, center))
    reference = jax.jit(lambda r: gsp_jax.reference_jacobian(platform, r, "world"))

    def hand_numpy(r):
        return classic_numpy(platform, r)

    def hand_jnp(r):
        return classic_jnp(platform, r)

    cases = {
        "explicit reference, NumPy hand, looped (baseline)": lambda: gsp_jax.check_jacobian(
            hand_numpy, reference, poses
        ),
        "platform form, NumPy hand (looped), auto": lambda: gsp_jax.check_jacobian(
            hand_numpy, platform, poses
        ),
        "platform form, jnp hand (vmapped), auto": lambda: gsp_jax.check_jacobian(
            hand_jnp, platform, poses
        ),
    }
    rows = []
    for name, call in cases.items():
        report, first, steady = timed(call, args.repeats)
        assert report.passed, (name, report.diagnosis)
        rows.append(f"| {name} | {first:.2f} | {steady:.3f} | {report.evaluation} |")
        print(rows[-1], flush=True)
    machine = f"{host.machine()}, {os.cpu_count()} CPUs, {host.system()}"
    text = "\n".join(
        [
            "# check_jacobian over poses",
            "",
            f"{args.poses} poses, float64, JAX {jax.__version__}, {machine}, "
            f"median of {args.repeats} after a first call (which compiles).",
            "",
            "| check | first call [s] | later calls [s] | hand evaluated |",
            "| --- | ---: | ---: | --- |",
            *rows,
            "",
        ]
    )
    out = Path(args.out) / "results_jacobian_check.md"
    out.write_text(text)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
