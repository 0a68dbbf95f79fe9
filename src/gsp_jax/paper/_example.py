"""The paper's example (§7): its printed tables, our reading of its motion, and the comparison.

Reading of §7f (the paper does not state frames): at every track point the platform origin
accelerates by (0.1, 0.01, 0.002) m/s² in the world frame, and turns with angular velocity
(0.8, 0.16, 0.01) deg/s and angular acceleration (0.15, 0.1, 0.01) deg/s² in the platform
frame (the frame of its eqs. (4)-(5)); the working force (0.5, 0.25, -0.75) N acts at P in the
world frame and the moment (0.5, 1, 1.25) N m is about P in the world frame. The same motion
holds at every point: the six points are not joined by a consistent trajectory.
"""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from .._batching._programs import call_program
from ..forces._forces import actuator_forces_twist
from ..forces._loads import STANDARD_GRAVITY
from ..kinematics._kinematics import jacobians, leg_lengths, singularity_measures
from ..legs._legs import Legs
from ..platform._platform import paper_platform, paper_poses
from ..poses._motion import RigidMotion
from ..poses._rotations import rotation_matrix

#: Table 2 as printed: leg lengths in m, rows q1..q6, columns track points 1..6.
PAPER_TABLE2 = np.array(
    [
        [2.2664, 2.5530, 3.2884, 3.6198, 4.1003, 4.6117],
        [2.6035, 3.0504, 3.9605, 4.2101, 4.7743, 5.2914],
        [2.5986, 2.9654, 3.7631, 3.9677, 4.3756, 4.7763],
        [2.5846, 2.9322, 3.5634, 3.7983, 4.1697, 4.5303],
        [2.2393, 2.3956, 2.6738, 3.1315, 3.3431, 3.6687],
        [2.0335, 2.0585, 2.1544, 2.6063, 2.7686, 3.0855],
    ]
)

#: Table 3 as printed: actuator forces in N, rows Q1..Q6, columns track points 1..6.
PAPER_TABLE3 = np.array(
    [
        [-1.832, -2.760, 12.306, 4.58e7, 10.507, 5.258],
        [0.057, 1.082, -13.461, -4.26e7, -12.351, -7.239],
        [3.943, 4.478, -4.062, -2.49e7, -0.546, 2.234],
        [-3.822, -4.945, 9.763, 3.85e7, 4.538, -0.069],
        [-0.867, -0.874, 3.758, 2.34e7, 6.022, 3.860],
        [1.640, 2.133, -9.906, -4.09e7, -9.394, -5.173],
    ]
)

ACCELERATION_WORLD = np.array([0.1, 0.01, 0.002])
OMEGA_BODY = np.deg2rad([0.8, 0.16, 0.01])
EPSILON_BODY = np.deg2rad([0.15, 0.1, 0.01])
PAPER_EXTERNAL_WRENCH = np.array([0.5, 0.25, -0.75, 0.5, 1.0, 1.25])

SINGULAR_POINT = 3  # point 4, zero-based

#: Plausible legs for the paper's 15 kg plate and its 2-5 m legs (the paper gives none and
#: neglects them): an 8 kg cylinder and a 4 kg piston, inertias of slender rods 1.2 m and 1.5 m
#: long, centres of mass at their middles.
ILLUSTRATIVE_LEGS = Legs(
    m1=8.0,
    e1=0.6,
    i1_perp=8.0 * 1.2**2 / 12,
    i1_axial=0.004,
    m2=4.0,
    e2=0.75,
    i2_perp=4.0 * 1.5**2 / 12,
    i2_axial=0.001,
)


@dataclass(frozen=True)
class PaperExample:
    """Everything ``gsp-jax paper`` reports; arrays are NumPy, indexed [point, leg]."""

    poses: np.ndarray
    leg_lengths: np.ndarray
    table2: np.ndarray
    cond_dpsi_drho: np.ndarray
    cond_twist_raw: np.ndarray
    cond_twist_homogenised: np.ndarray
    near_singular: np.ndarray
    forces_full: np.ndarray
    forces_paper_conventions: np.ndarray
    legs: Legs
    forces_with_legs: np.ndarray
    table3: np.ndarray
    track_s: np.ndarray
    track_forces: np.ndarray
    track_condition: np.ndarray

    @property
    def table2_max_error(self) -> float:
        return float(np.max(np.abs(self.leg_lengths - self.table2)))

    def table3_relative_difference(self, forces: np.ndarray) -> np.ndarray:
        """Per point: ``|Q - Q_table| / |Q_table|`` (Euclidean norms over the six legs)."""
        return np.linalg.norm(forces - self.table3, axis=1) / np.linalg.norm(self.table3, axis=1)

    def table3_overall_difference(self, forces: np.ndarray) -> float:
        """``|Q - Q_table| / |Q_table|`` over the five regular points together."""
        regular = np.arange(6) != SINGULAR_POINT
        diff = forces[regular] - self.table3[regular]
        return float(np.linalg.norm(diff) / np.linalg.norm(self.table3[regular]))

    @property
    def legs_change(self) -> np.ndarray:
        """Per point: ``max_i |Q_legs - Q| / max_i |Q|``, full physics with and without the
        legs."""
        change = np.abs(self.forces_with_legs - self.forces_full).max(axis=1)
        return change / np.abs(self.forces_full).max(axis=1)


