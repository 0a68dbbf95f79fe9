"""The report of ``gsp-jax paper``: the example of §7 recomputed and set beside the paper's
tables, as a JSON-ready dict and as text."""

from pathlib import Path

import numpy as np

from ..kinematics._kinematics import NEAR_SINGULAR_CONDITION
from ..legs._legs import Legs
from ..sweeps._sweeps import intervals
from ._example import ILLUSTRATIVE_LEGS, SINGULAR_POINT, paper_example

#: The frames, signs and readings the report's numbers rest on, printed with them.
CONVENTIONS = {
    "frames": "world: base, z up, gravity along -z; platform: fixed to the plate, origin P",
    "rotation": "R_world_platform = Rz(psi) Rx(theta) Rz(phi), radians inside",
    "forces": "Q_i: force of actuator i on the platform along A_i -> B_i, positive pushing",
    "external_wrench": "force at P in the world frame; moment about P in the world frame",
    "motion_7f": (
        "same at every point: acceleration of P (0.1, 0.01, 0.002) m/s^2 in the world frame; "
        "angular velocity (0.8, 0.16, 0.01) deg/s and angular acceleration "
        "(0.15, 0.1, 0.01) deg/s^2 in the platform frame"
    ),
    "paper_conventions": (
        "gravity omitted, and the sign of (15) evaluated with dPsi/dq = +diag(2q) as printed "
        "(the derivative of the paper's Psi is -diag(2q)): Q_paper = -Q"
    ),
    "condition_number": (
        "homogenised twist-Jacobian condition number (unit leg directions, moment arms over "
        "the RMS platform radius); near-singular above the threshold"
    ),
}

#: Table 2's anchors are printed to 3 decimals, so leg lengths agree to this, m.
TABLE2_TOLERANCE = 2.5e-4


def paper_report(out_dir, *, plot: bool, legs: Legs | None = None) -> dict:
    """The example of §7 recomputed: Table 2 (leg lengths, m), the conditioning of the six
    points, Table 3 (forces, N) under the paper's apparent conventions, under full physics and
    with legs, and the dense track between the points. Lists and numbers only (JSON-ready);
    poses in m and degrees.

    Args:
        out_dir: folder for the track plot ``paper_track.png``, written only with ``plot``.
        plot: draw the plot (``data["plot"]`` is its path, else None).
        legs: legs for the Table 3 re-run with legs (default:
            [`ILLUSTRATIVE_LEGS`][gsp_jax.ILLUSTRATIVE_LEGS]).
    """
    r = paper_example(legs=ILLUSTRATIVE_LEGS if legs is None else legs)
    variants = {}
    for name, forces in [
        ("full_physics", r.forces_full),
        ("paper_conventions", r.forces_paper_conventions),
    ]:
        variants[name] = {
            "forces": forces.tolist(),
            "relative_difference_per_point": r.table3_relative_difference(forces).tolist(),
            "overall_difference_regular_points": r.table3_overall_difference(forces),
        }
    near_singular_track = r.track_condition > NEAR_SINGULAR_CONDITION
    data = {
        "conventions": CONVENTIONS,
        "poses_deg": np.column_stack([r.poses[:, :3], np.rad2deg(r.poses[:, 3:])]).tolist(),
        "table2": {
            "ours": r.leg_lengths.tolist(),
            "paper": r.table2.tolist(),
            "max_abs_difference": r.table2_max_error,
            "tolerance": TABLE2_TOLERANCE,
        },
        "singularity": {
            "cond_dpsi_drho": r.cond_dpsi_drho.tolist(),
            "cond_twist_raw": r.cond_twist_raw.tolist(),
            "cond_twist_homogenised": r.cond_twist_homogenised.tolist(),
            "near_singular": r.near_singular.tolist(),
            "threshold": NEAR_SINGULAR_CONDITION,
            "singular_points": [int(i) + 1 for i in np.flatnonzero(r.near_singular)],
            "expected_singular_point": SINGULAR_POINT + 1,
        },
        "table3": {
            "paper": r.table3.tolist(),
            **variants,
            "full_physics_with_legs": {
                "legs": {k: np.asarray(v, float).tolist() for k, v in r.legs._asdict().items()},
                "legs_source": "illustrative, not from the paper" if legs is None else "file",
                "forces": r.forces_with_legs.tolist(),
                "change_vs_legless_per_point": r.legs_change.tolist(),
            },
        },
        "track": {
            "max_condition_number": float(r.track_condition.max()),
            "max_abs_force": float(np.abs(r.track_forces).max()),
            "near_singular_fraction": float(np.mean(near_singular_track)),
            "near_singular_stretches": intervals(r.track_s, near_singular_track),
        },
        "plot": None,
    }
    if plot:
        from .. import plotting

        fig = plotting.plot_forces_and_condition(
            r.track_s,
            r.track_forces,
            r.track_condition,
            xlabel="track parameter (1-6 = Table 1 points)",
            marks=np.arange(1, 7),
            title="Paper §7 track, full physics: forces and condition number",
        )
        data["plot"] = str(plotting.save(fig, Path(out_dir) / "paper_track.png"))
    return data


