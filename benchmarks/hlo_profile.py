"""Where the user's route spends its time: the compiled program's HLO and a per-thunk profile.

    python benchmarks/hlo_profile.py [--n 250000] [--dtype float64] [--top 15]

For ``jax.jit(jax.vmap(actuator_forces))`` on the benchmark's random states, prints

* from ``lower().compile().as_text()``: the number of fusions and while loops, and the
  arithmetic (multiplies, adds, subtracts, negations) inside the fusions against that of the
  traced program: their ratio is how often XLA's fusion recomputes a value instead of reading
  it from memory;
* from a ``jax.profiler`` trace of a few calls: the time the CPU threads spent in each kind of
  thunk (a fusion's name without its number), and how busy the threads were over the calls;
* the rate of the same calls in a child process pinned to one core (XLA then runs one
  thread) beside the rate on all cores: the parallel speed-up. Read it rather than the
  profiler's busy fraction, which tracing lowers: at N = 250,000 one run gave 53 % busy under
  the profiler and a 1.84x speed-up on two cores without it. On this workplace's shared VM
  the one-core rate held at 2.0e6/s over minutes while the two-core rate ranged from
  2.1e6 to 3.6e6/s: the second core is shared with other load.

Not a test; what it showed is summarised in the README's Performance section.
"""

import os
import sys

if "--one-core" in sys.argv:  # before JAX starts: XLA sizes its CPU thread pool by the affinity
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

import argparse  # noqa: E402
import collections  # noqa: E402
import re  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

jax.config.update("jax_enable_x64", True)
from run import states, timed  # noqa: E402

import gsp_jax  # noqa: E402

ARITHMETIC = ("multiply", "add", "subtract", "negate")


def traced_arithmetic(jaxpr) -> int:
    """Multiplies, adds, subtracts and negations in a jaxpr and the jaxprs inside it."""
    names = {"mul", "add", "add_any", "sub", "neg"}
    count = 0
    for eqn in jaxpr.eqns:
        count += eqn.primitive.name in names
        for param in eqn.params.values():
            inner = getattr(param, "jaxpr", param)
            if hasattr(inner, "eqns"):
                count += traced_arithmetic(inner)
    return count


def hlo_summary(hlo: str) -> tuple[int, int, int]:
    """(fusions called, while loops, arithmetic inside fused computations) of compiled HLO."""
    fused = sum(
        len(re.findall(rf"= \S+ (?:{'|'.join(ARITHMETIC)})\(", c))
        for c in re.split(r"\n(?=\S)", hlo)
        if c.startswith("%fused_computation")
    )
    return hlo.count(" fusion("), hlo.count(" while("), fused


def thunk_profile(trace_dir: Path, calls: int):
    """Per thunk kind, thread time per call [s]; and the threads' busy fraction."""
    (path,) = sorted(trace_dir.rglob("*.xplane.pb"))[-1:]
    per_kind, busy, threads, spans = collections.Counter(), 0, 0, []
    for plane in jax.profiler.ProfileData.from_file(str(path)).planes:
        for line in plane.lines:
            events = [e for e in line.events if not e.name.startswith("ThunkExecutor")]
            if "Eigen" not in line.name or not events:  # XLA's CPU worker threads only
                continue
            threads += 1
            for e in events:
                if not e.name.startswith(("ThreadpoolListener", "end:")):
                    per_kind[re.sub(r"[.\d]+$", "", e.name)] += e.duration_ns * 1e-9 / calls
                    busy += e.duration_ns
            spans += [(e.start_ns, e.start_ns + e.duration_ns) for e in events]
    span = max(end for _, end in spans) - min(start for start, _ in spans)
    return per_kind, busy / (threads * span)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=250_000)
    parser.add_argument("--dtype", default="float64", choices=["float64", "float32"])
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("--calls", type=int, default=3)
    parser.add_argument("--one-core", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    platform = gsp_jax.paper_platform(dtype=args.dtype)
    call = (platform, *(jnp.asarray(x) for x in states(args.n, args.dtype)))
    user = jax.jit(jax.vmap(gsp_jax.actuator_forces, (None, 0, 0, 0)))
    compiled = user.lower(*call).compile()
    rate = args.n / timed(compiled, call, 5)
    if args.one_core:
        print(rate)
        return
    child = [sys.executable, __file__, "--one-core", "--n", str(args.n), "--dtype", args.dtype]
    one_core = subprocess.run(child, capture_output=True, text=True, check=True)
    rate_one = float(one_core.stdout.split()[-1])
    cores = len(os.sched_getaffinity(0))
    print(
        f"{rate:,.0f} solves/s on {cores} cores, {rate_one:,.0f} on one: speed-up "
        f"{rate / rate_one:.2f}x ({rate / rate_one / cores:.0%} parallel efficiency)"
    )
    fusions, loops, fused = hlo_summary(compiled.as_text())
    traced = traced_arithmetic(jax.make_jaxpr(user)(*call).jaxpr)
    print(f"N = {args.n:,}, {args.dtype}: {fusions} fusions, {loops} while loops")
    print(f"arithmetic: {fused} ops in fusions, {traced} traced ({fused / traced:.1f}x)")
    jax.block_until_ready(compiled(*call))
    with tempfile.TemporaryDirectory() as tmp:
        jax.profiler.start_trace(tmp)
        start = time.perf_counter()
        for _ in range(args.calls):
            jax.block_until_ready(compiled(*call))
        wall = (time.perf_counter() - start) / args.calls
        jax.profiler.stop_trace()
        per_kind, busy = thunk_profile(Path(tmp), args.calls)
    print(f"{args.n / wall:,.0f} solves/s under the profiler; threads busy {busy:.0%}")
    print("thread time per call by thunk kind:")
    for kind, seconds in per_kind.most_common(args.top):
        print(f"  {seconds * 1e3:8.2f} ms  {kind}")


if __name__ == "__main__":
    main()