def paper_motion(rho) -> RigidMotion:
    """The motion of §7f at the Z-X-Z pose ``rho`` (m, rad), the same at every track point:
    P's acceleration in the world frame (m/s²), the plate's angular velocity and acceleration
    in the platform frame (rad/s, rad/s², given in degrees by the paper), P at rest (the paper
    gives no velocity; only the legs' inertia would feel one). The frames are this project's
    reading: the paper does not state them."""
    rho = jnp.asarray(rho)
    dtype = rho.dtype
    return RigidMotion(
        position=rho[:3],
        rotation=rotation_matrix(rho[3:]),
        velocity=jnp.zeros(3, dtype),
        acceleration=jnp.asarray(ACCELERATION_WORLD, dtype),
        omega_body=jnp.asarray(OMEGA_BODY, dtype),
        epsilon_body=jnp.asarray(EPSILON_BODY, dtype),
    )


def _forces(platform, rho, gravity, legs):
    """Q for the §7f motion at one pose."""
    motion = paper_motion(rho)
    return actuator_forces_twist(
        platform,
        motion.position,
        motion.rotation,
        motion.acceleration,
        motion.omega_body,
        motion.epsilon_body,
        external_wrench=jnp.asarray(PAPER_EXTERNAL_WRENCH),
        gravity=gravity,
        legs=legs,
    )


def _example_arrays(platform, poses, track, legs):
    """Every array of [`paper_example`][gsp_jax.paper_example] in one compiled program: the
    gravity-on and gravity-off forces are one vmap over the six points and the track (gravity per
    row), so the program holds each per-state function once."""
    n = poses.shape[0]
    q = jax.vmap(leg_lengths, (None, 0))(platform, poses)
    dpsi_drho = jax.vmap(lambda qq, r: jacobians(platform, qq, r)[1])(q, poses)
    measures = jax.vmap(lambda r: singularity_measures(platform, r))(
        jnp.concatenate([poses, track])
    )
    rows = jnp.concatenate([poses, poses, track])
    gravity = jnp.concatenate(
        [jnp.full(n, STANDARD_GRAVITY), jnp.zeros(n), jnp.full(track.shape[0], STANDARD_GRAVITY)]
    )
    forces = jax.vmap(lambda r, g: _forces(platform, r, g, None))(rows, gravity)
    with_legs = jax.vmap(lambda r: _forces(platform, r, STANDARD_GRAVITY, legs))(poses)
    return q, dpsi_drho, measures, forces, with_legs


def paper_example(
    *, samples_per_segment: int = 200, legs: Legs = ILLUSTRATIVE_LEGS
) -> PaperExample:
    """Recompute §7: Table 2, the singularity at point 4, Table 3 and a dense track.

    Table 3 is compared twice: with full physics (gravity on, Q positive when the actuator
    pushes), and under the paper's apparent conventions: gravity omitted and the opposite sign,
    that of (15) evaluated with ∂Ψ/∂q = +diag(2q) as printed (the derivative of its Ψ is
    -diag(2q)). The dense track joins the six points by straight segments in
    ``(x, y, z, psi, theta, phi)`` with the same §7f motion everywhere. Table 3 is also
    recomputed with ``legs`` (full physics; by default
    [`ILLUSTRATIVE_LEGS`][gsp_jax.ILLUSTRATIVE_LEGS]), to show what the paper's massless legs leave
    out. Needs float64.
    """
    platform = paper_platform()
    poses_np = np.asarray(paper_poses())
    n = poses_np.shape[0]
    s = np.linspace(0.0, 5.0, 5 * samples_per_segment + 1)
    segment = np.minimum(np.floor(s).astype(int), 4)
    frac = (s - segment)[:, None]
    track = poses_np[segment] * (1 - frac) + poses_np[segment + 1] * frac
    legs = jax.tree.map(lambda v: np.asarray(v, poses_np.dtype), legs)
    q, dpsi_drho, measures, forces, with_legs = jax.device_get(
        call_program("paper_example", _example_arrays, platform, poses_np, track, legs)
    )
    return PaperExample(
        poses=poses_np,
        leg_lengths=q,
        table2=PAPER_TABLE2.T,
        cond_dpsi_drho=np.linalg.cond(dpsi_drho),
        cond_twist_raw=measures.raw_condition_number[:n],
        cond_twist_homogenised=measures.condition_number[:n],
        near_singular=measures.near_singular[:n],
        forces_full=forces[:n],
        forces_paper_conventions=-forces[n : 2 * n],
        legs=legs,
        forces_with_legs=with_legs,
        table3=PAPER_TABLE3.T,
        track_s=s + 1.0,
        track_forces=forces[2 * n :],
        track_condition=measures.condition_number[n:],
    )
