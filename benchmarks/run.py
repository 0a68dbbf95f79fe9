"""Throughput of the actuator-force solve beside the alternatives, in one process.

    python benchmarks/run.py [--sizes 100 1000 10000 100000] [--dtype float64] [--out benchmarks]

Times, on the same random states of the paper's platform: a per-state NumPy loop, vectorised
NumPy (np.linalg.solve on stacked 6x6 systems), the naive JAX route (jacfwd of Ψ and
jnp.linalg.solve with six right-hand sides, as (15) reads), the user's route
``jax.jit(jax.vmap(actuator_forces))`` and ``actuator_forces_batch``. Solves per second are the
median of repeats after compilation; compile time is measured apart with
``jax.jit(f).lower(...).compile()``. Writes a Markdown table and a throughput plot, with the
machine and versions. Peak memory: XLA's own account of a compiled call (arguments, outputs
and temporaries) for the JAX routes, tracemalloc's peak for NumPy. Also times, per step, the
compiled ``value_and_grad`` of a design objective over a 1,001-state trajectory, and the 6x6
solve alone in six forms (what bounds the whole kernel). Not a test: CI compares no absolute
times (``benchmarks/ratio_check.py`` compares a ratio).
"""

import argparse
import os
import platform as host
import time
import tracemalloc
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)
import gsp_jax  # noqa: E402

G = gsp_jax.STANDARD_GRAVITY


def states(num, dtype, seed=0):
    rng = np.random.default_rng(seed)
    center = np.array([0.3, -0.3, 2.5, -0.3, 0.4, 0.3])
    rho = center + rng.uniform(-0.2, 0.2, (num, 6))
    return [x.astype(dtype) for x in (rho, rng.normal(size=(num, 6)), rng.normal(size=(num, 6)))]


def numpy_motion(rho, rho_dot, rho_ddot):
    """Stacked NumPy: the rotation R_world_platform and the body-frame angular velocity and
    acceleration of Z-X-Z poses (through Γ1 and its rate)."""
    psi, th, ph = rho[:, 3], rho[:, 4], rho[:, 5]
    cs, ss, ct, st, cp, sp = (
        np.cos(psi),
        np.sin(psi),
        np.cos(th),
        np.sin(th),
        np.cos(ph),
        np.sin(ph),
    )
    R = np.stack(
        [
            np.stack([cs * cp - ss * ct * sp, -cs * sp - ss * ct * cp, ss * st], -1),
            np.stack([ss * cp + cs * ct * sp, -ss * sp + cs * ct * cp, -cs * st], -1),
            np.stack([st * sp, st * cp, ct], -1),
        ],
        -2,
    )
    d = rho_dot[:, 3:]
    zero = np.zeros_like(st)
    Gamma = np.stack(
        [
            np.stack([sp * st, cp, zero], -1),
            np.stack([st * cp, -sp, zero], -1),
            np.stack([ct, zero, zero + 1], -1),
        ],
        -2,
    )
    Gamma_dot = np.stack(
        [
            np.stack([cp * d[:, 2] * st + sp * ct * d[:, 1], -sp * d[:, 2], zero], -1),
            np.stack([ct * d[:, 1] * cp - st * sp * d[:, 2], -cp * d[:, 2], zero], -1),
            np.stack([-st * d[:, 1], zero, zero], -1),
        ],
        -2,
    )
    omega = np.einsum("nij,nj->ni", Gamma, d)
    eps = np.einsum("nij,nj->ni", Gamma, rho_ddot[:, 3:]) + np.einsum("nij,nj->ni", Gamma_dot, d)
    return R, omega, eps


def numpy_parts(platform, rho, rho_dot, rho_ddot):
    """Stacked NumPy: F1 and the unit-row Jacobian."""
    R, omega, eps = numpy_motion(rho, rho_dot, rho_ddot)
    m, J, c = float(platform.mass), np.asarray(platform.inertia), np.asarray(platform.com)
    a_com = rho_ddot[:, :3] + np.einsum(
        "nij,nj->ni", R, np.cross(eps, c) + np.cross(omega, np.cross(omega, c))
    )
    grav = np.array([0.0, 0.0, -m * G])
    force = grav - m * a_com
    moment = (
        np.cross(c, np.einsum("nji,nj->ni", R, force)) - eps @ J.T - np.cross(omega, omega @ J.T)
    )
    b = np.asarray(platform.platform_anchors)
    legs = rho[:, None, :3] + np.einsum("nij,kj->nki", R, b) - np.asarray(platform.base_anchors)
    u = legs / np.linalg.norm(legs, axis=-1, keepdims=True)
    u_body = np.einsum("nji,nkj->nki", R, u)
    U = np.concatenate([u, np.cross(b[None], u_body)], -1)  # rows (u_i, b_i x R^T u_i)
    return U, np.concatenate([force, moment], -1)


