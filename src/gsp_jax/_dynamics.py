"""Inverse dynamics by virtual work: gravity (2), working and inertia forces (3)-(7), F1 and K1
(12), and the actuator forces Q of eq. (15).

Conventions:

* ``Q_i`` is the force that actuator i exerts on the platform along the leg, from A_i towards
  B_i, positive when it pushes; a level platform at rest needs positive Q to hold its weight.
* Gravity acts along -z of the world frame.
* ``external_wrench = (f_world, m_world)``: the working force P_H acting at the platform origin
  P, in the world frame (N), and its moment about P, in the world frame (N m).
* Body (platform-frame) angular velocity and acceleration unless a name says ``_world``.
* Pose rates ``rho_dot``, ``rho_ddot`` are time derivatives of ``(x, y, z, psi, theta, phi)``.

The virtual work of everything but the actuators is ``δA1 = F1ᵀ δx`` with ``δx = (δp_world,
δγ_body)`` and ``F1 = (P1_world, M01_body)`` (6), (7); in Euler coordinates ``δx = K1 δρ``,
``K1 = blockdiag(I3, Γ1)`` (12). d'Alembert's principle ``δA1 + Qᵀ δq = 0`` with the
constraint ``Ψ(q, ρ) = 0`` gives (15). With ``∂Ψ/∂ρ = J K1`` (J: the twist Jacobian) and
``∂Ψ/∂q = diag(-2q)`` it reads ``Q = -2q ⊙ solve(Jᵀ, F1)``: one 6x6 system, one right-hand
side, regular at θ = 0 (``method="twist"``, the default).
"""

import math
import warnings
from functools import cache, partial
from typing import Literal, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jaxtyping import ArrayLike, Float

from . import _entrywise
from ._checks import check_array
from ._kinematics import (
    NEAR_SINGULAR_CONDITION,
    _leg_vectors_pose,
    _measures_from_twist_jacobian,
    _twist_jacobian_pose,
    characteristic_length,
    jacobians,
    leg_accelerations,
)
from ._legs import Legs, _per_leg, legs_wrench
from ._linalg import solve
from ._platform import Platform
from ._rotations import euler_rate_matrix, rotation_matrix
from ._sharding import shard_batch

#: Standard gravity, m/s².
STANDARD_GRAVITY = 9.80665


class NearSingularWarning(UserWarning):
    """Forces computed at a pose whose twist Jacobian is near-singular."""


class RigidMotion(NamedTuple):
    """The platform's motion at one instant, in twist form.

    Attributes:
        position: platform origin P in the world frame, m, ``(3,)``.
        rotation: ``R_world_platform``, ``(3, 3)``.
        velocity: velocity of P in the world frame, m/s, ``(3,)``.
        acceleration: acceleration of P in the world frame, m/s², ``(3,)``.
        omega_body: angular velocity in the platform frame, rad/s, ``(3,)``.
        epsilon_body: angular acceleration in the platform frame, rad/s², ``(3,)``.
    """

    position: Array
    rotation: Array
    velocity: Array
    acceleration: Array
    omega_body: Array
    epsilon_body: Array


class JointFriction(NamedTuple):
    """Friction in the legs' joints; each field a scalar or one value per leg ``(6,)``.

    Attributes:
        viscous: prismatic joints, N s/m: ``c_v q̇_i``.
        coulomb: prismatic joints, N: ``F_c tanh(q̇_i / smoothing_speed)`` (smoothed sign, so
            that forces and their gradients stay continuous through zero speed).
        smoothing_speed: m/s, the width of that smoothing.
        spherical_viscous: spherical joints at B_i, N m s/rad: a torque ``-c_s ω_rel`` on the
            platform, ``ω_rel`` the platform's angular velocity relative to leg i, whose own
            angular velocity is ``u_i × u̇_i`` (Tsai's simplification: no spin about the leg
            axis; exact for legs whose axial inertia and spin friction are zero).

    With friction, Q_i is the force the actuator exerts in its prismatic joint: what the
    platform needs plus what the prismatic friction takes; the spherical friction enters the
    platform's wrench by virtual work.
    """

    viscous: ArrayLike = 0.0
    coulomb: ArrayLike = 0.0
    smoothing_speed: ArrayLike = 1e-3
    spherical_viscous: ArrayLike = 0.0


