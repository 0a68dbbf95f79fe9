"""A second formulation of the dynamics: Lagrange's equations in the pose coordinates ρ, and
forward dynamics by integrating them.

The platform's kinetic and potential energy are written once, in generalised coordinates
``rho = (x, y, z, psi, theta, phi)`` or the position and three orientation coordinates of
another minimal parametrisation (roll-pitch-yaw, yaw-pitch-roll, the rotation vector; see
[`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]); the mass matrix, the Coriolis, centrifugal and
gravity terms all come from autodiff of the Lagrangian ``L = T - V``:

``M(ρ) ρ̈ + h(ρ, ρ̇) = τ``,  ``M = ∂²T/∂ρ̇²``,  ``h = (∂²L/∂ρ̇∂ρ) ρ̇ - ∂L/∂ρ``,

with the generalised forces of the actuators ``τ_Q = (∂q/∂ρ)ᵀ Q`` (virtual work ``Qᵀ δq``),
of the working wrench ``τ_H = Kᵀ (f_world, Rᵀ m_world)`` (K = K1 of (12), or
``blockdiag(I, Γ)`` in another parametrisation) and, optionally, of the joints' friction
``τ_F``. The legs are massless, as in the paper, unless ``legs`` are given (cylinder
and piston per leg, Tsai's no-spin model, see [`Legs`][gsp_jax.Legs]). Three coordinates cannot
cover all orientations: M is singular where Γ is (Z-X-Z at θ = 0, roll-pitch-yaw at pitch =
±π/2, the rotation vector at a full turn), and these functions are for poses away from
there; the virtual-work route ([`actuator_forces`][gsp_jax.actuator_forces]) is regular everywhere.
Quaternions and matrices are not minimal coordinates (M would be singular everywhere): they
are refused; convert them with [`convert_pose`][gsp_jax.convert_pose].
"""

from collections.abc import Callable
from functools import cache, partial

import jax
import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float

from .._batching._map import vmap_in_blocks
from .._checks import check_array, is_concrete
from .._linalg import solve
from ..forces._loads import STANDARD_GRAVITY, Loads
from ..forces._solve import legs_and_jacobian, rate_map
from ..kinematics._kinematics import actuator_coordinates, leg_vectors
from ..legs._friction import JointFriction, friction_terms
from ..legs._legs import Legs, centres_of_mass, leg_geometry, per_leg
from ..platform._platform import Platform
from ..poses._parametrisations import (
    Parametrisation,
    body_rate_matrix,
    check_parametrisation,
    motion_from_pose,
    rotation_from_coordinates,
)


def check_minimal(parametrisation) -> None:
    """``ValueError`` for a parametrisation that is not three orientation coordinates."""
    count = check_parametrisation(parametrisation)
    if count != 3:
        raise ValueError(
            f"parametrisation: Lagrange's equations need minimal coordinates (three "
            f"orientation coordinates: zxz, xyz, zyx or rotvec), and {parametrisation!r} has "
            f"{count}; convert the poses with gsp_jax.convert_pose"
        )


def _leg_states(platform, rho, rho_dot, legs, parametrisation):
    """Per leg: u, ω = u × u̇, and the two centres of mass with their velocities (world)."""
    legs = per_leg(legs, rho.dtype)

    def geometry(r):
        u, B = leg_geometry(platform, r[:3], rotation_from_coordinates(r[3:], parametrisation))
        return u, *centres_of_mass(platform, legs, u, B)

    (u, c1, c2), (u_dot, v1, v2) = jax.jvp(geometry, (rho,), (rho_dot,))
    return legs, jnp.cross(u, u_dot), (c1, v1), (c2, v2)


def kinetic_energy(
    platform: Platform,
    rho: Array,
    rho_dot: Array,
    legs: Legs | None = None,
    parametrisation: Parametrisation = "zxz",
):
    """``T = ½ m |v_C|² + ½ ωᵀ J ω`` (J, ω and c in the platform frame), J; with ``legs``,
    plus ``½ m_k |v_k|² + ½ I_k,perp |ω_leg|²`` for each cylinder and piston (ω_leg ⊥ u);
    plus the actuation's moving parts where it has them (a rotary leg's crank and rod).
    ``rho`` and ``rho_dot`` in ``parametrisation`` (three orientation coordinates)."""
    R = rotation_from_coordinates(rho[3:], parametrisation)
    omega_body = body_rate_matrix(rho[3:], parametrisation) @ rho_dot[3:]
    v_com_world = rho_dot[:3] + R @ jnp.cross(omega_body, platform.com)
    T = 0.5 * platform.mass * v_com_world @ v_com_world + 0.5 * omega_body @ (
        platform.inertia @ omega_body
    )
    parts = _parts(platform, rho, rho_dot, 0.0, parametrisation)
    if parts is not None:
        T = T + parts[0]
    if legs is None:
        return T
    legs, omega, (_, v1), (_, v2) = _leg_states(platform, rho, rho_dot, legs, parametrisation)
    return T + 0.5 * jnp.sum(
        legs.m1 * jnp.sum(v1**2, -1)
        + legs.m2 * jnp.sum(v2**2, -1)
        + (legs.i1_perp + legs.i2_perp) * jnp.sum(omega**2, -1)
    )


