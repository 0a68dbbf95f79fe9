"""The virtual-work solve of eq. (15) at one state: the per-state program behind every force
the library computes.

The virtual work of everything but the actuators is ``δA1 = F1ᵀ δx`` with ``δx = (δp_world,
δγ_body)`` (F1 of (12), `gsp_jax.forces._wrench`); in Euler coordinates ``δx = K1 δρ``.
d'Alembert's principle ``δA1 + Qᵀ δq = 0`` with the constraint ``Ψ(q, ρ) = 0`` gives (15).
With ``∂Ψ/∂ρ = J K1`` (J: the twist Jacobian) and ``∂Ψ/∂q = diag(-2q)`` it reads
``Q = -2q ⊙ solve(Jᵀ, F1)``: one 6x6 system, regular at θ = 0 (``method="twist"``).
``method="paper"`` evaluates (15) literally, with jacfwd's ∂Ψ/∂ρ and K1: singular at θ = 0,
where the Euler angles are.

A pose in another parametrisation ([`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]) enters through
its motion, ``motion_from_pose``; ``"paper"`` then uses that parametrisation's ∂Ψ/∂ρ and
``K = blockdiag(I3, Γ)``, which needs three orientation coordinates.

``Q_i`` is the force actuator i exerts on the platform along the leg, from A_i towards B_i,
positive when it pushes. With legs it is the force in the prismatic joint; with friction it
includes what the prismatic joints' friction takes.
"""

from typing import Literal, NamedTuple

import jax
import jax.numpy as jnp
from jax import Array

from .._linalg import solve, solve_columns
from ..kinematics._kinematics import jacobians, leg_vectors_pose, twist_jacobian_pose
from ..legs._friction import friction_terms
from ..legs._legs import legs_wrench
from ..platform._platform import Platform
from ..poses._motion import RigidMotion, k1_matrix, pose_at
from ..poses._parametrisations import Parametrisation, body_rate_matrix, motion_from_pose
from ..poses._rotations import so3_exp
from ._loads import Loads
from ._wrench import platform_wrench

Method = Literal["twist", "paper"]
METHODS = ("twist", "paper")


def legs_and_jacobian(platform: Platform, motion: RigidMotion) -> tuple[Array, Array]:
    """The actuator coordinates q (``(6,)``; prismatic legs: their lengths, m) and the twist
    Jacobian J (``(6, 6)``) at the motion's pose."""
    legs = leg_vectors_pose(platform, motion.position, motion.rotation)
    J = twist_jacobian_pose(platform, motion.position, motion.rotation)
    return platform.actuation.coordinates(platform, legs), J


def reachable(platform: Platform, motion: RigidMotion) -> Array:
    """Whether each leg closes its loop at the motion's pose, bool ``(6,)`` (always, for
    prismatic legs; a rod too short or too long for its crank does not)."""
    legs = leg_vectors_pose(platform, motion.position, motion.rotation)
    return platform.actuation.reachable(platform, legs)


def parts_wrench(platform: Platform, motion: RigidMotion, gravity) -> Array | None:
    """The actuation's own moving parts (a crank's inertia, a rod's mass) as a wrench like F1,
    or None where it has none: the leg vectors' motion to second order about this instant
    (``p + v t + a t²/2``, ``R exp(ω t + ε t²/2)``) and their map from a small twist."""
    R = motion.rotation

    def legs_of_twist(dx):
        return leg_vectors_pose(platform, motion.position + dx[:3], R @ so3_exp(dx[3:]))

    def legs_at(t):
        return leg_vectors_pose(platform, *pose_at(motion, t))

    def rates(t):
        return jax.jvp(legs_at, (t,), (jnp.ones_like(t),))

    zero = jnp.zeros((), R.dtype)
    (legs, legs_dot), (_, legs_ddot) = jax.jvp(rates, (zero,), (jnp.ones_like(zero),))
    return platform.actuation.parts_wrench(
        platform, legs_of_twist, (legs, legs_dot, legs_ddot), gravity
    )