def motion_from_euler(rho, rho_dot, rho_ddot) -> RigidMotion:
    """Twist form of a motion given by pose rates.

    ``omega = Γ1 Δ̇`` and ``epsilon = Γ1 Δ̈ + Γ̇1 Δ̇`` (Δ = Euler angles), Γ̇1 by ``jax.jvp``.
    """
    rho, rho_dot, rho_ddot = (jnp.asarray(x) for x in (rho, rho_dot, rho_ddot))
    angles, rates, accels = rho[3:], rho_dot[3:], rho_ddot[3:]
    Gamma1, Gamma1_dot = jax.jvp(euler_rate_matrix, (angles,), (rates,))
    return RigidMotion(
        position=rho[:3],
        rotation=rotation_matrix(angles),
        velocity=rho_dot[:3],
        acceleration=rho_ddot[:3],
        omega_body=Gamma1 @ rates,
        epsilon_body=Gamma1 @ accels + Gamma1_dot @ rates,
    )


def k1_matrix(angles: Float[ArrayLike, "3"]) -> Float[Array, "6 6"]:
    """K1 of eq. (12): ``blockdiag(I3, Γ1)``, the map from pose rates to the twist."""
    Gamma1 = euler_rate_matrix(angles)
    zero = jnp.zeros_like(Gamma1)
    return jnp.block([[jnp.eye(3, dtype=Gamma1.dtype), zero], [zero, Gamma1]])


