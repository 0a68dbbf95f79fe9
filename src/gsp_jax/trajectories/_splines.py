"""Trajectories: C² cubic splines per pose coordinate, from waypoints or sampled data.

A [`Spline`][gsp_jax.Spline] interpolates ``values[k]`` at ``knots[k]`` with a piecewise cubic whose
first and second derivatives are continuous (C²). ``boundary="clamped"`` fixes the end velocities
(default zero: rest to rest, for waypoints); ``"natural"`` sets the end accelerations to zero (for
sampled data that starts or ends in motion). Derivatives come from the same cubic, so ρ, ρ̇ and ρ̈
are consistent. Everything is jnp: differentiable in the waypoints and times, and
``evaluate_spline`` is for one time (``jax.vmap`` it, or use
[`sample_spline`][gsp_jax.sample_spline])."""

from functools import partial
from typing import Literal, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from .._checks import check_count
from ..platform._platform import paper_poses


class Spline(NamedTuple):
    """A C² cubic spline: knots ``(n,)``, values and slopes (derivatives) at them ``(n, d)``."""

    knots: Array
    values: Array
    slopes: Array


def fit_spline(
    knots,
    values,
    *,
    boundary: Literal["clamped", "natural"] = "clamped",
    end_velocities=None,
) -> Spline:
    """The C² cubic spline through ``values`` (shape ``(n, d)``) at strictly increasing
    ``knots`` (shape ``(n,)``, n >= 2).

    Args:
        knots: times, s.
        values: one row per knot (e.g. poses ``(n, 6)``, metres and radians).
        boundary: ``"clamped"`` (end velocities given, default zero) or ``"natural"``.
        end_velocities: ``(2, d)`` start and end velocities for ``"clamped"`` (default zeros).
    """
    knots, values = jnp.asarray(knots), jnp.asarray(values)
    if not jnp.issubdtype(values.dtype, jnp.floating):  # whole numbers: the default float
        values = values.astype(jnp.result_type(float))
    if not jnp.issubdtype(knots.dtype, jnp.floating):
        knots = knots.astype(values.dtype)
    _check_knots(knots, values)
    if boundary not in ("clamped", "natural"):
        raise ValueError(f"boundary: expected 'clamped' or 'natural', got {boundary!r}")
    ends = jnp.zeros((2, values.shape[1]), values.dtype)
    if end_velocities is not None:
        if boundary != "clamped":
            raise ValueError(
                "end_velocities: only with boundary='clamped' (a natural spline's "
                "ends have zero second derivative, their velocities follow)"
            )
        ends = jnp.asarray(end_velocities, values.dtype)
        if ends.shape != (2, values.shape[1]):
            raise ValueError(
                f"end_velocities: expected shape (2, {values.shape[1]}) (the start's and the "
                f"end's velocity of each of the values' columns), got {ends.shape}"
            )
    return _fit(knots, values, ends, boundary)


@partial(jax.jit, static_argnums=3)
def _fit(knots, values, ends, boundary: str) -> Spline:
    # Compiled: eagerly, a long log's every intermediate would be an array of its own.
    h = jnp.diff(knots)
    secant = jnp.diff(values, axis=0) / h[:, None]
    # Continuity of the second derivative at the interior knots (tridiagonal in the slopes):
    # h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i s_{i-1} + h_{i-1} s_i).
    one, zero = jnp.ones(1, h.dtype), jnp.zeros(1, h.dtype)
    interior_rhs = 3 * (h[1:, None] * secant[:-1] + h[:-1, None] * secant[1:])
    if boundary == "clamped":
        diag = jnp.concatenate([one, 2 * (h[:-1] + h[1:]), one])
        lower = jnp.concatenate([zero, h[1:], zero])  # lower[i] multiplies m_{i-1}
        upper = jnp.concatenate([zero, h[:-1], zero])  # upper[i] multiplies m_{i+1}
        rhs = jnp.concatenate([ends[:1], interior_rhs, ends[1:]])
    else:
        diag = jnp.concatenate([2 * one, 2 * (h[:-1] + h[1:]), 2 * one])
        lower = jnp.concatenate([zero, h[1:], one])
        upper = jnp.concatenate([one, h[:-1], zero])
        rhs = jnp.concatenate([3 * secant[:1], interior_rhs, 3 * secant[-1:]])
    slopes = jax.lax.linalg.tridiagonal_solve(lower, diag, upper, rhs)
    return Spline(knots, values, slopes)


def _check_knots(knots, values) -> None:
    if knots.ndim != 1 or knots.shape[0] < 2:
        raise ValueError(f"knots: expected shape (n,) with n >= 2, got {knots.shape}")
    if values.ndim != 2 or values.shape[0] != knots.shape[0]:
        raise ValueError(
            f"values: expected shape ({knots.shape[0]}, d) to match the knots, got {values.shape}"
        )
    if isinstance(knots, jax.core.Tracer) or isinstance(values, jax.core.Tracer):
        return
    if not (np.all(np.isfinite(np.asarray(knots))) and np.all(np.isfinite(np.asarray(values)))):
        raise ValueError("knots or values contain NaN or inf")
    steps = np.diff(np.asarray(knots))
    if np.any(steps <= 0):
        bad = int(np.flatnonzero(steps <= 0)[0])
        raise ValueError(
            f"knots: times must increase strictly; row {bad + 1} (t = {float(knots[bad + 1])}) "
            f"does not follow row {bad} (t = {float(knots[bad])})"
        )