def forces_for_motion(
    platform: Platform,
    motion: RigidMotion,
    q: Array,
    J: Array,
    loads: Loads,
    *,
    method: Method = "twist",
    rho: Array | None = None,
    parametrisation: Parametrisation = "zxz",
) -> Array:
    """Q of eq. (15) for a motion whose leg lengths ``q`` and twist Jacobian ``J`` are known;
    ``rho`` (the pose in ``parametrisation``) is needed by ``method="paper"`` only."""
    F1 = platform_wrench(
        platform, motion, external_wrench=loads.external_wrench, gravity=loads.gravity
    )
    if loads.legs is not None:
        F1 = F1 + legs_wrench(platform, motion, loads.legs, loads.gravity)
    if platform.actuation.moving_parts:
        F1 = F1 + parts_wrench(platform, motion, loads.gravity)
    prismatic = 0.0
    if loads.friction is not None:
        spherical_wrench, prismatic = friction_terms(platform, motion, q, J, loads.friction)
        F1 = F1 + spherical_wrench
    if method == "twist":
        # Q = diag(∂Ψ/∂q) J⁻ᵀ F1 (prismatic: ∂Ψ/∂q = -2q).
        legs = leg_vectors_pose(platform, motion.position, motion.rotation)
        dpsi_dq = platform.actuation.psi_q_derivative(platform, q, legs)
        return dpsi_dq * solve(J.T, F1) + prismatic
    # eq. (15) literally: Q = [(∂Ψ/∂ρ)⁻¹ (∂Ψ/∂q)]ᵀ K1ᵀ F1.
    dpsi_dq, dpsi_drho = jacobians(platform, q, rho, parametrisation=parametrisation)
    Q = solve_columns(dpsi_drho, dpsi_dq).T @ rate_map(rho, parametrisation).T @ F1
    return Q + prismatic


def rate_map(rho: Array, parametrisation: Parametrisation = "zxz") -> Array:
    """K with ``twist = K @ rho_dot``: K1 of eq. (12) for Z-X-Z, ``blockdiag(I3, Γ)`` for
    another parametrisation (Γ by autodiff, [`body_rate_matrix`][gsp_jax.body_rate_matrix])."""
    if parametrisation == "zxz":
        return k1_matrix(rho[3:])
    Gamma = body_rate_matrix(rho[3:], parametrisation)
    top = jnp.concatenate([jnp.eye(3, dtype=rho.dtype), jnp.zeros_like(Gamma)], axis=1)
    bottom = jnp.concatenate([jnp.zeros((3, 3), rho.dtype), Gamma], axis=1)
    return jnp.concatenate([top, bottom])


def solved_matrix(
    platform: Platform,
    rho,
    q: Array,
    J: Array,
    method: Method,
    parametrisation: Parametrisation = "zxz",
) -> Array:
    """The Jacobian that ``method`` solves with, whose conditioning bounds its forces' error:
    the twist Jacobian J for ``"twist"``, ∂Ψ/∂ρ = J K1 for ``"paper"`` (singular at θ = 0,
    where the mechanism may be regular). Columns in the twist's units (m, rad), like J."""
    if method == "twist":
        return J
    return jacobians(platform, q, rho, parametrisation=parametrisation)[1]


class StateSolution(NamedTuple):
    """One state solved: its motion, leg lengths q (m), twist Jacobian J and forces Q (N)."""

    motion: RigidMotion
    leg_lengths: Array
    twist_jacobian: Array
    forces: Array


def solve_state(
    platform: Platform,
    rho,
    rho_dot,
    rho_ddot,
    loads: Loads,
    *,
    method: Method = "twist",
    parametrisation: Parametrisation = "zxz",
) -> StateSolution:
    """One state given by its pose rates (``(6,)`` each for Z-X-Z, m and rad; the size of a
    pose in ``parametrisation`` otherwise), solved by eq. (15)."""
    motion = motion_from_pose(rho, rho_dot, rho_ddot, parametrisation)
    q, J = legs_and_jacobian(platform, motion)
    forces = forces_for_motion(
        platform, motion, q, J, loads, method=method, rho=rho, parametrisation=parametrisation
    )
    return StateSolution(motion, q, J, forces)


def state_forces(
    platform: Platform,
    rho,
    rho_dot,
    rho_ddot,
    loads: Loads,
    *,
    method: Method = "twist",
    parametrisation: Parametrisation = "zxz",
) -> Array:
    """Q (N, ``(6,)``) at one state given by pose rates: the per-state program of
    [`actuator_forces`][gsp_jax.actuator_forces]."""
    solution = solve_state(
        platform, rho, rho_dot, rho_ddot, loads, method=method, parametrisation=parametrisation
    )
    return solution.forces


def twist_state_forces(platform: Platform, motion: RigidMotion, loads: Loads) -> Array:
    """Q (N, ``(6,)``) for a motion given in twist form: the per-state program of
    [`actuator_forces_twist`][gsp_jax.actuator_forces_twist]."""
    q, J = legs_and_jacobian(platform, motion)
    return forces_for_motion(platform, motion, q, J, loads)