def numpy_vectorised(platform, rho, rho_dot, rho_ddot):
    U, F1 = numpy_parts(platform, rho, rho_dot, rho_ddot)
    return -np.linalg.solve(np.swapaxes(U, 1, 2), F1[..., None])[..., 0]


def numpy_loop(platform, rho, rho_dot, rho_ddot):
    out = np.empty_like(rho)
    for i in range(len(rho)):
        U, F1 = numpy_parts(platform, rho[i : i + 1], rho_dot[i : i + 1], rho_ddot[i : i + 1])
        out[i] = -np.linalg.solve(U[0].T, F1[0])
    return out


def naive_jax(platform):
    """(15) as it reads: jacfwd of Ψ, jnp.linalg.solve with six right-hand sides."""

    def one(rho, rho_dot, rho_ddot):
        q = gsp_jax.leg_lengths(platform, rho)
        dpsi_dq, dpsi_drho = gsp_jax.jacobians(platform, q, rho)
        F1 = gsp_jax.platform_wrench(platform, gsp_jax.motion_from_euler(rho, rho_dot, rho_ddot))
        return jnp.linalg.solve(dpsi_drho, dpsi_dq).T @ gsp_jax.k1_matrix(rho[3:]).T @ F1

    return jax.jit(jax.vmap(one))


def timed_together(calls: dict, repeats: int) -> dict:
    """Median seconds per call of each ``name: (fn, args)``, timed in turns: a shared machine's
    speed drifts over minutes (here by up to 25 %), and rounds of one timed call of each expose
    them all to the same drift, so their ratios hold. Each timed call follows an untimed one
    of the same candidate: the first call after another candidate pays for the memory that one
    freed (measured: 0.42 s against 0.225 s for the user's route at N = 1e6 after the naive
    route's 4.8 GB, in system time)."""
    times = {name: [] for name in calls}
    for _ in range(repeats):
        for name, (fn, args) in calls.items():
            jax.block_until_ready(fn(*args))
            start = time.perf_counter()
            jax.block_until_ready(fn(*args))
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


def timed(fn, args, repeats):
    """Median seconds per call of ``fn(*args)``."""
    return timed_together({None: (fn, args)}, repeats)[None]


def jax_peak_bytes(lowered) -> float:
    """Arguments + outputs + temporaries of a lowered call once compiled, by XLA's memory
    analysis."""
    stats = lowered.compile().memory_analysis()
    return float(
        stats.argument_size_in_bytes + stats.output_size_in_bytes + stats.temp_size_in_bytes
    )


def _batch_kernel(platform, rho, rho_dot, rho_ddot):
    """The compiled kernel behind actuator_forces_batch, lowered for these states (one
    device: no sharding)."""
    from gsp_jax.internal import entrywise_threshold, forces_row_program, kernel

    loads = gsp_jax.Loads(None, jnp.asarray(G, rho.dtype))
    options = {"platform_axis": False, "backend": "auto", "batch_shape": rho.shape[:-1]}
    options["small"] = int(np.prod(rho.shape[:-1])) < entrywise_threshold()
    return kernel.lower(
        forces_row_program("twist"), platform, (rho, rho_dot, rho_ddot), loads, None, **options
    )


def numpy_peak_bytes(fn, call) -> float:
    """Inputs + tracemalloc's peak of what the call allocates."""
    tracemalloc.start()
    fn(*call)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return float(peak + sum(x.nbytes for x in call))


