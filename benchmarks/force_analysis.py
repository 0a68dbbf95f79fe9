"""``force_analysis`` (forces, condition numbers, flags) beside NumPy doing the same work.

    python benchmarks/force_analysis.py [--sizes 100000 1000000] [--out benchmarks]

Two NumPy baselines, each vectorised over the states the way a NumPy user would write it:
``numpy_analysis``, ``run.py``'s forces plus ``np.linalg.svd`` of each state's homogenised twist
Jacobian (LAPACK's batched SVD), its condition number and near-singular flag, the baseline the
speed issue names; and ``numpy_full_analysis``, every output ``force_analysis`` returns (the leg
rates and power, joint angles, leg clearance and all five flags), the same work. The library
side is ``force_analysis`` under both evaluators (``vmap`` and ``entrywise``, which
``backend="auto"`` picks at these sizes), compiled once, timed in turns with NumPy, compile
time apart. Checks that both give NumPy's outputs and every one of its flags. Writes
``results_force_analysis.md``.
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
from run import numpy_motion, numpy_parts, states, timed_together  # noqa: E402

import gsp_jax  # noqa: E402


def numpy_analysis(platform, threshold, rho, rho_dot, rho_ddot):
    """Forces, homogenised condition numbers and near-singular flags in stacked NumPy: the
    issue's baseline (forces plus the SVD)."""
    U, F1 = numpy_parts(platform, rho, rho_dot, rho_ddot)
    forces = -np.linalg.solve(np.swapaxes(U, 1, 2), F1[..., None])[..., 0]
    # U's rows are (u_i, b_i × Rᵀu_i): the twist Jacobian's rows divided by 2 q_i.
    length = np.sqrt(np.mean(np.sum(np.asarray(platform.platform_anchors) ** 2, axis=-1)))
    scale = np.array([1.0, 1, 1, 1 / length, 1 / length, 1 / length])
    sigma = np.linalg.svd(U * scale, compute_uv=False)
    cond = sigma[:, 0] / sigma[:, -1]
    return forces, cond, ~(cond <= threshold)


def _angles(u, axes):
    """Angles between the rows of ``u`` and ``axes``, as atan2(|u × a|, u · a)."""
    cross = np.cross(u, axes)
    return np.arctan2(np.sqrt(np.sum(cross**2, -1)), np.sum(u * axes, -1))


def _least_leg_distance(starts, ends):
    """Least distance between the 15 pairs of leg segments (the clamped closest points of
    two lines, as the library computes them), ``(n,)``."""
    i, j = np.triu_indices(6, 1)
    p1, p2 = starts[..., i, :], starts[..., j, :]
    d1, d2 = ends[..., i, :] - p1, ends[..., j, :] - p2
    r = p1 - p2
    a, e, b = np.sum(d1 * d1, -1), np.sum(d2 * d2, -1), np.sum(d1 * d2, -1)
    c, f = np.sum(d1 * r, -1), np.sum(d2 * r, -1)
    den = a * e - b * b
    skew = den > 64 * np.finfo(starts.dtype).eps * a * e
    s = np.where(skew, np.clip((b * f - c * e) / np.where(skew, den, 1), 0, 1), 0)
    t = (b * s + f) / e
    s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    t = np.clip(t, 0, 1)
    return np.sqrt(np.min(np.sum((r + s[..., None] * d1 - t[..., None] * d2) ** 2, -1), -1))


def numpy_full_analysis(platform, threshold, rho, rho_dot, rho_ddot):
    """Everything force_analysis returns, in stacked NumPy: the forces, condition numbers and
    all five flags (near-singular, stroke, finite, joints, clearance), the leg lengths, rates,
    accelerations and power, the joint angles and the least leg clearance."""
    forces, cond, near = numpy_analysis(platform, threshold, rho, rho_dot, rho_ddot)
    R, omega, eps = numpy_motion(rho, rho_dot, rho_ddot)
    b, a = np.asarray(platform.platform_anchors), np.asarray(platform.base_anchors)
    arms = np.einsum("nij,kj->nki", R, b)
    legs = rho[:, None, :3] + arms - a
    omega_w, eps_w = np.einsum("nij,nj->ni", R, omega), np.einsum("nij,nj->ni", R, eps)
    spin = np.cross(omega_w[:, None], arms)
    legs_dot = rho_dot[:, None, :3] + spin
    legs_ddot = (
        rho_ddot[:, None, :3] + np.cross(eps_w[:, None], arms) + np.cross(omega_w[:, None], spin)
    )
    q = np.sqrt(np.sum(legs**2, -1))
    q_dot = np.sum(legs * legs_dot, -1) / q
    q_ddot = (np.sum(legs_dot**2, -1) + np.sum(legs * legs_ddot, -1) - q_dot**2) / q
    u = legs / q[..., None]
    base = _angles(u, np.asarray(platform.base_joint_axes))
    top_axes = np.einsum("nij,kj->nki", R, np.asarray(platform.platform_joint_axes))
    top = _angles(-u, top_axes)
    clearance = _least_leg_distance(np.broadcast_to(a, legs.shape), a + legs)
    readings = q + np.asarray(platform.leg_offsets)
    within = np.all(
        (readings >= np.asarray(platform.leg_min)) & (readings <= np.asarray(platform.leg_max)), -1
    )
    inputs = np.concatenate([rho, rho_dot, rho_ddot], -1)
    finite = np.all(np.isfinite(forces), -1) & np.all(np.isfinite(inputs), -1)
    joints_ok = np.all(base <= np.asarray(platform.base_joint_limit), -1) & np.all(
        top <= np.asarray(platform.platform_joint_limit), -1
    )
    legs_clear = clearance >= float(platform.leg_diameter)
    flags = np.stack([near, within, finite, joints_ok, legs_clear], -1)
    return forces, cond, flags, q_dot, q_ddot, forces * q_dot, base, top, clearance


