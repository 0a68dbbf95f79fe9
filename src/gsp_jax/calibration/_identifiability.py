"""Identifiability: the gauge fixed by convention, observability indices, and the
parameter directions a pose set leaves unseen, described in words."""

import numpy as np

from ..platform._platform import Platform


def _orthonormal_complement(modes: np.ndarray, size: int) -> np.ndarray:
    """An orthonormal basis ``(size, size - k)`` of the vectors orthogonal to ``modes``
    ``(size, k)``."""
    q, _ = np.linalg.qr(np.column_stack([modes, np.eye(size)]))
    return q[:, modes.shape[1] : size]


def _rigid_modes(points: np.ndarray, centre: np.ndarray, *, translations: bool) -> np.ndarray:
    """Infinitesimal rigid motions of six points, ``(18, 3 or 6)``: turns about ``centre``
    (and translations)."""
    arms = points - centre
    modes = [np.cross(np.eye(3)[k], arms).ravel() for k in range(3)]
    if translations:
        modes += [np.tile(np.eye(3)[k], 6) for k in range(3)]
    return np.column_stack(modes)


def gauge_basis(nominal: Platform, kind: str, instrument: bool, target_platform) -> tuple:
    """``(G, fixed)``: an orthonormal basis ``(n, n_free)`` of the parameters the data can
    see (theta = G z), and descriptions of the combinations fixed by convention."""
    n = 48 if instrument else 42
    blocks = [np.eye(18), np.eye(18), np.eye(n - 36)]
    fixed = []
    if instrument:
        A = np.asarray(nominal.base_anchors, float)
        blocks[0] = _orthonormal_complement(_rigid_modes(A, A.mean(0), translations=True), 18)
        fixed.append("the base anchors' net shift and turn (they move with the instrument)")
    if kind == "position":
        B = np.asarray(nominal.platform_anchors, float)
        modes = _rigid_modes(B, np.asarray(target_platform, float), translations=False)
        blocks[1] = _orthonormal_complement(modes, 18)
        fixed.append("the platform anchors' net turn about the target (the orientation is unseen)")
    rows = sum(b.shape[0] for b in blocks)
    G = np.zeros((rows, sum(b.shape[1] for b in blocks)))
    r = c = 0
    for b in blocks:
        G[r : r + b.shape[0], c : c + b.shape[1]] = b
        r, c = r + b.shape[0], c + b.shape[1]
    return G, tuple(fixed)


def observability_indices(singular_values, num_residuals: int) -> dict[str, float]:
    """The [`OBSERVABILITY_INDICES`][gsp_jax.OBSERVABILITY_INDICES] of singular values (m
    residuals), as floats."""
    s = np.sort(np.asarray(singular_values, float))[::-1]
    with np.errstate(divide="ignore"):
        log_s = np.log(s)
        return {
            "determinant": float(np.exp(np.mean(log_s)) / np.sqrt(num_residuals)),
            "inverse_condition": float(s[-1] / s[0]),
            "min_singular_value": float(s[-1]),
            "noise_amplification": float(s[-1] ** 2 / s[0]),
            "inverse_sum": float(1 / np.sum(1 / s)),
        }


def sparse_basis(directions: np.ndarray) -> np.ndarray:
    """Another basis of the span of ``directions`` ``(n, k)``, each vector with one pivot
    parameter its own (reduced row echelon form, pivots by QR with column pivoting), unit
    length: combinations that name few parameters, which a singular-vector basis mixes."""
    import scipy.linalg  # here: only a pose set that misses parameters needs it

    if directions.shape[1] == 0:
        return directions
    _, _, pivots = scipy.linalg.qr(directions.T, pivoting=True)
    rows = np.linalg.solve(directions.T[:, pivots[: directions.shape[1]]], directions.T)
    rows[np.abs(rows) < 1e-12] = 0.0
    return (rows / np.linalg.norm(rows, axis=1, keepdims=True)).T


def describe_direction(vector: np.ndarray, names, share: float = 0.2) -> str:
    """A parameter combination in words: its components of at least ``share`` of the
    largest, e.g. ``0.71 A1.x - 0.71 B1.x``."""
    v = vector / np.linalg.norm(vector)
    v = v * np.sign(v[np.argmax(np.abs(v))])
    picked = np.flatnonzero(np.abs(v) >= share * np.max(np.abs(v)))
    picked = picked[np.argsort(-np.abs(v[picked]))]
    terms = [f"{'-' if v[j] < 0 else '+'} {abs(v[j]):.2f} {names[j]}" for j in picked]
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else text