def potential_energy(
    platform: Platform,
    rho: Array,
    gravity=STANDARD_GRAVITY,
    legs: Legs | None = None,
    parametrisation: Parametrisation = "zxz",
) -> Array:
    """``V = m g z_C``, J (gravity along -z of the world), the legs' included if given and the
    actuation's moving parts where it has them."""
    z_com = rho[2] + rotation_from_coordinates(rho[3:], parametrisation)[2] @ platform.com
    V = platform.mass * gravity * z_com
    parts = _parts(platform, rho, jnp.zeros_like(rho), gravity, parametrisation)
    if parts is not None:
        V = V + parts[1]
    if legs is None:
        return V
    zero = jnp.zeros_like(rho)
    legs, _, (c1, _), (c2, _) = _leg_states(platform, rho, zero, legs, parametrisation)
    return V + gravity * jnp.sum(legs.m1 * c1[:, 2] + legs.m2 * c2[:, 2])


def _parts(platform, rho, rho_dot, gravity, parametrisation):
    """``(T, V)`` of the actuation's own moving parts (`Actuation.parts_energies`: a crank's
    inertia, a rod's mass), or None where it has none."""
    if not platform.actuation.moving_parts:
        return None
    legs, legs_dot = jax.jvp(
        lambda r: leg_vectors(platform, r, parametrisation=parametrisation), (rho,), (rho_dot,)
    )
    return platform.actuation.parts_energies(platform, legs, legs_dot, gravity)


def _lagrangian(platform, rho, rho_dot, gravity, legs, parametrisation):
    return kinetic_energy(platform, rho, rho_dot, legs, parametrisation) - potential_energy(
        platform, rho, gravity, legs, parametrisation
    )