def solve_forms(n, dtype, repeats):
    """The 6x6 solve alone, batched: rows (name, solves/s, max rel. error against LAPACK)."""
    from gsp_jax.internal import map_states, solve

    rng = np.random.default_rng(1)
    A = (rng.normal(size=(n, 6, 6)) + 3 * np.eye(6)).astype(dtype)
    b = rng.normal(size=(n, 6)).astype(dtype)
    ref = np.linalg.solve(A.astype(float), b.astype(float)[..., None])[..., 0]
    A_last, b_last = jnp.asarray(np.moveaxis(A, 0, -1)), jnp.asarray(b.T)
    forms = {
        "library solve (Householder QR) under plain vmap": (
            jax.jit(jax.vmap(solve)),
            (jnp.asarray(A), jnp.asarray(b)),
        ),
        "library solve evaluated entrywise (as inside vmap(actuator_forces))": (
            jax.jit(lambda A, b: map_states(solve, (True, True), (A, b))),
            (jnp.asarray(A), jnp.asarray(b)),
        ),
        "jnp.linalg.solve (LAPACK)": (
            jax.jit(lambda A, b: jnp.linalg.solve(A, b[..., None])[..., 0]),
            (jnp.asarray(A), jnp.asarray(b)),
        ),
        "scalarised LU, pivoted, batch last": (jax.jit(_scalar_solve), (A_last, b_last)),
        "scalarised Householder QR, batch last": (jax.jit(_scalar_qr), (A_last, b_last)),
        "scalarised LU, no pivoting, batch last": (
            jax.jit(lambda A, b: _scalar_solve(A, b, pivot=False)),
            (A_last, b_last),
        ),
    }
    errors = {}
    for name, (fn, call) in forms.items():
        out = np.asarray(fn(*call))
        out = out.T if out.shape[0] == 6 and out.shape != ref.shape else out
        errors[name] = float(np.max(np.abs(out - ref) / np.max(np.abs(ref), axis=1, keepdims=True)))
    seconds = timed_together(forms, repeats)
    return [(name, n / seconds[name], errors[name]) for name in forms]


def _scalar_solve(A, b, pivot=True):
    """Pivoted elimination written entry by entry over a batch on the last axis: every
    operation is elementwise over the batch (the structure-of-arrays form)."""
    n = A.shape[0]
    A = [[A[i, j] for j in range(n)] for i in range(n)]
    rhs = [b[i] for i in range(n)]
    for k in range(n - 1):
        if pivot:
            best, idx = jnp.abs(A[k][k]), jnp.full(b.shape[1:], k, jnp.int32)
            for r in range(k + 1, n):
                better = jnp.abs(A[r][k]) > best
                best, idx = jnp.where(better, jnp.abs(A[r][k]), best), jnp.where(better, r, idx)
            for r in range(k + 1, n):
                swap = idx == r
                for j in range(k, n):
                    A[r][j], A[k][j] = (
                        jnp.where(swap, A[k][j], A[r][j]),
                        jnp.where(swap, A[r][j], A[k][j]),
                    )
                rhs[r], rhs[k] = jnp.where(swap, rhs[k], rhs[r]), jnp.where(swap, rhs[r], rhs[k])
        for r in range(k + 1, n):
            f = A[r][k] / A[k][k]
            for j in range(k + 1, n):
                A[r][j] = A[r][j] - f * A[k][j]
            rhs[r] = rhs[r] - f * rhs[k]
    return _back_substitute(A, rhs)


def _back_substitute(U, rhs):
    """``x`` with ``U x = rhs`` for upper-triangular entries ``U[k][j]`` (j >= k), entry by
    entry over the batch."""
    n = len(rhs)
    x = [None] * n
    for k in reversed(range(n)):
        acc = rhs[k]
        for j in range(k + 1, n):
            acc = acc - U[k][j] * x[j]
        x[k] = acc / U[k][k]
    return jnp.stack(x)


def near_singular_accuracy(dtype):
    """Rows (homogenised cond, max rel. difference from NumPy/LAPACK) for the user's route at
    states from the paper's point 3 towards its singular point 4 (random rates)."""
    platform = gsp_jax.paper_platform(dtype=dtype)
    p3, p4 = np.asarray(gsp_jax.paper_poses(dtype="float64"))[2:4]
    poses = np.stack([p3 + (1 - 10.0**-k) * (p4 - p3) for k in range(8)] + [p4])
    rng = np.random.default_rng(2)
    rd, rdd = rng.normal(size=poses.shape), rng.normal(size=poses.shape)
    rho, rd, rdd = (x.astype(dtype) for x in (poses, rd, rdd))
    user = jax.jit(jax.vmap(gsp_jax.actuator_forces, (None, 0, 0, 0)))
    ours = np.asarray(user(platform, jnp.asarray(rho), jnp.asarray(rd), jnp.asarray(rdd)))
    ref = numpy_vectorised(platform, rho.astype(float), rd.astype(float), rdd.astype(float))
    cond = np.asarray(gsp_jax.force_analysis(platform, rho, rd, rdd).condition_number)
    diff = np.max(np.abs(ours - ref), axis=1) / np.max(np.abs(ref), axis=1)
    return list(zip(cond, diff, strict=True))