def evaluate_spline(spline: Spline, t) -> tuple[Array, Array, Array]:
    """Value, first and second derivative of the spline at one time ``t``.

    Outside ``[knots[0], knots[-1]]`` the end cubic is extended.
    """
    knots, y, m = spline
    t = jnp.asarray(t, knots.dtype)
    k = jnp.clip(jnp.searchsorted(knots, t, side="right") - 1, 0, knots.shape[0] - 2)
    h = knots[k + 1] - knots[k]
    s = (t - knots[k]) / h
    y0, y1, m0, m1 = y[k], y[k + 1], m[k] * h, m[k + 1] * h
    s2, s3 = s * s, s * s * s
    value = (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * m0
        + (3 * s2 - 2 * s3) * y1
        + (s3 - s2) * m1
    )
    d1 = (
        (6 * s2 - 6 * s) * y0
        + (3 * s2 - 4 * s + 1) * m0
        + (6 * s - 6 * s2) * y1
        + (3 * s2 - 2 * s) * m1
    )
    d2 = (12 * s - 6) * y0 + (6 * s - 4) * m0 + (6 - 12 * s) * y1 + (6 * s - 2) * m1
    return value, d1 / h, d2 / (h * h)


def sample_spline(spline: Spline, times) -> tuple[Array, Array, Array]:
    """[`evaluate_spline`][gsp_jax.evaluate_spline] at many times ``(N,)``.

    Returns:
        values, velocities and accelerations, each ``(N, d)``.
    """
    return _sample(spline, jnp.asarray(times, spline.knots.dtype))


@jax.jit
def _sample(spline: Spline, times):
    return jax.vmap(evaluate_spline, (None, 0))(spline, times)


def dense_times(spline: Spline, samples_per_interval: int = 50) -> Array:
    """Times covering every knot interval with ``samples_per_interval`` steps, knots included.

    Raises ``ValueError`` unless ``samples_per_interval`` is an integer >= 1: with 0 or fewer
    only the last knot would be returned and a dense check would pass unseen trouble.
    """
    n = check_count("samples_per_interval", samples_per_interval)
    knots = jnp.asarray(spline.knots)
    return dense_time_range(knots, n, 0, dense_count(knots.shape[0], n))


def dense_count(knot_count: int, samples_per_interval: int) -> int:
    """How many times [`dense_times`][gsp_jax.dense_times] gives for ``knot_count`` knots."""
    return (knot_count - 1) * samples_per_interval + 1


@partial(jax.jit, static_argnums=(1, 3))
def dense_time_range(knots, samples_per_interval: int, start, size: int) -> Array:
    """Dense times ``start .. start + size - 1`` of [`dense_times`][gsp_jax.dense_times]
    (``start`` traced: one program for every chunk of a long log's), computed from the knots
    rather than cut from the whole, which a long log need never hold."""
    return _dense_time(knots, samples_per_interval, start + jnp.arange(size))


def dense_times_at(knots, samples_per_interval: int, indices) -> np.ndarray:
    """The dense times of [`dense_times`][gsp_jax.dense_times] at ``indices`` (integers in
    ``0 .. count - 1``, any shape), the same numbers as the whole array's there; NumPy. One
    call padded to a power of two: a program per few sizes, not per count of indices."""
    indices = np.asarray(indices, int)
    flat = indices.ravel()
    padded = np.zeros(1 << max(flat.size - 1, 0).bit_length(), int)
    padded[: flat.size] = flat
    times = np.asarray(_dense_times_at(knots, samples_per_interval, padded))
    return times[: flat.size].reshape(indices.shape)


@partial(jax.jit, static_argnums=1)
def _dense_times_at(knots, samples_per_interval: int, indices) -> Array:
    return _dense_time(knots, samples_per_interval, jnp.asarray(indices))


def _dense_time(knots, n: int, i):
    # Dense time i is step i % n of interval i // n; the last is the last knot itself.
    last = knots.shape[0] - 1
    k = jnp.minimum(i // n, last - 1)
    frac = (i - k * n).astype(knots.dtype) / n
    t = knots[k] + (knots[k + 1] - knots[k]) * frac
    return jnp.where(i >= last * n, knots[last], t)


def paper_track(duration: float = 5.0, dtype=None) -> Spline:
    """The paper's six track points (Table 1) at equal times over ``duration`` seconds, rest to
    rest (clamped). The paper gives no times; this is a built-in example, not its motion."""
    poses = paper_poses(dtype)
    return fit_spline(jnp.linspace(0.0, duration, 6, dtype=poses.dtype), poses)
