"""The actuator forces' entry points: one state given by pose rates, one state given as a
twist, and a batch of states. Each checks its inputs, builds the `_loads.Loads`
and hands the per-state program of `gsp_jax.forces._solve` to the batching layer.

Conventions (as in `gsp_jax.forces._solve`): ``Q_i`` pushes the platform along A_i -> B_i when
positive; gravity along -z of the world; ``external_wrench = (f_world, m_world)`` at P.
"""

from functools import cache, partial
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .._batching._map import Backend, map_batch, vmap_in_blocks
from .._checks import check_array, is_concrete
from ..legs._friction import JointFriction
from ..legs._legs import Legs
from ..platform._platform import Platform
from ..poses._motion import RigidMotion
from ..poses._parametrisations import Parametrisation
from ._batch_checks import check_batch, check_vmapped, screen
from ._loads import STANDARD_GRAVITY, Loads, batch_states, state_of
from ._solve import (
    Method,
    legs_and_jacobian,
    reachable,
    solve_state,
    solved_matrix,
    state_forces,
    twist_state_forces,
)
from ._state_checks import (
    batch_inputs,
    check_options,
    check_rotation,
    check_states,
    state_dtype,
    warn_if_eager_and_unsafe,
)


@cache
def _vmappable(method: str, parametrisation: str = "zxz"):
    """`state_forces` for ``method``, mapped in blocks under ``jax.vmap``."""
    options = dict(method=method, parametrisation=parametrisation)
    check = partial(check_vmapped, **options)
    return vmap_in_blocks(partial(state_forces, **options), check=check)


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
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "6"]:
    """The six actuator forces Q (15) that make the platform follow a motion.

    Single state; jit-able and differentiable in every argument, the platform included; batch
    with ``jax.vmap`` (whose rule maps this same per-state program in blocks, evaluated
    entry by entry, see the batching layer; derivatives come from the plain program) or
    [`actuator_forces_batch`][gsp_jax.actuator_forces_batch]. Called eagerly
    (outside ``jit``) it raises ``ValueError`` for NaN/inf inputs or a pose outside the stroke
    limits, and warns [`NearSingularWarning`][gsp_jax.NearSingularWarning] with the condition number
    at a near-singular pose; an eager ``jax.vmap`` of it checks every state the same way, naming the
    offending ones; inside ``jit`` use [`force_analysis`][gsp_jax.force_analysis] for those flags.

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
        friction: optional [`JointFriction`][gsp_jax.JointFriction]; Q then includes what the
            prismatic joints' friction takes.
        legs: optional [`Legs`][gsp_jax.Legs] (masses and inertias); Q is then the force in
            each prismatic joint, the legs' own weight and inertia included.
        parametrisation: how ``rho`` and its rates write the orientation (default the
            paper's Z-X-Z; ``"xyz"`` roll-pitch-yaw, ``"zyx"``, ``"quaternion"`` (7 entries),
            ``"rotvec"``, ``"matrix"`` (12): see [`PARAMETRISATIONS`][gsp_jax.PARAMETRISATIONS]).
            The rates are the time derivatives of those coordinates.

    Returns:
        Q in N, shape ``(6,)``, positive when the actuator pushes the platform away from A_i.
    """
    check_options(method, gravity, parametrisation)
    states = check_states(rho, rho_dot, rho_ddot, external_wrench, parametrisation=parametrisation)
    if states != ():
        raise ValueError(f"rho: expected one pose, got shape {np.shape(rho)}; batch with vmap")
    dtype = state_dtype(
        platform, rho=rho, rho_dot=rho_dot, rho_ddot=rho_ddot, external_wrench=external_wrench
    )
    rho, rho_dot, rho_ddot = (jnp.asarray(x, dtype) for x in (rho, rho_dot, rho_ddot))
    wrench = (
        None if external_wrench is None else jnp.asarray(external_wrench, dtype)
    )  # None: folded
    loads = Loads(wrench, jnp.asarray(gravity, dtype), friction, legs)
    args = (platform, rho, rho_dot, rho_ddot, loads)
    if not is_concrete(*args):
        return _vmappable(method, parametrisation)(*args)
    # Eager: one compiled program for the forces and what the checks judge.
    forces, q, solved, reach = _checked_state(*args, method=method, parametrisation=parametrisation)
    warn_if_eager_and_unsafe(platform, q, solved, forces, reach)
    return forces


def _forces_and_solved(platform, rho, rho_dot, rho_ddot, loads, *, method, parametrisation):
    """Q, the actuator coordinates, the matrix solved with and whether every leg reaches (what
    the checks judge), from one solve."""
    options = dict(method=method, parametrisation=parametrisation)
    motion, q, J, forces = solve_state(platform, rho, rho_dot, rho_ddot, loads, **options)
    return forces, q, solved_matrix(platform, rho, q, J, **options), reachable(platform, motion)