def mass_matrix(
    platform: Platform,
    rho: Float[ArrayLike, "6"],
    legs: Legs | None = None,
    *,
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6 6"]:
    """``M(ρ) = ∂²T/∂ρ̇²``, shape ``(6, 6)``: kg, kg m and kg m² blocks (ρ in
    ``parametrisation``, three orientation coordinates)."""
    check_minimal(parametrisation)
    rho = jnp.asarray(rho)
    if is_concrete(platform, rho, legs):  # eager: one compiled program, not one per operation
        return _mass_matrix_program(platform, rho, legs, parametrisation=parametrisation)
    return _mass_matrix(platform, rho, legs, parametrisation=parametrisation)


def _mass_matrix(platform, rho, legs, *, parametrisation):
    zero = jnp.zeros_like(rho)
    return jax.hessian(kinetic_energy, argnums=2)(platform, rho, zero, legs, parametrisation)


_mass_matrix_program = jax.jit(_mass_matrix, static_argnames="parametrisation")


def bias_forces(
    platform: Platform,
    rho: Float[ArrayLike, "6"],
    rho_dot: Float[ArrayLike, "6"],
    *,
    gravity: float = STANDARD_GRAVITY,
    legs: Legs | None = None,
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6"]:
    """``h(ρ, ρ̇) = (∂²L/∂ρ̇∂ρ) ρ̇ - ∂L/∂ρ``: Coriolis, centrifugal and gravity terms, in the
    units of the generalised forces (N for x, y, z; N m for the orientation coordinates)."""
    check_minimal(parametrisation)
    rho, rho_dot = jnp.asarray(rho), jnp.asarray(rho_dot)
    dL_drho_dot = jax.grad(_lagrangian, argnums=2)
    _, mixed = jax.jvp(
        lambda r: dL_drho_dot(platform, r, rho_dot, gravity, legs, parametrisation),
        (rho,),
        (rho_dot,),
    )
    dL_drho = jax.grad(_lagrangian, argnums=1)
    return mixed - dL_drho(platform, rho, rho_dot, gravity, legs, parametrisation)


def _leg_jacobian(platform, rho, parametrisation):
    """∂q/∂ρ by jacfwd of the actuator coordinates (the leg lengths for prismatic legs)."""
    return jax.jacfwd(lambda r: actuator_coordinates(platform, r, parametrisation=parametrisation))(
        rho
    )


def _external(rho, external_wrench, parametrisation):
    R = rotation_from_coordinates(rho[3:], parametrisation)
    f, m = external_wrench[:3], external_wrench[3:]
    return rate_map(rho, parametrisation).T @ jnp.concatenate([f, R.T @ m])


def _wrench(rho, external_wrench):
    return jnp.zeros(6, rho.dtype) if external_wrench is None else jnp.asarray(external_wrench)


def _friction(platform, rho, rho_dot, friction, parametrisation):
    """Generalised force of the joints' friction on the platform: ``Kᵀ w_s - (∂q/∂ρ)ᵀ f_p``,
    ``w_s`` the spherical joints' wrench in twist coordinates, ``f_p`` the prismatic joints'
    friction forces (which the actuators work against)."""
    if friction is None:
        return jnp.zeros_like(rho)
    motion = motion_from_pose(rho, rho_dot, jnp.zeros_like(rho), parametrisation)
    q, J = legs_and_jacobian(platform, motion)
    spherical_wrench, prismatic = friction_terms(platform, motion, q, J, friction)
    return (
        rate_map(rho, parametrisation).T @ spherical_wrench
        - _leg_jacobian(platform, rho, parametrisation).T @ prismatic
    )


def actuator_forces_lagrange(
    platform: Platform,
    rho: Float[ArrayLike, "6"],
    rho_dot: Float[ArrayLike, "6"],
    rho_ddot: Float[ArrayLike, "6"],
    *,
    external_wrench: Float[ArrayLike, "6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
    legs: Legs | None = None,
    friction: JointFriction | None = None,
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6"]:
    """Actuator forces Q from Lagrange's equations: ``(∂q/∂ρ)ᵀ Q = M ρ̈ + h - τ_H - τ_F``.

    Same conventions as [`actuator_forces`][gsp_jax.actuator_forces] (Q pushing-positive, wrench
    ``(f_world, m_world)`` at P, ``legs`` and ``friction`` likewise; τ_F the friction's
    generalised force); a cross-check of it, not regular where Γ is singular (θ = 0 for
    Z-X-Z). ``parametrisation``: of ρ and its rates, three orientation coordinates (zxz,
    xyz, zyx or rotvec).
    """
    check_minimal(parametrisation)
    for name, value in [("rho", rho), ("rho_dot", rho_dot), ("rho_ddot", rho_ddot)]:
        check_array(name, value, (6,))
    rho, rho_dot, rho_ddot = (jnp.asarray(x) for x in (rho, rho_dot, rho_ddot))
    loads = Loads(_wrench(rho, external_wrench), jnp.asarray(gravity, rho.dtype), friction, legs)
    args = (platform, rho, rho_dot, rho_ddot, loads)
    if is_concrete(*args):  # eager: one compiled program, not one per operation
        return _lagrange_program(*args, parametrisation=parametrisation)
    return _vmappable_lagrange_forces(parametrisation)(*args)


def _applied_less_bias(platform, rho, rho_dot, loads: Loads, parametrisation):
    """``τ_H + τ_F - h``: every generalised force but the actuators' and the inertia's."""
    return (
        _external(rho, loads.external_wrench, parametrisation)
        + _friction(platform, rho, rho_dot, loads.friction, parametrisation)
        - bias_forces(
            platform,
            rho,
            rho_dot,
            gravity=loads.gravity,
            legs=loads.legs,
            parametrisation=parametrisation,
        )
    )


def _lagrange_state_forces(platform, rho, rho_dot, rho_ddot, loads, parametrisation):
    """The per-state program of [`actuator_forces_lagrange`][gsp_jax.actuator_forces_lagrange]."""
    M = mass_matrix(platform, rho, loads.legs, parametrisation=parametrisation)
    tau = M @ rho_ddot - _applied_less_bias(platform, rho, rho_dot, loads, parametrisation)
    return solve(_leg_jacobian(platform, rho, parametrisation).T, tau)


_lagrange_program = jax.jit(_lagrange_state_forces, static_argnames="parametrisation")


@cache
def _vmappable_lagrange_forces(parametrisation):
    """A cross-check, nested autodiff of the Lagrangian: its batches are vmapped blocks (the
    entrywise evaluation would unroll second derivatives into a very large program). One
    stable wrapper per parametrisation (the wrapper's compiled rules are cached by it)."""
    return vmap_in_blocks(
        partial(_lagrange_state_forces, parametrisation=parametrisation), backend="vmap"
    )


def _acceleration(platform, rho, rho_dot, forces, loads: Loads, parametrisation):
    """ρ̈ = M⁻¹ (τ_Q + τ_H + τ_F - h)."""
    tau = _leg_jacobian(platform, rho, parametrisation).T @ forces + _applied_less_bias(
        platform, rho, rho_dot, loads, parametrisation
    )
    M = mass_matrix(platform, rho, loads.legs, parametrisation=parametrisation)
    return solve(M, tau)


def forward_dynamics(
    platform: Platform,
    rho0: Float[ArrayLike, "6"],
    rho_dot0: Float[ArrayLike, "6"],
    forces: Callable[[Array], Array],
    *,
    dt: float,
    steps: int,
    t0: float = 0.0,
    external_wrench: Float[ArrayLike, "6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
    legs: Legs | None = None,
    friction: JointFriction | None = None,
    parametrisation: Parametrisation = "zxz",
) -> tuple[Array, Array, Array]:
    """Integrate ``M(ρ) ρ̈ = τ_Q(Q(t)) + τ_H + τ_F(ρ, ρ̇) - h(ρ, ρ̇)`` with classic fixed-step
    RK4 under ``lax.scan`` (compiled; differentiable in the platform, the initial state and whatever
    ``forces`` closes over).

    Args:
        platform: the manipulator.
        rho0, rho_dot0: initial pose and pose rates, m, rad and per second, in
            ``parametrisation``.
        forces: ``t -> Q(t)``, the actuator forces in N, shape ``(6,)``, jit-able (called at
            the RK4 stages, t and t + dt/2 and t + dt). It is a static argument of the
            compiled integrator: pass the same function object to reuse the compilation.
        dt: step, s; steps: number of steps; t0: start time, s.
        external_wrench: constant working wrench ``(f_world, m_world)`` at P.
        gravity: m/s².
        legs: optional [`Legs`][gsp_jax.Legs]; Q is then the force in the prismatic joints.
        friction: optional [`JointFriction`][gsp_jax.JointFriction], acting against the motion (the
            smoothed Coulomb term makes the equations stiff near zero leg speed: keep
            ``dt`` well below ``smoothing_speed`` over the legs' accelerations).
        parametrisation: the generalised coordinates: zxz (default), xyz, zyx or rotvec.
            Choose one regular along the motion (roll-pitch-yaw for a motion through the
            level pose, where Z-X-Z is singular).

    Returns:
        ``(t, rho, rho_dot)``: shapes ``(steps + 1,)``, ``(steps + 1, 6)`` twice, in
        ``parametrisation``.
    """
    check_minimal(parametrisation)
    check_array("rho0", rho0, (6,))
    check_array("rho_dot0", rho_dot0, (6,))
    if steps < 1 or not dt > 0:
        raise ValueError(f"steps must be >= 1 and dt > 0, got steps={steps}, dt={dt}")
    rho0 = jnp.asarray(rho0)
    loads = Loads(_wrench(rho0, external_wrench), gravity, friction, legs)
    return _integrate(
        platform, rho0, jnp.asarray(rho_dot0), forces, dt, steps, t0, loads, parametrisation
    )


@partial(jax.jit, static_argnames=("forces", "steps", "parametrisation"))
def _integrate(platform, rho0, rho_dot0, forces, dt, steps, t0, loads, parametrisation):
    def deriv(t, state):
        rho, rho_dot = state
        return rho_dot, _acceleration(platform, rho, rho_dot, forces(t), loads, parametrisation)

    # RK4's four stages as a loop over (c_i, b_i): k_i = f(t + c_i dt, y + c_i dt k_(i-1)),
    # y + dt/6 sum b_i k_i, with one copy of the dynamics in the program rather than four
    # (a quarter of the compilation; the same arithmetic in the same order).
    stages = jnp.array([[0.0, 1.0], [0.5, 2.0], [0.5, 2.0], [1.0, 1.0]], rho0.dtype)

    def step(y, k):
        t = t0 + k * dt

        def stage(carry, cb):
            previous, total = carry
            c, b = cb[0], cb[1]
            k_i = deriv(
                t + c * dt, jax.tree_util.tree_map(lambda a, g: a + c * dt * g, y, previous)
            )
            return (k_i, jax.tree_util.tree_map(lambda s, g: s + b * g, total, k_i)), None

        # Zeros selected out of y rather than made as constants: under vmap (or a derivative)
        # the stages' carry then has y's batch axis (or tangent) from the start, and the
        # scan's rules transform the dynamics once instead of twice (their fixpoint).
        zero = jax.tree_util.tree_map(lambda a: jnp.where(True, jnp.zeros((), a.dtype), a), y)
        (_, total), _ = jax.lax.scan(stage, (zero, zero), stages)
        y = jax.tree_util.tree_map(lambda a, s: a + dt / 6 * s, y, total)
        return y, y

    ks = jnp.arange(steps, dtype=rho0.dtype)
    _, (rho, rho_dot) = jax.lax.scan(step, (rho0, rho_dot0), ks)
    t = t0 + dt * jnp.arange(steps + 1, dtype=rho0.dtype)
    return t, jnp.concatenate([rho0[None], rho]), jnp.concatenate([rho_dot0[None], rho_dot])