#: The benchmark's machine: the paper's, with joint limits and a leg diameter that some of the
#: benchmark's states break, so that every flag is computed and compared.
JOINT_LIMIT, LEG_DIAMETER, LEG_MAX = 0.6, 0.66, 3.3


FLAG_NAMES = ("near_singular", "within_stroke", "finite", "joints_ok", "legs_clear")
BASELINES = ("numpy (solve + svd)", "numpy (every output)")


def benchmark_platform():
    """The paper's machine with limits some of the benchmark's states break."""
    six = np.full(6, JOINT_LIMIT)
    return gsp_jax.paper_platform().replace(
        base_joint_limit=six,
        platform_joint_limit=six,
        leg_diameter=LEG_DIAMETER,
        leg_max=np.full(6, LEG_MAX),
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", default=str(Path(__file__).parent))
    args = parser.parse_args()
    platform = benchmark_platform()
    threshold = gsp_jax.NEAR_SINGULAR_CONDITION
    speed_rows, agree_rows, compile_rows, flag_counts = [], [], [], []
    for n in args.sizes:
        rho, rd, rdd = states(n, "float64")
        call = tuple(jnp.asarray(x) for x in (rho, rd, rdd))
        ref = numpy_full_analysis(platform, threshold, rho, rd, rdd)
        ref_forces, ref_cond, ref_flags = ref[:3]
        # a state fails near_singular where it is true, every other flag where it is false
        flag_counts.append((n, np.where(np.arange(5) == 0, ref_flags.sum(0), (~ref_flags).sum(0))))
        candidates = {
            BASELINES[0]: (lambda *a: numpy_analysis(platform, threshold, *a), (rho, rd, rdd)),
            BASELINES[1]: (lambda *a: numpy_full_analysis(platform, threshold, *a), (rho, rd, rdd)),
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
            rest = [np.asarray(getattr(out, f)) for f in ("leg_velocities", "leg_accelerations")]
            rest += [np.asarray(getattr(out, f)) for f in ("power", "base_joint_angles")]
            rest += [
                np.asarray(getattr(out, f)) for f in ("platform_joint_angles", "leg_clearance")
            ]
            others = max(
                np.max(np.abs(x - y)) / np.max(np.abs(y))
                for x, y in zip(rest, ref[3:], strict=True)
            )
            flags = np.stack([np.asarray(getattr(out, f)) for f in FLAG_NAMES], -1)
            differ = int(np.sum(flags != ref_flags))
            agree_rows.append((n, name, agree, cond_diff, others, differ))
            print(
                f"N={n:,} {name}: forces {agree:.1e}, cond {cond_diff:.1e}, "
                f"other outputs {others:.1e}, flags differing {differ}",
                flush=True,
            )
        seconds = timed_together(candidates, args.repeats if n < 1e6 else 3)
        for name in candidates:
            ratios = [seconds[b] / seconds[name] for b in BASELINES]
            print(
                f"N={n:,} {name}: {n / seconds[name]:,.0f} states/s, "
                f"× NumPy {ratios[0]:.2f} (solve + svd), {ratios[1]:.2f} (every output)",
                flush=True,
            )
            speed_rows.append((n, name, n / seconds[name], *ratios))
    cpu = host.processor() or host.machine()
    lines = [
        "# force_analysis against NumPy doing the same work (float64)",
        "",
        f"Machine: {cpu}, {os.cpu_count()} cores, {host.system()} {host.release()}; python "
        f"{host.python_version()}, jax {jax.__version__}, numpy {np.__version__}.",
        "Two NumPy baselines, vectorised over the states: *solve + svd* computes the forces and "
        "np.linalg.svd of the homogenised Jacobian (condition number, near-singular flag); "
        "*every output* computes all that force_analysis returns (also the leg lengths, "
        "rates, accelerations and power, the joint angles, the least leg clearance and the "
        "stroke, finiteness, joint and clearance flags). The paper's machine with joint limits "
        f"of {JOINT_LIMIT} rad, legs {LEG_DIAMETER} m thick and at most {LEG_MAX} m long, so "
        "that every flag is exercised. Median of repeats after compilation, timed in turns.",
        "",
        "| N | implementation | states/s | × NumPy (solve + svd) | × NumPy (every output) |",
        "| ---: | --- | ---: | ---: | ---: |",
    ]
    for n, name, rate, r0, r1 in speed_rows:
        lines.append(f"| {n:,} | {name} | {rate:,.0f} | {r0:.2f} | {r1:.2f} |")
    lines += [
        "",
        "States that fail each check, by NumPy (every output): near-singular, outside the "
        "stroke, not finite, joints beyond their limits, legs closer than their diameter: "
        + "; ".join(
            f"N = {n:,}: {', '.join(f'{c:,}' for c in counts)}" for n, counts in flag_counts
        ),
        "",
        "Agreement with NumPy (max rel. diff of the forces, the condition numbers and the other "
        "outputs; flag values that differ, all five flags):",
        "",
        "| N | implementation | forces | cond | other outputs | flags differing |",
        "| ---: | --- | ---: | ---: | ---: | ---: |",
    ]
    for n, name, agree, cond_diff, others, differ in agree_rows:
        lines.append(
            f"| {n:,} | {name} | {agree:.1e} | {cond_diff:.1e} | {others:.1e} | {differ} |"
        )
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
