"""Cross-checking hand-derived Jacobians against autodiff (the library's third use)."""

from collections.abc import Callable
from dataclasses import dataclass

import jax
import numpy as np


@dataclass(frozen=True)
class JacobianCheckReport:
    """What :func:`check_jacobian` found over the samples.

    Attributes:
        max_abs_error: largest ``|hand - auto|`` over all samples and entries.
        max_rel_error: largest ``max|hand - auto| / max|auto|`` of one sample (normwise, so
            zero entries do not blow it up).
        worst_index: index of the sample with the largest relative error.
        worst_sample: that sample (e.g. a pose).
        worst_entry: ``(row, column)`` of the largest error in that sample.
        entry_error: per-entry error map, the largest ``|hand - auto|`` of each entry over all
            samples, shape of the Jacobian.
        passed: every sample within ``atol + rtol * max|auto|``.
        scale: the largest ``|auto|`` entry over all samples.
        rtol, atol: the tolerances used.
        num_samples: how many samples were evaluated.
    """

    max_abs_error: float
    max_rel_error: float
    worst_index: int
    worst_sample: np.ndarray
    worst_entry: tuple[int, ...]
    entry_error: np.ndarray
    passed: bool
    scale: float
    rtol: float
    atol: float
    num_samples: int

    @property
    def failing_entries(self) -> list[tuple[int, ...]]:
        """Entries whose error exceeds ``atol + rtol`` times the largest Jacobian entry seen."""
        bound = self.atol + self.rtol * self.scale
        return [tuple(int(i) for i in ix) for ix in np.argwhere(self.entry_error > bound)]

    def __str__(self) -> str:
        verdict = "PASSED" if self.passed else "FAILED"
        lines = [
            f"Jacobian check {verdict} over {self.num_samples} samples "
            f"(rtol={self.rtol:g}, atol={self.atol:g})",
            f"  max abs error {self.max_abs_error:.3e}, max rel error {self.max_rel_error:.3e}",
            f"  worst sample #{self.worst_index}: "
            f"{np.array2string(self.worst_sample, precision=4)}",
            f"  worst entry {self.worst_entry}",
            "  per-entry max abs error:",
        ]
        err = self.entry_error.reshape(self.entry_error.shape[0], -1)
        bound = self.atol + self.rtol * self.scale
        for row in err:
            lines.append("   " + " ".join(f"{e:9.1e}{'*' if e > bound else ' '}" for e in row))
        marked = self.failing_entries
        if marked:
            lines.append("  (* entries beyond tolerance)")
        return "\n".join(lines)


def check_jacobian(
    hand_fn: Callable,
    auto_fn: Callable,
    samples,
    *,
    rtol: float = 1e-8,
    atol: float = 0.0,
) -> JacobianCheckReport:
    """Compare a hand-derived Jacobian with a reference (autodiff) one over sampled points.

    Args:
        hand_fn: ``x -> J`` for one sample; NumPy or JAX code.
        auto_fn: ``x -> J`` of the same shape, e.g. ``lambda rho: twist_jacobian(platform, rho)``
            or ``jax.jacfwd(f)``.
        samples: array of shape ``(N, ...)``, one sample per row (e.g. poses from
            :func:`gsp_jax.sample_poses`).
        rtol, atol: a sample passes when ``max|hand - auto| <= atol + rtol * max|auto|``.

    Returns:
        a :class:`JacobianCheckReport`; ``print`` it for a readable summary.

    Example, a hand Jacobian with a wrong sign in one entry::

        report = check_jacobian(lambda x: wrong(x), jax.jacfwd(f), samples)
        print(report)              # the per-entry map stars the wrong entry
        report.failing_entries     # [(2, 1)]
    """
    samples = np.asarray(samples)
    if samples.ndim < 1 or samples.shape[0] == 0:
        raise ValueError(f"samples: expected a non-empty batch (N, ...), got shape {samples.shape}")
    abs_err, scale = [], []
    for i, x in enumerate(samples):
        hand = np.asarray(hand_fn(x), dtype=float)
        auto = np.asarray(jax.device_get(auto_fn(x)), dtype=float)
        if hand.shape != auto.shape:
            raise ValueError(
                f"hand_fn gave shape {hand.shape} but auto_fn gave {auto.shape} at sample {i}"
            )
        abs_err.append(np.abs(hand - auto))
        scale.append(np.max(np.abs(auto)))
    abs_err, scale = np.stack(abs_err), np.asarray(scale)
    with np.errstate(invalid="ignore", divide="ignore"):
        per_sample = abs_err.reshape(len(samples), -1).max(axis=1)
        rel = np.where(scale > 0, per_sample / np.where(scale > 0, scale, 1.0), per_sample)
    rel = np.where(np.isnan(rel), np.inf, rel)
    worst = int(np.argmax(rel))
    worst_entry = np.unravel_index(np.nanargmax(abs_err[worst]), abs_err.shape[1:])
    return JacobianCheckReport(
        max_abs_error=float(np.nanmax(abs_err)),
        max_rel_error=float(rel[worst]),
        worst_index=worst,
        worst_sample=samples[worst],
        worst_entry=tuple(int(i) for i in worst_entry),
        entry_error=np.nan_to_num(abs_err, nan=np.inf).max(axis=0),
        passed=bool(np.all(per_sample <= atol + rtol * scale)),
        scale=float(np.max(scale)),
        rtol=rtol,
        atol=atol,
        num_samples=len(samples),
    )
