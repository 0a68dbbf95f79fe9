"""Throughput of the rotary (servo crank and rod) torque solve beside vectorised NumPy of the
same work, in one process.

    python benchmarks/rotary.py [--sizes 1000 10000 100000] [--repeats 7] [--out benchmarks]

The desktop servo platform of ``tests/rotary_machines.py`` (massless cranks and rods), random
states about its home pose. Candidates: vectorised NumPy (the closed-form crank angles, the
rows ``2 (r_i, b_i × Rᵀ r_i)`` of the twist Jacobian with r_i the rod, ``∂Ψ_i/∂q_i = -2 h r_i ·
e'_i`` and ``np.linalg.solve`` on stacked 6x6 systems: what a user would write by hand), the
user's route ``jax.jit(jax.vmap(actuator_forces))`` and ``actuator_forces_batch`` (the
batching layer's fast path). Medians of repeats timed in turns (`run.timed_together`); compile
time apart. Writes ``results_rotary.md`` with the machine and versions. Not a test.
"""

import argparse
import platform as host
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from run import G, numpy_motion, timed_together

import gsp_jax

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from rotary_machines import HOME, desktop_rotary  # noqa: E402


def states(num, seed=0):
    rng = np.random.default_rng(seed)
    half = np.array([0.006, 0.006, 0.006, 0.06, 0.06, 0.06])
    rho = HOME + rng.uniform(-1, 1, (num, 6)) * half
    rho[:, 4] += 0.12
    scale = np.array([0.1, 0.1, 0.1, 1.0, 1.0, 1.0])
    return rho, rng.normal(size=(num, 6)) * scale, rng.normal(size=(num, 6)) * 20 * scale


def numpy_rotary(platform, rho, rho_dot, rho_ddot):
    """Motor torques of massless cranks and rods, stacked NumPy, written by hand."""
    R, omega, eps = numpy_motion(rho, rho_dot, rho_ddot)
    m, J, c = float(platform.mass), np.asarray(platform.inertia), np.asarray(platform.com)
    a_com = rho_ddot[:, :3] + np.einsum(
        "nij,nj->ni", R, np.cross(eps, c) + np.cross(omega, np.cross(omega, c))
    )
    force = np.array([0.0, 0.0, -m * G]) - m * a_com
    moment = (
        np.cross(c, np.einsum("nji,nj->ni", R, force)) - eps @ J.T - np.cross(omega, omega @ J.T)
    )
    act = platform.actuation
    d, u = np.asarray(act.crank_zero), np.asarray(act.crank_axes)
    w = np.cross(u, d)
    h, L = np.asarray(act.crank_length), np.asarray(act.rod_length)
    b = np.asarray(platform.platform_anchors)
    legs = rho[:, None, :3] + np.einsum("nij,kj->nki", R, b) - np.asarray(platform.base_anchors)
    alpha, beta = np.einsum("nki,ki->nk", legs, d), np.einsum("nki,ki->nk", legs, w)
    gamma = (np.sum(legs**2, -1) + h**2 - L**2) / (2 * h)
    towards = np.arctan2(beta, alpha)
    half_angle = np.arctan2(np.sqrt(np.maximum(alpha**2 + beta**2 - gamma**2, 0)), gamma)
    candidates = np.stack([towards + half_angle, towards - half_angle])
    candidates = (candidates + np.pi) % (2 * np.pi) - np.pi
    q = np.where(np.abs(candidates[0]) <= np.abs(candidates[1]), candidates[0], candidates[1])
    cos, sin = np.cos(q)[..., None], np.sin(q)[..., None]
    rods = legs - h[:, None] * (cos * d + sin * w)
    tangent = h[:, None] * (-sin * d + cos * w)
    rows = 2 * np.concatenate([rods, np.cross(b[None], np.einsum("nji,nkj->nki", R, rods))], -1)
    dpsi_dq = -2 * np.sum(rods * tangent, -1)
    F1 = np.concatenate([force, moment], -1)
    return dpsi_dq * np.linalg.solve(np.swapaxes(rows, 1, 2), F1[..., None])[..., 0]


def main() -> int:
    jax.config.update("jax_enable_x64", True)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--out", default=str(Path(__file__).parent))
    args = parser.parse_args()
    platform = desktop_rotary()
    user = jax.jit(jax.vmap(gsp_jax.actuator_forces, (None, 0, 0, 0)))
    rows = []
    for n in args.sizes:
        rho, rd, rdd = states(n)
        call = (platform, *(jnp.asarray(x) for x in (rho, rd, rdd)))
        start = time.perf_counter()
        user.lower(*call).compile()
        compile_s = time.perf_counter() - start
        ours = np.asarray(user(*call))
        batch = np.asarray(gsp_jax.actuator_forces_batch(*call))
        ref = numpy_rotary(platform, rho, rd, rdd)
        agree = max(np.max(np.abs(x - ref)) for x in (ours, batch)) / np.max(np.abs(ref))
        seconds = timed_together(
            {
                "numpy": (lambda *a: numpy_rotary(platform, *a), (rho, rd, rdd)),
                "vmap": (user, call),
                "batch": (gsp_jax.actuator_forces_batch, call),
            },
            args.repeats,
        )
        rows.append((n, seconds, compile_s, agree))
        ratios = {k: seconds["numpy"] / v for k, v in seconds.items()}
        print(
            f"N = {n:>7,}: NumPy {n / seconds['numpy']:>11,.0f}/s, "
            f"vmap {n / seconds['vmap']:>11,.0f}/s "
            f"({ratios['vmap']:.2f}x), batch {n / seconds['batch']:>11,.0f}/s "
            f"({ratios['batch']:.2f}x); vmap compile {compile_s:.2f} s; agreement {agree:.1e}"
        )
    lines = [
        "# Rotary torques: library against vectorised NumPy",
        "",
        f"Machine: {host.machine()}, {host.processor() or 'cpu'}, {jax.device_count()} JAX "
        f"device(s); jax {jax.__version__}, numpy {np.__version__}; float64. Run: "
        "`python benchmarks/rotary.py`.",
        "",
        "| N | NumPy /s | jit(vmap) /s | ratio | actuator_forces_batch /s | ratio "
        "| vmap compile s | agreement |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for n, s, compile_s, agree in rows:
        lines.append(
            f"| {n:,} | {n / s['numpy']:,.0f} | {n / s['vmap']:,.0f} | "
            f"{s['numpy'] / s['vmap']:.2f} | {n / s['batch']:,.0f} | "
            f"{s['numpy'] / s['batch']:.2f} | {compile_s:.2f} | {agree:.1e} |"
        )
    out = Path(args.out) / "results_rotary.md"
    out.write_text("\n".join(lines) + "\n")
    print(f"Results: {out}")
    return 0 if all(r[3] < 1e-9 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