def _scalar_qr(A, b):
    """Householder QR written entry by entry over a batch on the last axis: backward stable
    without pivoting, so every state runs the same multiply-adds (one square root and one
    division per column, no data-dependent row order)."""
    n = A.shape[0]
    a = [[A[i, j] for j in range(n)] + [b[i]] for i in range(n)]  # rows of [A | b]
    for k in range(n - 1):
        below = sum(a[i][k] * a[i][k] for i in range(k + 1, n))
        norm = jnp.sqrt(a[k][k] * a[k][k] + below)
        alpha = jnp.where(a[k][k] >= 0, -norm, norm)  # the sign that avoids cancellation
        v = [a[k][k] - alpha] + [a[i][k] for i in range(k + 1, n)]
        beta = 2 / (v[0] * v[0] + below)
        for j in range(k + 1, n + 1):
            s = beta * sum(v[i - k] * a[i][j] for i in range(k, n))
            for i in range(k, n):
                a[i][j] = a[i][j] - s * v[i - k]
        a[k][k] = alpha
    return _back_substitute(a, [row[n] for row in a])


def design_step(dtype, repeats):
    """Per-step time of the compiled value_and_grad of a design objective (1,001 states)."""
    from gsp_jax import PAPER_EXTERNAL_WRENCH

    platform = gsp_jax.paper_platform(dtype=dtype)
    track = gsp_jax.fit_spline(
        jnp.linspace(0.0, 5.0, 6, dtype=dtype), gsp_jax.paper_poses(dtype=dtype)
    )
    problem = gsp_jax.design_problem(
        platform, track, samples_per_interval=200, external_wrench=PAPER_EXTERNAL_WRENCH
    )
    objective = gsp_jax.DesignObjective(peak_force_weight=0.1, min_spacing=0.3)
    layout = gsp_jax.FreeLayout.from_platform(platform)
    fn = jax.jit(jax.value_and_grad(gsp_jax.design_objective), static_argnums=2)
    start = time.perf_counter()
    fn.lower(layout, problem, objective).compile()
    compile_s = time.perf_counter() - start
    fn(layout, problem, objective)
    return len(problem.rho), timed(lambda: fn(layout, problem, objective), (), repeats), compile_s


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1_000, 10_000, 100_000])
    parser.add_argument("--dtype", default="float64", choices=["float64", "float32"])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--loop-max", type=int, default=1_000, help="largest N for the NumPy loop")
    parser.add_argument("--out", default=str(Path(__file__).parent))
    args = parser.parse_args()
    platform = gsp_jax.paper_platform(dtype=args.dtype)
    user = jax.jit(jax.vmap(gsp_jax.actuator_forces, (None, 0, 0, 0)))
    naive = naive_jax(platform)
    analysis = jax.jit(lambda *a: gsp_jax.force_analysis(platform, *a))
    rows, compile_times = [], {}
    for n in args.sizes:
        rho, rd, rdd = states(n, args.dtype)
        jrho, jrd, jrdd = (jnp.asarray(x) for x in (rho, rd, rdd))
        ref = numpy_vectorised(platform, rho, rd, rdd)
        candidates = {
            "numpy vectorised": (lambda *a: numpy_vectorised(platform, *a), (rho, rd, rdd)),
            "naive jax (15)": (naive, (jrho, jrd, jrdd)),
            "jit(vmap(actuator_forces))": (lambda *a: user(platform, *a), (jrho, jrd, jrdd)),
            "actuator_forces_batch": (
                lambda *a: gsp_jax.actuator_forces_batch(platform, *a),
                (jrho, jrd, jrdd),
            ),
            "force_analysis (with flags)": (analysis, (jrho, jrd, jrdd)),
        }
        if n <= args.loop_max:
            candidates["numpy loop"] = (lambda *a: numpy_loop(platform, *a), (rho, rd, rdd))
        if n in (args.sizes[0], args.sizes[-1]):
            states_j = (jrho, jrd, jrdd)
            for name, lower, call in [
                ("naive jax (15)", naive.lower, states_j),
                ("jit(vmap(actuator_forces))", user.lower, (platform, *states_j)),
                ("actuator_forces_batch", _batch_kernel, (platform, *states_j)),
                ("force_analysis (with flags)", analysis.lower, states_j),
            ]:
                jax.clear_caches()  # each compiled afresh, not found traced at another size
                start = time.perf_counter()
                lower(*call).compile()
                compile_times[name, n] = time.perf_counter() - start
        errors = {}
        for name, (fn, call) in candidates.items():
            out = fn(*call)  # warm-up and compile
            out = np.asarray(getattr(out, "forces", out))
            errors[name] = np.max(np.abs(out - ref)) / np.max(np.abs(ref))
        seconds = timed_together(candidates, args.repeats if n < 1e6 else 3)
        for name, (fn, call) in candidates.items():
            err = errors[name]
            if name.startswith("numpy"):
                memory = numpy_peak_bytes(fn, call)
            elif name == "actuator_forces_batch":
                memory = jax_peak_bytes(_batch_kernel(platform, jrho, jrd, jrdd))
            else:
                memory = jax_peak_bytes(jax.jit(fn).lower(*call))
            rate = n / seconds[name]
            rows.append((n, name, rate, err, memory))
            print(
                f"N={n:>9,} {name:<28} {rate:>12,.0f} solves/s  (max rel. diff {err:.1e}, "
                f"peak {memory / 2**20:.1f} MiB)",
                flush=True,
            )
    cpu = host.processor() or host.machine()
    machine = f"{cpu}, {os.cpu_count()} cores, {host.system()} {host.release()}"
    versions = f"python {host.python_version()}, jax {jax.__version__}, numpy {np.__version__}"
    lines = [
        f"# Force-solve throughput ({args.dtype})",
        "",
        f"Machine: {machine}; {versions}; device: {jax.devices()[0].device_kind}.",
        "Median of repeats after compilation, the candidates timed in turns; ratios against "
        "vectorised NumPy in the same run.",
        "",
        "| N | implementation | solves/s | × NumPy vectorised | max rel. diff | peak MiB |",
        "| ---: | --- | ---: | ---: | ---: | ---: |",
    ]
    baseline = {n: r for n, name, r, _, _ in rows if name == "numpy vectorised"}
    for n, name, rate, err, mem in rows:
        lines.append(
            f"| {n:,} | {name} | {rate:,.0f} | {rate / baseline[n]:.2f} | {err:.1e} "
            f"| {mem / 2**20:.1f} |"
        )
    lines += ["", "Compile time (`lower().compile()`), at the smallest and the largest N:"] + [
        f"- N = {n:,}, {name}: {v:.2f} s" for (name, n), v in compile_times.items()
    ]
    n_solve = args.sizes[-1]
    lines += [
        "",
        f"The 6x6 solve alone, N = {n_solve:,} (random systems, error against LAPACK):",
        "",
        "| form | solves/s | max rel. error |",
        "| --- | ---: | ---: |",
    ]
    for name, rate, err in solve_forms(n_solve, args.dtype, args.repeats):
        lines.append(f"| {name} | {rate:,.0f} | {err:.1e} |")
    eps = np.finfo(args.dtype).eps
    lines += [
        "",
        "Accuracy towards the paper's singular point 4 (user's route against NumPy/LAPACK's",
        "pivoted LU, random rates; both backward stable, so they differ by about cond · eps):",
        "",
        "| homogenised cond | max rel. diff | ÷ (cond · eps) |",
        "| ---: | ---: | ---: |",
    ]
    for cond, diff in near_singular_accuracy(args.dtype):
        lines.append(f"| {cond:.2e} | {diff:.1e} | {diff / (cond * eps):.2f} |")
    states_n, step_s, compile_s = design_step(args.dtype, args.repeats)
    lines += [
        "",
        f"Design objective (free layout, {states_n:,} trajectory states): compiled "
        f"value_and_grad {step_s * 1e3:.1f} ms per step, compile {compile_s:.2f} s.",
    ]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"results_{args.dtype}.md").write_text("\n".join(lines) + "\n")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for name in dict.fromkeys(name for _, name, _, _, _ in rows):
        pts = [(n, r) for n, nm, r, _, _ in rows if nm == name]
        ax.loglog(*zip(*pts, strict=True), "o-", label=name)
    ax.set(
        xlabel="N states",
        ylabel="solves / s",
        title=f"actuator forces, {args.dtype}, {os.cpu_count()} cores",
    )
    ax.legend(fontsize="small")
    ax.grid(True, which="both", alpha=0.3)
    fig.savefig(out / f"throughput_{args.dtype}.png", dpi=110)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