#: An eager call's program: `_forces_and_solved` in one compiled call (op by op, a call ran
#: about 170 programs of one operation each).
_checked_state = jax.jit(_forces_and_solved, static_argnames=("method", "parametrisation"))


_vmappable_twist = vmap_in_blocks(twist_state_forces, check=partial(check_vmapped, method="twist"))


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

    Single state, like [`actuator_forces`][gsp_jax.actuator_forces] (``jax.vmap`` maps it in blocks
    the same way).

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
        external_wrench, gravity, friction, legs: as in
            [`actuator_forces`][gsp_jax.actuator_forces].

    Returns:
        Q in N, shape ``(6,)``.
    """
    if frame not in ("body", "world"):
        raise ValueError(f"frame: expected 'body' or 'world', got {frame!r}")
    check_options("twist", gravity)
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
    check_rotation("rotation", rotation)
    R = jnp.asarray(rotation)
    omega, epsilon = jnp.asarray(angular_velocity), jnp.asarray(angular_acceleration)
    if frame == "world":
        omega, epsilon = R.T @ omega, R.T @ epsilon
    p = jnp.asarray(position)
    v = jnp.zeros_like(p) if velocity is None else jnp.asarray(velocity, p.dtype)
    motion = RigidMotion(p, R, v, jnp.asarray(acceleration), omega, epsilon)
    wrench = None if external_wrench is None else jnp.asarray(external_wrench)
    loads = Loads(wrench, jnp.asarray(gravity, p.dtype), friction, legs)
    if not is_concrete(platform, motion, loads):
        return _vmappable_twist(platform, motion, loads)
    forces, q, J, reach = _checked_twist_state(platform, motion, loads)  # eager: one program
    warn_if_eager_and_unsafe(platform, q, J, forces, reach)
    return forces


@jax.jit
def _checked_twist_state(platform, motion, loads):
    """An eager call's program: the forces, the leg lengths and the twist Jacobian (computed
    once: XLA merges the repeated legs and Jacobian)."""
    q, J = legs_and_jacobian(platform, motion)
    return twist_state_forces(platform, motion, loads), q, J, reachable(platform, motion)


def _forces_of_row(platform, states, loads, *, method, parametrisation):
    rho, rho_dot, rho_ddot, loads = state_of(states, loads)
    options = dict(method=method, parametrisation=parametrisation)
    return state_forces(platform, rho, rho_dot, rho_ddot, loads, **options)


def _checked_forces_of_row(platform, states, loads, *, method, parametrisation):
    """The forces and what `check_batch` needs, from one solve."""
    rho, rho_dot, rho_ddot, loads = state_of(states, loads)
    options = dict(method=method, parametrisation=parametrisation)
    forces, q, solved, reach = _forces_and_solved(
        platform, rho, rho_dot, rho_ddot, loads, **options
    )
    return forces, screen(platform, q, solved, reach)


@cache
def row_program(method: str, checked: bool = False, parametrisation: str = "zxz"):
    row = _checked_forces_of_row if checked else _forces_of_row
    return partial(row, method=method, parametrisation=parametrisation)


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
    backend: Backend = "auto",
    parametrisation: Parametrisation = "zxz",
) -> Float[Array, "*batch 6"]:
    """[`actuator_forces`][gsp_jax.actuator_forces] over states with any leading dimensions,
    compiled once per shape (eagerly, batches of nearby sizes share one program).
    ``external_wrench`` may be one wrench or one per state; ``backend`` chooses the evaluator
    (the batching layer: the same values either way); ``parametrisation`` as in
    [`actuator_forces`][gsp_jax.actuator_forces] (``rho`` then ``(..., m)``, m entries of its
    pose).

    With concrete inputs it checks the states as [`actuator_forces`][gsp_jax.actuator_forces] checks
    one: NaN or inf raises ``ValueError`` naming the argument and the rows, states outside the
    stroke limits raise, near-singular ones (the matrix ``method`` solves with) warn
    [`NearSingularWarning`][gsp_jax.NearSingularWarning], each naming the states by index and count.
    Use [`force_analysis`][gsp_jax.force_analysis] for flags per state instead."""
    rho, rho_dot, rho_ddot, wrench, gravity = batch_inputs(
        platform,
        rho,
        rho_dot,
        rho_ddot,
        external_wrench,
        gravity,
        method,
        finite=True,
        parametrisation=parametrisation,
    )
    states, shared = batch_states(rho, rho_dot, rho_ddot, Loads(wrench, gravity, friction, legs))
    if not is_concrete(platform, states, shared):  # traced: flags come from force_analysis
        program = row_program(method, parametrisation=parametrisation)
        return map_batch(program, platform, states, shared, backend=backend)
    program = row_program(method, checked=True, parametrisation=parametrisation)
    forces, screened = map_batch(program, platform, states, shared, backend=backend)
    options = dict(method=method, batch_shape=np.shape(rho)[:-1], parametrisation=parametrisation)
    check_batch(platform, (rho,), screened, forces=forces, **options)
    return forces
