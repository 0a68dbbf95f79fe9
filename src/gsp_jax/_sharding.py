"""Spreading a batch over every device JAX sees (jax.sharding), one process.

With one device nothing happens. With several (GPUs, or CPU devices forced by
``XLA_FLAGS=--xla_force_host_platform_device_count=N``) the leading axis of each input is
padded to a multiple of the device count and placed with ``NamedSharding(Mesh(devices,
("batch",)), PartitionSpec("batch"))``; ``jit`` then runs each device's share where it lives.
Results are the same as on one device (the states are independent).
"""

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec


def shard_batch(*arrays):
    """Pad and shard the leading axis of ``arrays`` over all local devices.

    Returns:
        ``(sharded_arrays, size)``: the arrays (unchanged with one device) and the original
        leading size, to cut the padding off the results.
    """
    size = arrays[0].shape[0]
    devices = jax.local_devices()
    if len(devices) == 1:
        return arrays, size
    padded = -(-size // len(devices)) * len(devices)
    sharding = NamedSharding(Mesh(np.array(devices), ("batch",)), PartitionSpec("batch"))

    def place(x):
        # Padding repeats the last state, so no NaN or singular filler enters the solve.
        x = jnp.concatenate([x, jnp.repeat(x[-1:], padded - size, axis=0)]) if padded > size else x
        return jax.device_put(x, sharding)

    return tuple(place(x) for x in arrays), size