def _row(label, values, fmt="{:>11.4f}"):
    return f"  {label:<10}" + "".join(fmt.format(v) for v in values)


def _force_fmt(v):
    return f"{v:>11.3e}" if abs(v) >= 1e5 else f"{v:>11.3f}"


def format_paper_report(data: dict) -> str:
    """The text of a [`paper_report`][gsp_jax.paper_report] (no trailing newline): the tables side
    by side with the paper's, their differences, and what cannot be matched and why."""
    lines = ["gsp-jax paper: the example of §7, recomputed\n", "Conventions:"]
    lines += [f"  {key}: {text}" for key, text in data["conventions"].items()]
    t2 = data["table2"]
    lines.append(
        f"\nTable 2, leg lengths [m]: ours / paper / difference (max {t2['max_abs_difference']:.2e}"
        f", tolerance {t2['tolerance']:.1e}: anchors printed to 3 decimals)"
    )
    ours, paper = np.asarray(t2["ours"]), np.asarray(t2["paper"])
    lines.append("  " + " " * 10 + "".join(f"{'point ' + str(i + 1):>11}" for i in range(6)))
    for leg in range(6):
        lines.append(_row(f"q{leg + 1} ours", ours[:, leg]))
        lines.append(_row("   paper", paper[:, leg]))
        lines.append(_row("   diff", ours[:, leg] - paper[:, leg], "{:>11.1e}"))
    s = data["singularity"]
    lines.append(f"\nConditioning (near-singular above {s['threshold']:g}):")
    lines.append(_row("dPsi/drho", s["cond_dpsi_drho"], "{:>11.3g}"))
    lines.append(_row("twist raw", s["cond_twist_raw"], "{:>11.3g}"))
    lines.append(_row("twist hom.", s["cond_twist_homogenised"], "{:>11.3g}"))
    flags = ["SINGULAR" if f else "ok" for f in s["near_singular"]]
    lines.append("  " + f"{'flag':<10}" + "".join(f"{f:>11}" for f in flags))
    t3 = data["table3"]
    paper3 = np.asarray(t3["paper"])
    for name, title in [
        ("paper_conventions", "paper's apparent conventions (gravity off, Q_paper = -Q)"),
        ("full_physics", "full physics (gravity on, Q positive pushing)"),
    ]:
        v = t3[name]
        forces = np.asarray(v["forces"])
        lines.append(f"\nTable 3 [N], {title}: ours / paper")
        for leg in range(6):
            lines.append(f"  Q{leg + 1} ours  " + "".join(_force_fmt(x) for x in forces[:, leg]))
            lines.append("     paper " + "".join(_force_fmt(x) for x in paper3[:, leg]))
        lines.append(_row("rel. diff", v["relative_difference_per_point"], "{:>11.1%}"))
        lines.append(
            f"  overall over the five regular points: {v['overall_difference_regular_points']:.1%}"
        )
    w = t3["full_physics_with_legs"]
    legs = w["legs"]
    lines.append(
        f"\nTable 3 [N], full physics with legs ({w['legs_source']}: cylinder "
        f"{np.max(legs['m1']):g} kg, piston {np.max(legs['m2']):g} kg; P at rest, the paper gives "
        "no velocity): with legs / without"
    )
    with_legs = np.asarray(w["forces"])
    full = np.asarray(t3["full_physics"]["forces"])
    for leg in range(6):
        lines.append(f"  Q{leg + 1} legs  " + "".join(_force_fmt(x) for x in with_legs[:, leg]))
        lines.append("     none  " + "".join(_force_fmt(x) for x in full[:, leg]))
    lines.append(_row("change", w["change_vs_legless_per_point"], "{:>11.0%}"))
    lines.append("  (change: max |Q_legs - Q| over the legs, relative to max |Q| without legs)")
    lines.append(
        "\nTable 3 cannot be matched exactly: its forces (a few N) only fit with the platform's "
        "147 N weight left out, and then with the opposite sign to the pushing-positive Q; "
        "the remaining difference (above) is not removed by any plausible choice of frames. "
        "Point 4 lies on a singularity: its forces are set by the condition number, not by the "
        "load, and are not physical."
    )
    track = data["track"]
    lines.append(
        f"\nDense track (1,001 poses): max condition number {track['max_condition_number']:.3g}, "
        f"max |Q| {track['max_abs_force']:.3g} N, near-singular on "
        f"{track['near_singular_fraction']:.1%} of it, at track parameter "
        + ", ".join(f"{a:.3f}-{b:.3f}" for a, b in track["near_singular_stretches"])
    )
    if data["plot"]:
        lines.append(f"Plot: {data['plot']}")
    return "\n".join(lines)