def platform_wrench(
    platform: Platform,
    motion: RigidMotion,
    *,
    external_wrench: Float[ArrayLike, "6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
) -> Float[Array, "6"]:
    """F1 of eq. (12): the platform's gravity, working and inertia wrench.

    ``P1 = G1 + P_H + Φ1`` (6) in the world frame, with ``Φ1 = -m a_C`` (3) and
    ``a_C = a_P + R (ε × c + ω × (ω × c))``; ``M01 = c × G1 + M_H + L01`` (2), (7) in the
    platform frame about P, with ``L01 = -J ε - ω × J ω + c × Φ1`` (4), (5).

    Returns:
        ``(P1_world [N], M01_body [N m])``, shape ``(6,)``.
    """
    R = motion.rotation
    dtype = R.dtype
    omega, epsilon, com = motion.omega_body, motion.epsilon_body, platform.com
    J = platform.inertia
    a_com_world = motion.acceleration + R @ (
        jnp.cross(epsilon, com) + jnp.cross(omega, jnp.cross(omega, com))
    )
    gravity_world = jnp.stack([0.0, 0.0, -gravity]).astype(dtype) * platform.mass
    inertia_world = -platform.mass * a_com_world
    if external_wrench is None:
        external_wrench = jnp.zeros(6, dtype)
    external_wrench = jnp.asarray(external_wrench, dtype)
    force_world = gravity_world + external_wrench[:3] + inertia_world
    moment_body = (
        jnp.cross(com, R.T @ (gravity_world + inertia_world))
        + R.T @ external_wrench[3:]
        - J @ epsilon
        - jnp.cross(omega, J @ omega)
    )
    return jnp.concatenate([force_world, moment_body])


Method = Literal["twist", "paper"]


def _legs_and_jacobian(platform, motion) -> tuple[Array, Array]:
    """Leg lengths q and the twist Jacobian J at the motion's pose, computed once per state."""
    legs = _leg_vectors_pose(platform, motion.position, motion.rotation)
    J = _twist_jacobian_pose(platform, motion.position, motion.rotation)
    return jnp.linalg.norm(legs, axis=-1), J


def _friction_terms(platform, motion, q, J, friction) -> tuple[Array, Array]:
    """The spherical joints' friction wrench (twist coordinates, like F1) and the prismatic
    joints' friction forces along the legs."""
    c_v, f_c, v_s, c_s = _per_leg(friction, q.dtype)
    R, arms_body = motion.rotation, platform.platform_anchors
    legs_world = _leg_vectors_pose(platform, motion.position, R)
    twist = jnp.concatenate([motion.velocity, motion.omega_body])
    q_dot = J @ twist / (2 * q)

    def omega_relative_body(tw):
        leg_rates_world = tw[None, :3] + jnp.cross(tw[None, 3:], arms_body) @ R.T
        omega_legs_world = jnp.cross(legs_world, leg_rates_world) / (q**2)[:, None]
        return tw[None, 3:] - omega_legs_world @ R

    omega_rel, pullback = jax.vjp(omega_relative_body, twist)
    (spherical_wrench,) = pullback(-c_s[:, None] * omega_rel)
    return spherical_wrench, c_v * q_dot + f_c * jnp.tanh(q_dot / v_s)


def _forces(
    platform, motion, rho, q, J, external_wrench, gravity, method, friction=None, legs=None
) -> Array:
    F1 = platform_wrench(platform, motion, external_wrench=external_wrench, gravity=gravity)
    if legs is not None:
        F1 = F1 + legs_wrench(platform, motion, legs, gravity)
    prismatic = 0.0
    if friction is not None:
        spherical_wrench, prismatic = _friction_terms(platform, motion, q, J, friction)
        F1 = F1 + spherical_wrench
    if method == "twist":
        return -2 * q * solve(J.T, F1) + prismatic
    # eq. (15) literally: Q = [(∂Ψ/∂ρ)⁻¹ (∂Ψ/∂q)]ᵀ K1ᵀ F1.
    dpsi_dq, dpsi_drho = jacobians(platform, q, rho)
    Q = jax.vmap(solve, (None, 1), 1)(dpsi_drho, dpsi_dq).T @ k1_matrix(rho[3:]).T @ F1
    return Q + prismatic


def _solve_state(platform, rho, rho_dot, rho_ddot, wrench, gravity, method, friction, legs):
    """One state given by pose rates: its motion, leg lengths q, twist Jacobian J and Q."""
    motion = motion_from_euler(rho, rho_dot, rho_ddot)
    q, J = _legs_and_jacobian(platform, motion)
    forces = _forces(platform, motion, rho, q, J, wrench, gravity, method, friction, legs)
    return motion, q, J, forces


def _state_forces(platform, rho, rho_dot, rho_ddot, wrench, gravity, friction, legs, *, method):
    """Q at one state given by pose rates: the computation behind :func:`actuator_forces`."""
    *_, forces = _solve_state(
        platform, rho, rho_dot, rho_ddot, wrench, gravity, method, friction, legs
    )
    return forces


#: States per vmapped block when many states are solved at once (see :func:`_map_in_blocks`).
BLOCK = 8192

#: States per block of the entrywise evaluation (see :func:`_map_in_blocks`): on a 2-core CPU,
#: float64, N = 1e6, blocks of 125,000 states ran at 4.65e6 solves/s, of 100,000 at 4.8e6, of
#: 62,500 at 4.6e6, of 32,768 at 4.3e6 and of 250,000 at 4.4e6 (one run each). Alternating
#: runs of 62,500 against 125,000 later favoured either by 9 %, depending on the order: this
#: machine drifts by up to 25 %, so no block size from 62,500 to 125,000 is known to be best.
ENTRYWISE_BLOCK = 131072


def _in_blocks(one, batched, out_shapes, n, most):
    """``one`` (a list of arrays -> a list of arrays) on blocks of the leading axis of every
    array in ``batched``, assembled into outputs ``(n, *shape)`` for each of ``out_shapes``.

    The blocks are equal, of even size, at most ``most``: an odd size costs XLA's CPU loops
    their vectorisation (measured: 1.6e6 against 3.4e6 force solves per second). Nothing is
    padded or copied: the last block is shifted back to end at ``n``, overlapping the one
    before (the overlap is computed twice and written twice, with the same values); a single
    block of odd size is padded with one copy of its last state.
    """
    blocks = -(-n // most)
    block = -(-n // blocks)
    block += block % 2
    if block > n:  # one block of odd size
        padded = [jnp.concatenate([x, x[-1:]]) for x in batched]
        return [y[:n] for y in one(padded)]
    if blocks == 1:
        return one(batched)

    def body(i, outs):
        start = jnp.minimum(i * block, n - block)
        ys = one([jax.lax.dynamic_slice_in_dim(x, start, block) for x in batched])
        pairs = zip(outs, ys, strict=True)
        return [jax.lax.dynamic_update_slice_in_dim(o, y, start, 0) for o, y in pairs]

    init = [jnp.zeros((n, *s.shape), s.dtype) for s in out_shapes]
    return jax.lax.fori_loop(0, blocks, body, init)


def _map_in_blocks(fn, in_batched, args):
    """``vmap(fn)`` over the leading axis of the leaves flagged in ``in_batched`` (the others
    shared), evaluated entry by entry where :mod:`gsp_jax._entrywise` handles ``fn``.

    Entrywise: ``fn`` is traced once for one state and evaluated over blocks of
    :data:`ENTRYWISE_BLOCK` states, each entry one 1-D array over the block (2-core CPU,
    float64, N = 1e6: 4.0e6 to 4.9e6 force solves per second against 7e5 for vmapped blocks); its
    derivatives are those of the vmapped blocks (a ``custom_jvp``), so differentiated programs
    stay compact. Otherwise
    (a primitive the evaluation lacks: loops, gathers), vmapped blocks of :data:`BLOCK` states:
    one block's temporaries stay in cache and the memory is bounded (at N = 1e6 about 200 MiB
    instead of 2.2 GiB for one vmap). Blocks as in :func:`_in_blocks`.
    """
    leaves, tree = jax.tree_util.tree_flatten(args)
    flags = jax.tree_util.tree_leaves(in_batched)

    def batched_of(full):
        return [x for x, b in zip(full, flags, strict=True) if b]

    def with_batched(values, full):
        values = iter(values)
        return [next(values) if b else x for x, b in zip(full, flags, strict=True)]

    def call(full):
        return fn(*jax.tree_util.tree_unflatten(tree, full))

    n = batched_of(leaves)[0].shape[0]

    def vmapped(*full):
        def one(values):
            axes = [0 if b else None for b in flags]
            out = jax.vmap(lambda *xs: call(list(xs)), in_axes=axes)(*with_batched(values, full))
            return jax.tree_util.tree_leaves(out)

        return _in_blocks(one, batched_of(full), out_leaves, n, BLOCK)

    per_state = [
        jax.ShapeDtypeStruct(x.shape[1:] if b else x.shape, x.dtype)
        for x, b in zip(leaves, flags, strict=True)
    ]
    closed, out_shapes = jax.make_jaxpr(lambda *xs: call(list(xs)), return_shape=True)(*per_state)
    out_leaves, out_tree = jax.tree_util.tree_flatten(out_shapes)
    if _entrywise.missing(closed.jaxpr):
        return jax.tree_util.tree_unflatten(out_tree, vmapped(*leaves))

    def entrywise(*full):
        def one(values):
            size = values[0].shape[0]
            entries = _entrywise.batched(values)
            inputs = [
                x if b else _entrywise.shared(x)
                for x, b in zip(with_batched(entries, full), flags, strict=True)
            ]
            outs = _entrywise.evaluate(closed.jaxpr, closed.consts, inputs)
            return [
                _entrywise.gather(o, size, s.dtype) for o, s in zip(outs, out_leaves, strict=True)
            ]

        return _in_blocks(one, batched_of(full), out_leaves, n, ENTRYWISE_BLOCK)

    fast = jax.custom_jvp(entrywise)
    fast.defjvp(lambda primals, tangents: jax.jvp(vmapped, primals, tangents))
    return jax.tree_util.tree_unflatten(out_tree, fast(*leaves))


@cache
def _compiled_rule(fn, treedef, flags: tuple[bool, ...]):
    """The vmap rule's work for ``fn``, jitted once per argument structure: an eager
    ``jax.vmap(actuator_forces)`` would otherwise dispatch the entrywise evaluation one small
    operation at a time (measured: 2.4 s for 1,000 states)."""

    def run(*leaves):
        args = jax.tree_util.tree_unflatten(treedef, leaves)
        in_batched = jax.tree_util.tree_unflatten(treedef, list(flags))
        return _map_in_blocks(fn, in_batched, args)

    return jax.jit(run)


@cache
def _vmap_in_blocks(method: str):
    """:func:`_state_forces` that ``jax.vmap`` maps in blocks (:func:`_map_in_blocks`) instead
    of vectorising over the whole batch at once, with its derivatives from the plain function
    (forward and reverse mode, any order)."""

    def plain(*args):
        return _state_forces(*args, method=method)

    @jax.custom_batching.custom_vmap
    def blocked(*args):
        return plain(*args)

    @blocked.def_vmap
    def _rule(axis_size, in_batched, *args):
        leaves, treedef = jax.tree_util.tree_flatten(args)
        flags = tuple(jax.tree_util.tree_leaves(in_batched))
        return _compiled_rule(plain, treedef, flags)(*leaves), True

    @jax.custom_jvp
    def forces(*args):
        return blocked(*args)

    @forces.defjvp
    def _jvp(primals, tangents):
        return jax.jvp(plain, primals, tangents)

    return forces


def _check_options(method, gravity) -> None:
    if method not in ("twist", "paper"):
        raise ValueError(f"method: expected 'twist' or 'paper', got {method!r}")
    check_array("gravity", gravity, ())


def _check_state(rho, rho_dot, rho_ddot, external_wrench, *, finite=True) -> tuple[int, ...]:
    """Shapes ``(..., 6)`` alike for the three rates; the wrench one or one per state."""
    shape = np.shape(rho)
    if shape[-1:] != (6,):
        raise ValueError(f"rho: expected shape (..., 6), got {shape}")
    for name, value in [("rho", rho), ("rho_dot", rho_dot), ("rho_ddot", rho_ddot)]:
        check_array(name, value, shape, finite=finite)
    if external_wrench is not None:
        wrench_shape = np.shape(external_wrench)
        if wrench_shape[-1:] != (6,) or len(wrench_shape) > len(shape):
            raise ValueError(
                "external_wrench: expected (force_world, moment_world) of shape (6,) or "
                f"{shape}, got {wrench_shape}"
            )
        check_array("external_wrench", external_wrench, wrench_shape, finite=finite)
    return shape[:-1]


def _warn_if_eager_and_unsafe(platform, q, J, forces) -> None:
    """Eager calls only: out-of-stroke poses raise, near-singular ones warn with the number."""
    if isinstance(forces, jax.core.Tracer) or any(
        isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(platform)
    ):
        return
    q = np.asarray(q)
    low, high = np.asarray(platform.leg_min), np.asarray(platform.leg_max)
    if np.any((q < low) | (q > high)):
        raise ValueError(
            f"pose outside the stroke limits: leg lengths {np.round(q, 4)} m, "
            f"limits [{low.min():g}, {high.max():g}] m"
        )
    measures = _measures_from_twist_jacobian(
        J, jnp.asarray(q), characteristic_length(platform), NEAR_SINGULAR_CONDITION
    )
    if bool(measures.near_singular):
        warnings.warn(
            f"near-singular pose: condition number {float(measures.condition_number):.3g} "
            f"(threshold {NEAR_SINGULAR_CONDITION:g}); forces up to "
            f"{float(np.max(np.abs(np.asarray(forces)))):.3g} N are amplified by it",
            NearSingularWarning,
            stacklevel=3,
        )


def actuator_forces(
    platform: Platform,
    rho: Float[ArrayLike, "6"],
    rho_dot: Float[ArrayLike, "6"],
    rho_ddot: Float[ArrayLike, "6"],
    *,
    external_wrench: Float[ArrayLike, "6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
    method: Method = "twist",
    friction: JointFriction | None = None,
    legs: Legs | None = None,
) -> Float[Array, "6"]:
    """The six actuator forces Q (15) that make the platform follow a motion.

    Single state; jit-able and differentiable in every argument, the platform included; batch
    with ``jax.vmap`` (whose rule evaluates this same per-state program entry by entry over
    blocks of states, one 1-D array per entry, see :mod:`gsp_jax._entrywise`; derivatives
    come from the plain program) or :func:`actuator_forces_batch`. Called eagerly
    (outside ``jit``) it raises ``ValueError`` for NaN/inf inputs or a pose outside the stroke
    limits, and warns :class:`NearSingularWarning` with the condition number at a
    near-singular pose; inside ``jit`` use :func:`force_analysis` for those flags.

    Args:
        platform: the manipulator.
        rho: pose ``(x, y, z, psi, theta, phi)``, m and rad, shape ``(6,)``.
        rho_dot: its time derivative, m/s and rad/s.
        rho_ddot: its second time derivative, m/s² and rad/s².
        external_wrench: working wrench ``(f_world, m_world)`` at P, N and N m (default 0).
        gravity: m/s² along -z of the world (0 switches gravity off).
        method: ``"twist"`` (default): one 6x6 solve with the twist Jacobian, regular at
            θ = 0. ``"paper"``: eq. (15) literally with jacfwd's ∂Ψ/∂ρ and K1; singular at
            θ = 0 where the Euler angles are.
        friction: optional :class:`JointFriction`; Q then includes what the prismatic joints'
            friction takes.
        legs: optional :class:`gsp_jax.Legs` (masses and inertias); Q is then the force in
            each prismatic joint, the legs' own weight and inertia included.

    Returns:
        Q in N, shape ``(6,)``, positive when the actuator pushes the platform away from A_i.
    """
    _check_options(method, gravity)
    if _check_state(rho, rho_dot, rho_ddot, external_wrench) != ():
        raise ValueError(f"rho: expected shape (6,), got {np.shape(rho)}; batch with vmap")
    rho = jnp.asarray(rho)
    wrench = None if external_wrench is None else jnp.asarray(external_wrench)  # None: folded
    args = (jnp.asarray(rho_dot), jnp.asarray(rho_ddot), wrench, jnp.asarray(gravity, rho.dtype))
    forces = _vmap_in_blocks(method)(platform, rho, *args, friction, legs)
    if not isinstance(forces, jax.core.Tracer):  # eager: the stroke check and the warning
        q, J = _legs_and_jacobian(platform, motion_from_euler(rho, rho_dot, rho_ddot))
        _warn_if_eager_and_unsafe(platform, q, J, forces)
    return forces


def actuator_forces_twist(
    platform: Platform,
    position: Float[ArrayLike, "3"],
    rotation: Float[ArrayLike, "3 3"],
    acceleration: Float[ArrayLike, "3"],
    angular_velocity: Float[ArrayLike, "3"],
    angular_acceleration: Float[ArrayLike, "3"],
    *,
    frame: Literal["body", "world"] = "body",
    velocity: Float[ArrayLike, "3"] | None = None,
    external_wrench: Float[ArrayLike, "6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
) -> Float[Array, "6"]:
    """Actuator forces Q for a motion given as a twist, no Euler angles involved.

    Args:
        platform: the manipulator.
        position: P in the world frame, m, ``(3,)``.
        rotation: ``R_world_platform``, ``(3, 3)``.
        acceleration: acceleration of P in the world frame, m/s², ``(3,)``.
        angular_velocity: rad/s, ``(3,)``, in ``frame``.
        angular_acceleration: rad/s², ``(3,)``, in ``frame`` (the world-frame derivative of
            the world-frame angular velocity, or the body-frame one of the body-frame one;
            both are the same vector).
        frame: ``"body"`` (platform frame) or ``"world"`` for the two angular inputs.
        velocity: velocity of P in the world frame, m/s (default 0). The platform's own
            inertia wrench does not depend on it; the legs' inertia and the joints' friction do.
        external_wrench, gravity, friction, legs: as in :func:`actuator_forces`.

    Returns:
        Q in N, shape ``(6,)``.
    """
    if frame not in ("body", "world"):
        raise ValueError(f"frame: expected 'body' or 'world', got {frame!r}")
    _check_options("twist", gravity)
    for name, value, shape in [
        ("position", position, (3,)),
        ("rotation", rotation, (3, 3)),
        ("acceleration", acceleration, (3,)),
        ("angular_velocity", angular_velocity, (3,)),
        ("angular_acceleration", angular_acceleration, (3,)),
    ]:
        check_array(name, value, shape)
    if external_wrench is not None:
        check_array("external_wrench", external_wrench, (6,))
    if velocity is not None:
        check_array("velocity", velocity, (3,))
    R = jnp.asarray(rotation)
    omega, epsilon = jnp.asarray(angular_velocity), jnp.asarray(angular_acceleration)
    if frame == "world":
        omega, epsilon = R.T @ omega, R.T @ epsilon
    p = jnp.asarray(position)
    v = jnp.zeros_like(p) if velocity is None else jnp.asarray(velocity, p.dtype)
    motion = RigidMotion(p, R, v, jnp.asarray(acceleration), omega, epsilon)
    q, J = _legs_and_jacobian(platform, motion)
    forces = _forces(
        platform, motion, None, q, J, external_wrench, gravity, "twist", friction, legs
    )
    _warn_if_eager_and_unsafe(platform, q, J, forces)
    return forces


class ForceAnalysis(NamedTuple):
    """Actuator forces with what is needed to trust them, per state.

    Attributes:
        forces: Q in N, ``(..., 6)``.
        condition_number: homogenised condition number of the twist Jacobian (see
            :func:`gsp_jax.singularity_measures`), ``(...)``.
        near_singular: ``condition_number > threshold`` or non-finite, ``(...)``.
        within_stroke: every leg within ``[leg_min, leg_max]``, ``(...)``.
        finite: every input and force finite, ``(...)``.
        leg_lengths: q in m, ``(..., 6)``.
        leg_velocities: q̇ in m/s, ``(..., 6)``.
        leg_accelerations: q̈ in m/s², ``(..., 6)``.
        power: mechanical power of each actuator ``Q_i q̇_i`` in W, ``(..., 6)``.
    """

    forces: Array
    condition_number: Array
    near_singular: Array
    within_stroke: Array
    finite: Array
    leg_lengths: Array
    leg_velocities: Array
    leg_accelerations: Array
    power: Array

    @property
    def ok(self) -> Array:
        """Finite, within stroke and not near-singular."""
        return self.finite & self.within_stroke & ~self.near_singular


def _analysis_one(
    platform, rho, rho_dot, rho_ddot, external_wrench, gravity, method, threshold, friction, legs
):
    motion, q, J, forces = _solve_state(
        platform, rho, rho_dot, rho_ddot, external_wrench, gravity, method, friction, legs
    )
    measures = _measures_from_twist_jacobian(J, q, characteristic_length(platform), threshold)
    # Ψ = 0 along the motion: 2q q̇ = J (v, ω_body).
    q_dot = J @ jnp.concatenate([motion.velocity, motion.omega_body]) / (2 * q)
    within = jnp.all((q >= platform.leg_min) & (q <= platform.leg_max))
    wrench = () if external_wrench is None else (external_wrench,)
    inputs = jnp.concatenate([rho, rho_dot, rho_ddot, *wrench])
    finite = jnp.all(jnp.isfinite(forces)) & jnp.all(jnp.isfinite(inputs))
    return ForceAnalysis(
        forces,
        measures.condition_number,
        measures.near_singular,
        within,
        finite,
        q,
        q_dot,
        leg_accelerations(platform, rho, rho_dot, rho_ddot),
        forces * q_dot,
    )


def _flat_states(x, lead_shape) -> Array:
    """``x`` broadcast to ``(*lead_shape, 6)`` and flattened to ``(N, 6)``."""
    return jnp.broadcast_to(x, (*lead_shape, 6)).reshape(-1, 6)


def _per_state(wrench) -> bool:
    """Whether a batch's wrench is given per state (else None or one ``(6,)`` for all)."""
    return wrench is not None and wrench.ndim > 1


@partial(jax.jit, static_argnames=("method", "analysis", "platform_axis", "batch_shape"))
def _kernel(
    platform,
    rho,
    rho_dot,
    rho_ddot,
    wrench,
    gravity,
    threshold,
    friction,
    legs,
    *,
    method,
    analysis,
    platform_axis,
    batch_shape,
):
    """Flatten the states, map over them in blocks (:func:`_map_in_blocks`), vmap over a
    leading platform axis if asked, and give the results the shape ``batch_shape``.

    States: ``(*batch_shape, 6)``, or flat ``(N, 6)`` with N at least the batch's size (padded
    for sharding: the padding is cut off). ``wrench``: one per state (shaped like the states or
    broadcastable to them), ``(6,)`` shared by all, or None (no external wrench: its zeros are
    folded away). One compiled call: flattening and reshaping eagerly would copy every array.
    """
    lead_shape = rho.shape[:-1]
    rho, rho_dot, rho_ddot = (_flat_states(x, lead_shape) for x in (rho, rho_dot, rho_ddot))
    per_state = _per_state(wrench)
    if per_state:
        wrench = _flat_states(wrench, lead_shape)

    def states(pl):
        def one(r, rd, rdd, w):
            if not analysis:  # forces alone: evaluated entrywise (see _map_in_blocks)
                return _state_forces(pl, r, rd, rdd, w, gravity, friction, legs, method=method)
            return _analysis_one(pl, r, rd, rdd, w, gravity, method, threshold, friction, legs)

        flags = (True, True, True, per_state if wrench is not None else None)
        return _map_in_blocks(one, flags, (rho, rho_dot, rho_ddot, wrench))

    out = jax.vmap(states)(platform) if platform_axis else states(platform)
    lead = 1 if platform_axis else 0
    size = math.prod(batch_shape)

    def restore(x):
        x = jax.lax.slice_in_dim(x, 0, size, axis=lead)
        return x.reshape(*x.shape[:lead], *batch_shape, *x.shape[lead + 1 :])

    return jax.tree_util.tree_map(restore, out)


def _batched(
    platform,
    rho,
    rho_dot,
    rho_ddot,
    wrench,
    gravity,
    threshold,
    *,
    method,
    analysis,
    platform_axis=False,
    friction=None,
    legs=None,
):
    """:func:`_kernel` on states of any leading dims; with several devices, the states are
    flattened and sharded over them first. A wrench of shape ``(6,)`` (or None) stays shared
    by every state."""
    batch_shape = tuple(rho.shape[:-1])
    if len(jax.local_devices()) > 1:
        per_state = [_flat_states(x, batch_shape) for x in (rho, rho_dot, rho_ddot)]
        if _per_state(wrench):
            per_state.append(_flat_states(wrench, batch_shape))
        (rho, rho_dot, rho_ddot, *per_state_wrench), _ = shard_batch(*per_state)
        wrench = per_state_wrench[0] if per_state_wrench else wrench
    return _kernel(
        platform,
        rho,
        rho_dot,
        rho_ddot,
        wrench,
        gravity,
        threshold,
        friction,
        legs,
        method=method,
        analysis=analysis,
        platform_axis=platform_axis,
        batch_shape=batch_shape,
    )


def _as_array(x, dtype=None):
    """``x`` as a JAX or NumPy array for a jitted call: a JAX array of the dtype passes as it is
    and anything else goes through NumPy (``jnp.asarray`` costs an eager dispatch each, about a
    third of an eager call at N = 100, measured); the jitted call converts."""
    if isinstance(x, jax.Array) and (dtype is None or x.dtype == dtype):
        return x
    return np.asarray(x, dtype)


def _batch_inputs(rho, rho_dot, rho_ddot, external_wrench, gravity, method, *, finite):
    _check_options(method, gravity)
    _check_state(rho, rho_dot, rho_ddot, external_wrench, finite=finite)
    rho = _as_array(rho)
    dtype = rho.dtype
    wrench = None if external_wrench is None else _as_array(external_wrench, dtype)
    return rho, _as_array(rho_dot), _as_array(rho_ddot), wrench, _as_array(gravity, dtype)


def actuator_forces_batch(
    platform: Platform,
    rho: Float[ArrayLike, "*batch 6"],
    rho_dot: Float[ArrayLike, "*batch 6"],
    rho_ddot: Float[ArrayLike, "*batch 6"],
    *,
    external_wrench: Float[ArrayLike, "*#batch 6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
    method: Method = "twist",
    friction: JointFriction | None = None,
    legs: Legs | None = None,
) -> Float[Array, "*batch 6"]:
    """:func:`actuator_forces` over states with any leading dimensions (vmap inside jit,
    compiled once per shape). ``external_wrench`` may be one wrench or one per state."""
    args = _batch_inputs(rho, rho_dot, rho_ddot, external_wrench, gravity, method, finite=True)
    return _batched(
        platform,
        *args,
        NEAR_SINGULAR_CONDITION,
        method=method,
        analysis=False,
        friction=friction,
        legs=legs,
    )


def force_analysis(
    platform: Platform,
    rho: Float[ArrayLike, "*batch 6"],
    rho_dot: Float[ArrayLike, "*batch 6"],
    rho_ddot: Float[ArrayLike, "*batch 6"],
    *,
    external_wrench: Float[ArrayLike, "*#batch 6"] | None = None,
    gravity: float = STANDARD_GRAVITY,
    method: Method = "twist",
    threshold: float = NEAR_SINGULAR_CONDITION,
    friction: JointFriction | None = None,
    legs: Legs | None = None,
) -> ForceAnalysis:
    """Actuator forces with condition number and flags for each state (any leading dims).

    Never raises on values: a NaN, an out-of-stroke pose or a singular one comes back as the
    ``finite``, ``within_stroke`` and ``near_singular`` flags (``ok`` combines them).
    Arguments as in :func:`actuator_forces`; ``threshold`` on the homogenised condition number.
    With ``friction``, ``power`` is the actuators' (friction losses included).
    """
    args = _batch_inputs(rho, rho_dot, rho_ddot, external_wrench, gravity, method, finite=False)
    threshold = _as_array(threshold, args[0].dtype)
    return _batched(
        platform, *args, threshold, method=method, analysis=True, friction=friction, legs=legs
    )
