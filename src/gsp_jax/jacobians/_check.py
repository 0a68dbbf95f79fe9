"""Cross-checking hand-derived Jacobians against autodiff (the library's third use), and naming
the convention a hand Jacobian is written in and the slips it makes."""

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..kinematics._kinematics import (
    characteristic_length,
    leg_vectors_pose,
    sample_poses,
    split_pose,
)
from ..platform._platform import Platform
from ..poses._parametrisations import Parametrisation, pose_size
from ..reach._home import home_pose
from ._reference import JACOBIAN_CONVENTIONS, check_convention, reference_jacobian


@dataclass(frozen=True)
class JacobianCheckReport:
    """What [`check_jacobian`][gsp_jax.check_jacobian] found over the samples.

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
        convention: the reference convention compared with (the best match when several were
            tried; see [`JACOBIAN_CONVENTIONS`][gsp_jax.JACOBIAN_CONVENTIONS]), None for an explicit
            reference.
        slip: the named slip that explains the hand Jacobian best (``"transposed"``, ...), or
            None.
        diagnosis: one line, e.g. ``"matches 'world' except entry (2, 4): sign"``.
        evaluation: ``"vmapped"`` (the hand function traced once for all samples) or
            ``"looped"`` (called sample by sample: it is NumPy code or does not trace).
        ambiguous: the conventions the hand Jacobian matches equally well at these samples
            (e.g. ``('world', 'body')`` at poses of the home orientation, where the two frames
            coincide): the
            samples cannot tell which it is written in, and the check does not pass; empty
            otherwise.
        nonfinite: indices of the samples where the hand Jacobian or the sample itself has
            NaN or inf; they fail, and the convention is judged on the others.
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
    convention: str | None = None
    slip: str | None = None
    diagnosis: str = ""
    evaluation: str = "looped"
    ambiguous: tuple[str, ...] = ()
    nonfinite: tuple[int, ...] = ()

    @property
    def failing_entries(self) -> list[tuple[int, ...]]:
        """Entries whose error exceeds ``atol + rtol`` times the largest Jacobian entry seen."""
        bound = self.atol + self.rtol * self.scale
        return [tuple(int(i) for i in ix) for ix in np.argwhere(self.entry_error > bound)]

    def __str__(self) -> str:
        verdict = "PASSED" if self.passed else "FAILED"
        against = "" if self.convention is None else f" against {self.convention!r}"
        lines = [
            f"Jacobian check {verdict}{against} over {self.num_samples} samples "
            f"(rtol={self.rtol:g}, atol={self.atol:g})",
        ]
        if self.diagnosis:
            lines.append(f"  {self.diagnosis}")
        lines += [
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
        if self.failing_entries:
            lines.append("  (* entries beyond tolerance)")
        return "\n".join(lines)


def _evaluate(fn: Callable, samples: np.ndarray, name: str) -> tuple[np.ndarray, str]:
    """``fn`` over all samples: one vmapped, jitted call if ``fn`` traces, else sample by
    sample (NumPy code); float64 NumPy out."""
    try:
        values = np.asarray(jax.jit(jax.vmap(fn))(samples), dtype=float)
        return values, "vmapped"
    except Exception:  # noqa: BLE001 - any failure to trace means: call it as plain code
        pass
    values = []
    for i, x in enumerate(samples):
        value = np.asarray(jax.device_get(fn(x)), dtype=float)
        if values and value.shape != values[0].shape:
            raise ValueError(
                f"{name} gave shape {value.shape} at sample {i} but {values[0].shape} before"
            )
        values.append(value)
    return np.stack(values), "looped"


def _nonfinite(hand, samples) -> tuple[int, ...]:
    """Indices of the samples where the hand Jacobian or the sample has NaN or inf."""
    bad = ~np.isfinite(hand).reshape(len(hand), -1).all(axis=1)
    bad |= ~np.isfinite(samples).reshape(len(samples), -1).all(axis=1)
    return tuple(int(i) for i in np.flatnonzero(bad))


def _report(hand, auto, samples, rtol, atol, **named) -> JacobianCheckReport:
    """The report of ``hand`` against ``auto``, both ``(N, ...)``; a non-finite value fails
    its sample (an infinite error) rather than being skipped or crashing."""
    abs_err = np.nan_to_num(np.abs(hand - auto), nan=np.inf)
    scale = np.abs(auto).reshape(len(samples), -1).max(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        per_sample = abs_err.reshape(len(samples), -1).max(axis=1)
        rel = np.where(scale > 0, per_sample / np.where(scale > 0, scale, 1.0), per_sample)
    rel = np.where(np.isnan(rel), np.inf, rel)
    worst = int(np.argmax(rel))
    worst_entry = np.unravel_index(np.argmax(abs_err[worst]), abs_err.shape[1:])
    if "nonfinite" not in named:  # the platform form found them already
        named["nonfinite"] = _nonfinite(hand, samples)
    passed = bool(np.all(per_sample <= atol + rtol * scale)) and not named.get("ambiguous")
    return JacobianCheckReport(
        max_abs_error=float(np.max(abs_err)),
        max_rel_error=float(rel[worst]),
        worst_index=worst,
        worst_sample=samples[worst],
        worst_entry=tuple(int(i) for i in worst_entry),
        entry_error=abs_err.max(axis=0),
        passed=passed,
        scale=float(np.nanmax(scale, initial=0.0)),
        rtol=rtol,
        atol=atol,
        num_samples=len(samples),
        **named,
    )


def check_jacobian(
    hand_fn: Callable,
    reference,
    samples=None,
    convention: str | None = "auto",
    *,
    parametrisation: Parametrisation = "zxz",
    point=None,
    rtol: float = 1e-8,
    atol: float = 0.0,
) -> JacobianCheckReport:
    """Compare a hand-derived Jacobian with autodiff over sampled poses, and say how it differs.

    Two forms:

    * ``check_jacobian(hand, platform, poses, convention="auto")``: ``hand(rho) -> J`` at one
      pose (NumPy or JAX code). Against [`reference_jacobian`][gsp_jax.reference_jacobian]'s
      ``convention`` (see [`JACOBIAN_CONVENTIONS`][gsp_jax.JACOBIAN_CONVENTIONS]), or with
      ``"auto"`` every convention of the hand Jacobian's shape; the report's ``convention`` names
      the best match. The slips engineers make are recognised by name: a transposed matrix, the v
      and ω blocks swapped, ω in the other frame, ``R b_i`` written as ``b_i``, rows scaled by
      ``2q`` or ``1/(2q)``, and signs of single entries or whole columns: ``report.diagnosis`` reads
      e.g. ``"matches 'world' except entry (2, 4): sign"``.
    * ``check_jacobian(hand, auto, samples)``: ``auto(x) -> J`` an explicit reference (e.g.
      ``jax.jacfwd(f)``) over any samples.

    Either function is evaluated over all samples in one vmapped call where it traces, sample
    by sample otherwise.

    Args:
        hand_fn: ``x -> J`` for one sample.
        reference: a [`Platform`][gsp_jax.Platform], or the reference function ``x -> J``.
        samples: poses ``(N, m)`` (or one pose ``(m,)``; m entries in ``parametrisation``),
            or for an explicit reference any ``(N, ...)``. Left out (platform form), 32 poses
            drawn around the home pose (`home_pose`), tilted up to 0.3 rad per angle and moved
            up to a tenth of the platform's size, so that every convention is told apart.
        convention: ``"auto"`` or one of the conventions (platform form only).
        parametrisation: how the poses write the orientation (platform form).
        point: platform-frame point whose velocity the twist conventions take (default P).
        rtol, atol: a sample passes when ``max|hand - auto| <= atol + rtol * max|auto|``.

    Returns:
        a [`JacobianCheckReport`][gsp_jax.JacobianCheckReport]; ``print`` it for a readable summary.

    Example, the classic hand Jacobian with one sign slip::

        report = check_jacobian(my_jacobian, platform, poses)
        report.convention          # 'world'
        report.diagnosis           # "matches 'world' except entry (2, 4): sign"
        report.failing_entries     # [(2, 4)]
    """
    if isinstance(reference, Platform):
        if samples is None:
            samples = _drawn_poses(reference, parametrisation)
        return _check_against_platform(
            hand_fn, reference, samples, convention, parametrisation, point, rtol, atol
        )
    if convention != "auto" or parametrisation != "zxz" or point is not None:
        raise ValueError(
            "convention, parametrisation, point: only with a platform as the reference "
            "(check_jacobian(hand, platform, poses, ...)); an explicit reference function is "
            "compared as it is"
        )
    if samples is None:
        raise ValueError("samples: required with an explicit reference function")
    samples = np.asarray(samples)
    if samples.ndim < 1 or samples.shape[0] == 0:
        raise ValueError(f"samples: expected a non-empty batch (N, ...), got shape {samples.shape}")
    hand, how = _evaluate(hand_fn, samples, "hand_fn")
    auto, _ = _evaluate(reference, samples, "reference")
    if hand.shape != auto.shape:
        raise ValueError(
            f"hand_fn gave shape {hand.shape[1:]} but the reference gave {auto.shape[1:]}"
        )
    return _report(hand, auto, samples, rtol, atol, evaluation=how)


def _drawn_poses(platform: Platform, parametrisation) -> np.ndarray:
    """The default samples: tilted and moved poses around home, reproducible (key 0)."""
    try:
        home = home_pose(platform, parametrisation)
    except ValueError as err:
        raise ValueError(f"samples: none given, and none can be drawn around home: {err}") from None
    size = float(characteristic_length(platform))
    key = jax.random.key(0)
    poses = sample_poses(
        key, 32, home, translation=0.1 * size, rotation=0.3, parametrisation=parametrisation
    )
    return np.asarray(poses)


@partial(jax.jit, static_argnames="parametrisation")
def _references(platform, poses, point, parametrisation):
    """Every convention's reference at every pose, and what the slips need: ``q`` and
    ``b_i × u_i`` (the platform-frame anchors crossed with the world-frame unit legs)."""

    def at(rho):
        refs = {
            c: reference_jacobian(platform, rho, c, parametrisation=parametrisation, point=point)
            for c in JACOBIAN_CONVENTIONS
        }
        p_world, R = split_pose(rho, parametrisation)
        legs = leg_vectors_pose(platform, p_world, R)
        q = jnp.linalg.norm(legs, axis=-1)
        b_cross_u = jnp.cross(platform.platform_anchors, legs / q[:, None])
        return refs, q, b_cross_u

    return jax.vmap(at)(poses)


#: The slips a hand Jacobian of a row convention is checked for, in the order preferred on a tie.
_SLIPS = (
    "transposed",
    "v and ω blocks swapped",
    "rows scaled by 2q",
    "rows scaled by 1/(2q)",
    "R b_i written as b_i",
)


def _slipped(slip, J, q, b_cross_u, convention):
    """The reference ``J`` ``(N, 6, 6)`` with ``slip`` made, or None where it does not apply."""
    if slip == "transposed":
        return np.swapaxes(J, 1, 2)
    if slip == "v and ω blocks swapped":
        return np.concatenate([J[..., 3:], J[..., :3]], axis=-1)
    if slip == "rows scaled by 2q":
        return J * (2 * q)[..., None]
    if slip == "rows scaled by 1/(2q)":
        return J / (2 * q)[..., None]
    if slip == "R b_i written as b_i" and convention in ("world", "world-psi"):
        scale = 2 * q[..., None] if convention == "world-psi" else 1.0
        return np.concatenate([J[..., :3], scale * b_cross_u], axis=-1)
    return None


def _other_frame(convention: str) -> str:
    return convention.replace("world", "BODY").replace("body", "world").replace("BODY", "body")


def _candidates(refs, q, b_cross_u, hand_shape, convention):
    """``(convention, slip, matrix)`` for each reference the hand Jacobian could be."""
    names = JACOBIAN_CONVENTIONS if convention == "auto" else (convention,)
    out = []
    for name in names:
        J = refs[name]
        if J.shape[1:] != hand_shape:
            continue
        out.append((name, None, J))
        if name.startswith("pose") or name.startswith("forward"):
            continue
        for slip in _SLIPS:
            slipped = _slipped(slip, J, q, b_cross_u, name)
            if slipped is not None:
                out.append((name, slip, slipped))
        if convention != "auto":  # ω in the frame the caller did not name
            other = _other_frame(name)
            frame = "platform" if "body" in other else "world"
            out.append((name, f"ω in the {frame} frame ({other!r})", refs[other]))
    return out


def _score(hand, J, rtol, atol) -> tuple[float, np.ndarray, np.ndarray]:
    """``(score, matches, sign_matches)``: entries matching over every sample, and entries
    matching with the opposite sign (half a point each)."""
    bound = atol + rtol * np.max(np.abs(J))
    matches = np.max(np.abs(hand - J), axis=0) <= bound
    signs = ~matches & (np.max(np.abs(hand + J), axis=0) <= bound)
    return matches.sum() + 0.5 * signs.sum(), matches, signs


def _entries(mask: np.ndarray) -> list[tuple[int, int]]:
    return [(int(i), int(j)) for i, j in np.argwhere(mask)]


def _describe(name, slip, matches, signs) -> str:
    what = f"matches {name!r}" + ("" if slip is None else f" with a slip: {slip}")
    if matches.all():
        return what
    parts = []
    rows, cols = matches.shape
    whole_columns = [j for j in range(cols) if signs[:, j].all()]
    for j in whole_columns:
        parts.append(f"column {j}: sign")
    single = signs.copy()
    single[:, whole_columns] = False
    listed = _entries(single)
    if listed:
        word = "entry" if len(listed) == 1 else "entries"
        parts.append(f"{word} {', '.join(map(str, listed))}: sign")
    other = _entries(~matches & ~signs)
    if other:
        word = "entry" if len(other) == 1 else "entries"
        shown = ", ".join(map(str, other[:8])) + (", …" if len(other) > 8 else "")
        parts.append(f"{word} {shown}: differ")
    return f"{what} except {'; '.join(parts)}"


def _check_against_platform(
    hand_fn, platform, poses, convention, parametrisation, point, rtol, atol
):
    if convention != "auto":
        check_convention(convention)
    size = pose_size(parametrisation)
    poses = np.asarray(poses, dtype=np.asarray(platform.base_anchors).dtype)
    if poses.ndim == 1:
        poses = poses[None]
    if poses.ndim != 2 or poses.shape[-1] != size or len(poses) == 0:
        raise ValueError(
            f"poses: expected one pose ({size},) or a batch (N, {size}) in {parametrisation!r}, "
            f"got shape {poses.shape}"
        )
    hand, how = _evaluate(hand_fn, poses, "hand_fn")
    if hand.ndim != 3 or hand.shape[1] != 6:
        raise ValueError(f"hand_fn: expected a (6, 6) or (6, {size}) matrix, got {hand.shape[1:]}")
    point = np.zeros(3, poses.dtype) if point is None else np.asarray(point, poses.dtype)
    if point.shape != (3,):
        raise ValueError(f"point: expected shape (3,), got {point.shape}")
    refs, q, b_cross_u = jax.device_get(_references(platform, poses, point, parametrisation))
    candidates = _candidates(refs, q, b_cross_u, hand.shape[1:], convention)
    if not candidates:
        raise ValueError(
            f"hand_fn: a {hand.shape[1:]} matrix fits no convention {convention!r} "
            f"(twist conventions are (6, 6); 'pose' ones (6, {size}))"
        )
    nonfinite = _nonfinite(hand, poses)
    if len(nonfinite) == len(poses):  # nothing to judge a convention on: none is named
        first = candidates[0][0]
        diagnosis = f"no sample is finite (hand Jacobian or pose NaN or inf at all {len(poses)})"
        name = None if convention == "auto" else first
        named = dict(convention=name, diagnosis=diagnosis, evaluation=how, nonfinite=nonfinite)
        return _report(hand, refs[first], poses, rtol, atol, **named)
    # Judge the convention on the finite samples; they fail by index in the report.
    keep = np.setdiff1d(np.arange(len(poses)), nonfinite)
    scored = [_score(hand[keep], J[keep], rtol, atol) for _, _, J in candidates]
    # The best: most entries explained; on a tie no slip, then the order of the candidates.
    best = max(
        range(len(candidates)),
        key=lambda k: (scored[k][0], candidates[k][1] is None, -k),
    )
    _, matches, signs = scored[best]
    name, slip, _ = candidates[best]
    ambiguous = _ambiguous(candidates, scored, scored[best][0], convention)
    if not matches.any() and not signs.any():
        diagnosis = f"matches no known convention (nearest {name!r})"
        slip = None
    elif ambiguous:
        rest = _describe(name, slip, matches, signs)[len(f"matches {name!r}") :]
        diagnosis = (
            f"ambiguous between {' and '.join(map(repr, ambiguous))}{rest}; these poses do not "
            "tell them apart (at the home orientation the platform and world frames coincide): "
            "sample turned and tilted poses (gsp_jax.sample_poses, or leave samples out for "
            "drawn ones)"
        )
        if convention == "auto":
            name = None
    else:
        diagnosis = _describe(name, slip, matches, signs)
    if nonfinite:
        shown = ", ".join(map(str, nonfinite[:8])) + (", …" if len(nonfinite) > 8 else "")
        diagnosis += f"; sample(s) {shown} not finite (NaN or inf in the hand Jacobian or pose)"
    named = dict(
        convention=name,
        slip=slip,
        diagnosis=diagnosis,
        evaluation=how,
        ambiguous=ambiguous,
        nonfinite=nonfinite,
    )
    return _report(hand, refs[name or ambiguous[0]], poses, rtol, atol, **named)


def _ambiguous(candidates, scored, top, convention) -> tuple[str, ...]:
    """The conventions matching as well as the best where the samples cannot tell them apart:
    other conventions as written (not their slips, some of which are conventions too: rows by
    2q), or with a named convention the same matrix in the other frame; () if one stands
    out."""
    tied = [
        c
        for (c, slip, _), (score, _, _) in zip(candidates, scored, strict=True)
        if score == top and (slip is None or (convention != "auto" and slip.startswith("ω in")))
    ]
    if convention != "auto" and len(tied) > 1:
        return (convention, _other_frame(convention))
    return tuple(dict.fromkeys(tied)) if len(set(tied)) > 1 else ()
