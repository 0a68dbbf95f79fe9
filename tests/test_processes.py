"""Two processes under jax.distributed (coordinator on 127.0.0.1, gloo collectives on CPU)
sweep one batch between them and reproduce the single process's results: exactly where the
entrywise evaluation runs (its arithmetic per state does not depend on the batch's size), to
rounding under vmap (XLA's code for a batch of small matrices does)."""

import socket
import subprocess
import sys

import numpy as np

SCRIPT = r"""
import sys
import jax
jax.config.update("jax_enable_x64", True)
jax.config.update("jax_cpu_collectives_implementation", "gloo")
port, index, count, out = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
if count > 1:
    jax.distributed.initialize(f"127.0.0.1:{port}", num_processes=count, process_id=index)
assert jax.process_count() == count
import jax.numpy as jnp, numpy as np, gsp_jax
platform = gsp_jax.paper_platform()
rho = gsp_jax.sample_poses(jax.random.key(0), 1003, jnp.array([0.3, -0.3, 2.5, -0.3, 0.4, 0.3]))
rd = jax.random.normal(jax.random.key(1), rho.shape)
shape = (17, 59, 6)
result = gsp_jax.force_analysis(
    platform, rho.reshape(shape), rd.reshape(shape), 0 * rd.reshape(shape), backend="entrywise"
)
stacked = gsp_jax.stack_platforms([platform, platform.replace(mass=3.0)])
per_platform = gsp_jax.platform_sweep(stacked, rho[:101], rd[:101], 0 * rd[:101])
forces = gsp_jax.actuator_forces_batch(platform, rho[:3], rd[:3], rd[:3])  # fewer states than 2 pieces
assert result.forces.shape == (17, 59, 6) and per_platform.forces.shape == (2, 101, 6)
def joined(*xs):
    return np.concatenate([np.asarray(x, float).ravel() for x in xs])
np.savez(out, exact=joined(result.forces, result.condition_number, result.near_singular,
                           result.leg_velocities),
         close=joined(per_platform.forces, per_platform.within_stroke, forces))
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(port, index, count, out):
    args = [sys.executable, "-c", SCRIPT, str(port), str(index), str(count), str(out)]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(run):
    try:
        _, err = run.communicate(timeout=300)
    finally:
        run.kill()
    assert run.returncode == 0, err[-3000:]


def test_two_processes_reproduce_one(tmp_path):
    port = _free_port()
    runs = [_start(port, i, 2, tmp_path / f"two_{i}.npz") for i in range(2)]
    single = _start(port, 0, 1, tmp_path / "one.npz")
    for run in [*runs, single]:
        _finish(run)
    one = np.load(tmp_path / "one.npz")
    for i in range(2):
        both = np.load(tmp_path / f"two_{i}.npz")
        np.testing.assert_array_equal(both["exact"], one["exact"])
        # vmap on pieces (51 of 101 states, 2 of 3) against the whole: 1e-14 relative measured.
        scale = np.max(np.abs(one["close"]))
        np.testing.assert_allclose(both["close"], one["close"], rtol=0, atol=1e-12 * scale)
