"""Rotary (servo) test machines shared by the rotary tests: a desktop six-servo platform in the
common open-hardware layout (three servo pairs, shafts tangent to the base circle)."""

import jax.numpy as jnp
import numpy as np

import gsp_jax
from gsp_jax import Rotary

#: Base pivot and platform anchor angles, degrees (servo pairs at 0°, 120°, 240°).
BASE_DEG = np.array([-15.0, 15.0, 105.0, 135.0, 225.0, 255.0])
PLATFORM_DEG = np.array([-40.0, 40.0, 80.0, 160.0, 200.0, 280.0])
#: The crank angles' range of a hobby servo about its middle, rad.
LIMITS = (-1.4, 1.4)
#: The home pose: the plate centre 0.12 m above the pivots, level.
HOME = np.array([0.0, 0.0, 0.12, 0.0, 0.0, 0.0])


def desktop_rotary(
    arms: str = "out",
    *,
    crank_length=0.028,
    rod_length=0.13,
    crank_inertia=0.0,
    rod_mass=0.0,
    branch="nearest",
    dtype=None,
) -> gsp_jax.Platform:
    """Pivots on a 0.1 m circle, anchors on a 0.08 m one, cranks 28 mm, rods 130 mm, a 0.8 kg
    plate; ``arms="out"`` points the cranks radially outward at q = 0, ``"in"`` inward."""
    ang_b, ang_p = np.deg2rad(BASE_DEG), np.deg2rad(PLATFORM_DEG)
    base = np.stack([0.1 * np.cos(ang_b), 0.1 * np.sin(ang_b), np.zeros(6)], 1)
    plate = np.stack([0.08 * np.cos(ang_p), 0.08 * np.sin(ang_p), np.zeros(6)], 1)
    tangent = np.stack([-np.sin(ang_b), np.cos(ang_b), np.zeros(6)], 1)
    radial = np.stack([np.cos(ang_b), np.sin(ang_b), np.zeros(6)], 1)
    axes = tangent * np.array([1, -1, 1, -1, 1, -1])[:, None]  # mirrored within each pair
    zero = radial if arms == "out" else -radial
    actuation = Rotary.create(
        axes,
        zero,
        crank_length,
        rod_length,
        crank_limits=LIMITS,
        crank_inertia=crank_inertia,
        rod_mass=rod_mass,
        branch=branch,
        dtype=dtype,
    )
    return gsp_jax.Platform(
        jnp.asarray(base, dtype),
        jnp.asarray(plate, dtype),
        mass=0.8,
        inertia=np.diag([2.0e-3, 2.0e-3, 3.5e-3]),
        com=np.array([0.0, 0.0, 0.01]),
        actuation=actuation,
    )


def motion(seed: int = 0, n: int = 8):
    """``n`` states about the home pose within the servos' reach: ±8 mm, ±0.08 rad (θ about 0.12), with rates
    and accelerations of a brisk motion (0.1 m/s, 1 rad/s; 2 m/s², 20 rad/s²)."""
    rng = np.random.default_rng(seed)
    half = np.array([0.008, 0.008, 0.008, 0.08, 0.08, 0.08])
    rho = HOME + rng.uniform(-1, 1, (n, 6)) * half
    rho[:, 4] += 0.12  # keep Z-X-Z's theta away from 0 (the paper's method is singular there)
    rho_dot = rng.uniform(-1, 1, (n, 6)) * np.array([0.1, 0.1, 0.1, 1.0, 1.0, 1.0])
    rho_ddot = rng.uniform(-1, 1, (n, 6)) * np.array([2.0, 2.0, 2.0, 20.0, 20.0, 20.0])
    return rho, rho_dot, rho_ddot
