"""CI guard against a large slowdown of the user's route, measured as a ratio in one run.

    python benchmarks/ratio_check.py [--n 100000] [--min-ratio 2.5]

Times ``jax.jit(jax.vmap(actuator_forces))`` and the vectorised NumPy implementation of
``benchmarks/run.py`` on the same states, in this process and in turns, and fails (exit 1)
only when the library falls below ``min_ratio`` times NumPy's throughput. On the 2-core
machine this project is developed on the ratio is 5.6-9.7 at N = 1e5 (see results_float64.md
and the CI runs); 2.5 leaves room for noisy CI machines and still catches the loss of the
entrywise evaluation (the vmapped blocks it falls back to run at 1.6-1.8 times NumPy) or an
accidental Python loop, never an absolute time.
"""

import argparse
import platform as host
import sys

import jax
import jax.numpy as jnp
import numpy as np
from run import numpy_vectorised, states, timed_together

import gsp_jax


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--min-ratio", type=float, default=2.5)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    platform = gsp_jax.paper_platform()
    rho, rd, rdd = states(args.n, "float64")
    user = jax.jit(jax.vmap(gsp_jax.actuator_forces, (None, 0, 0, 0)))
    call = (platform, *(jnp.asarray(x) for x in (rho, rd, rdd)))
    ours = np.asarray(user(*call))
    ref = numpy_vectorised(platform, rho, rd, rdd)
    agree = np.max(np.abs(ours - ref)) / np.max(np.abs(ref))
    numpy_call = (lambda *a: numpy_vectorised(platform, *a), (rho, rd, rdd))
    seconds = timed_together({"library": (user, call), "numpy": numpy_call}, args.repeats)
    library, baseline = seconds["library"], seconds["numpy"]
    ratio = baseline / library
    print(
        f"ratio check on {host.machine()}, N = {args.n:,}: library {args.n / library:,.0f}/s, "
        f"NumPy {args.n / baseline:,.0f}/s, ratio {ratio:.2f} (minimum {args.min_ratio}); "
        f"agreement {agree:.1e}"
    )
    if not agree < 1e-9:
        print("ratio check: the two implementations disagree", file=sys.stderr)
        return 1
    if ratio < args.min_ratio:
        print(f"ratio check: library slower than {args.min_ratio}x NumPy", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
