"""Sweeps over four forced CPU devices give the same results as one device."""

import os
import subprocess
import sys

SCRIPT = r"""
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp, numpy as np, gsp_jax
assert jax.device_count() == {devices}, jax.devices()
platform = gsp_jax.paper_platform()
rho = gsp_jax.sample_poses(jax.random.key(0), 1003, jnp.array([0.3, -0.3, 2.5, -0.3, 0.4, 0.3]))
rd = jax.random.normal(jax.random.key(1), rho.shape)
result = gsp_jax.force_analysis(platform, rho.reshape(17, 59, 6), rd.reshape(17, 59, 6), 0 * rd.reshape(17, 59, 6))
stacked = gsp_jax.stack_platforms([platform, platform.replace(mass=3.0)])
per_platform = gsp_jax.platform_sweep(stacked, rho[:101], rd[:101], 0 * rd[:101])
np.save("{out}", np.concatenate([np.asarray(result.forces).ravel(), np.asarray(result.condition_number).ravel(),
                                 np.asarray(per_platform.forces).ravel()]))
"""


def _run(devices, out):
    env = dict(os.environ, XLA_FLAGS=f"--xla_force_host_platform_device_count={devices}")
    code = SCRIPT.format(devices=devices, out=out)
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    import numpy as np

    return np.load(out)


def test_four_devices_match_one(tmp_path):
    one = _run(1, tmp_path / "one.npy")
    four = _run(4, tmp_path / "four.npy")
    assert one.shape == four.shape
    assert (one == four).all() or abs(one - four).max() <= 1e-12 * abs(one).max()
