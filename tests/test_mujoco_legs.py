"""MuJoCo as referee for the legs, on the library's own MJCF export (`gsp_jax.mjcf.to_mjcf`):
each leg a cylinder on a universal joint (two hinges at A_i) and a piston on a slide joint,
closed on the platform (a free body) at B_i.

Inverse dynamics: MuJoCo's ``mj_inverse`` of the open tree (platform 6 + legs 6 × 3 = 24
degrees of freedom) gives the generalised forces that produce the planned accelerations; the
loop closures then take 24 unknowns — the three components of each spherical-joint force and
the six slide forces — from 24 equations ``τ = Σ (J_platform(B_i) − J_piston(B_i))ᵀ λ_i +
Σ Q_i e_slide(i)`` with MuJoCo's own point Jacobians. Forward dynamics: MuJoCo integrates the
closed chain (connect constraints, made stiff) under the planned slide forces.

The model is built at the first state with every hinge at zero and its axes across the leg, so
the cylinder there has no spin about its axis; the universal joint's spin elsewhere is what
Tsai's no-spin model neglects, and it carries no energy when the axial inertias are zero. The
tests use a tiny axial inertia (1e-9 kg m²) in both models for that reason.
"""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from reference import random_platform
from test_mujoco import planned_pose, set_state

import gsp_jax
from gsp_jax.mjcf import to_mjcf

G = gsp_jax.STANDARD_GRAVITY
AXIAL = 1e-9  # kg m²: the axial inertias, both models
DT, STEPS = 1e-4, 2000  # the simulations: 0.2 s


def _random_legs(seed):
    rng = np.random.default_rng(seed)
    m1, m2 = rng.uniform(3.0, 10.0, 6), rng.uniform(1.0, 5.0, 6)
    return gsp_jax.Legs(
        m1=m1,
        e1=rng.uniform(0.3, 0.8, 6),
        i1_perp=m1 * rng.uniform(1.0, 1.4, 6) ** 2 / 12,
        i1_axial=AXIAL,
        m2=m2,
        e2=rng.uniform(0.3, 0.8, 6),
        i2_perp=m2 * rng.uniform(1.0, 1.6, 6) ** 2 / 12,
        i2_axial=AXIAL,
    )


def _frame(u):
    """A rotation whose z axis is u (its x axis horizontal, across the leg)."""
    x = np.cross([0.0, 0.0, 1.0], u)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(u, x), u])


def _legs_at(platform, rho):
    R = np.asarray(gsp_jax.rotation_matrix(rho[3:]))
    B = np.asarray(rho[:3]) + np.asarray(platform.platform_anchors) @ R.T
    legs = B - np.asarray(platform.base_anchors)
    return legs / np.linalg.norm(legs, axis=1, keepdims=True), np.linalg.norm(legs, axis=1)


def _model(platform, legs, rho0, dt=1e-4, damping=(0.0,) * 6):
    """The exported closed chain (`gsp_jax.mjcf.to_mjcf`), built at the pose ``rho0`` with
    every hinge at zero; ``damping`` of the slide joints in N s/m (the friction section's
    viscous friction, which the export gives MuJoCo as joint damping, ``-c q̇``)."""
    friction = gsp_jax.JointFriction(viscous=np.asarray(damping, float))
    machine = gsp_jax.Machine(platform, legs=legs, friction=friction)
    return mujoco.MjModel.from_xml_string(to_mjcf(machine, home=np.asarray(rho0), timestep=dt))


def _leg_rates(platform, rho_of_t, t):
    """u, u̇, ü and q, q̇, q̈ of every leg, by autodiff of B_i(t) along the planned motion."""

    def geometry(s):
        rho = rho_of_t(s)
        B = rho[None, :3] + platform.platform_anchors @ gsp_jax.rotation_matrix(rho[3:]).T
        legs = B - platform.base_anchors
        q = jnp.linalg.norm(legs, axis=1)
        return legs / q[:, None], q

    def first(s):
        return jax.jvp(geometry, (s,), (jnp.ones_like(s),))

    (x, x_dot), (_, x_ddot) = jax.jvp(first, (t,), (jnp.ones_like(t),))
    return [np.asarray(v) for v in (*x, *x_dot, *x_ddot)]


def _set_closed_state(model, data, platform, rho_of_t, t):
    """qpos, qvel, qacc of the whole tree for the planned motion at time t, in a model built
    at ``rho_of_t(t)`` (every hinge at zero, its axes the cylinder frame's x and y)."""
    rho = rho_of_t(t)
    rho_dot = jax.jacfwd(rho_of_t)(t)
    rho_ddot = jax.jacfwd(jax.jacfwd(rho_of_t))(t)
    u, q, u_dot, q_dot, u_ddot, q_ddot = _leg_rates(platform, rho_of_t, t)
    set_state(data, rho, rho_dot)  # the free joint: qpos[:7], qvel[:6]
    qacc = np.zeros(model.nv)
    motion = gsp_jax.motion_from_euler(rho, rho_dot, rho_ddot)
    qacc[:6] = np.concatenate([motion.acceleration, motion.epsilon_body])
    for i in range(6):
        # With ω ⟂ u at zero hinge angles: ω = θ̇_a a + θ̇_b b, and the part of ω̇ across
        # the leg, u × ü, is θ̈_a a + θ̈_b b (the rest, θ̇_a θ̇_b u, is the joint's spin).
        frame = _frame(u[i])
        omega, epsilon = np.cross(u[i], u_dot[i]), np.cross(u[i], u_ddot[i])
        names = (f"leg{i + 1}_base_u", f"leg{i + 1}_base_v", f"leg{i + 1}")
        dofs = [model.joint(name).dofadr[0] for name in names]
        data.qvel[dofs] = np.append(frame[:, :2].T @ omega, q_dot[i])
        qacc[dofs] = np.append(frame[:, :2].T @ epsilon, q_ddot[i])
    mujoco.mj_forward(model, data)  # positions and velocities (and a qacc, replaced here)
    data.qacc[:] = qacc
    return rho, rho_dot, rho_ddot


def _closure_jacobians(model, data):
    """(J_platform(B_i) - J_piston(B_i)) for every leg, ``(6, 3, nv)``."""
    jacobians = []
    for i in range(6):
        point = data.xpos[model.body(f"piston{i + 1}").id].copy()
        j_platform, j_piston = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, j_platform, None, point, model.body("platform").id)
        mujoco.mj_jac(model, data, j_piston, None, point, model.body(f"piston{i + 1}").id)
        jacobians.append(j_platform - j_piston)
    return np.stack(jacobians)


def _mujoco_slide_forces(model, data):
    """Slide forces and spherical-joint forces that close the loops, from mj_inverse of the
    open tree (MuJoCo's own constraint solver switched off)."""
    flags = model.opt.disableflags
    model.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    try:
        mujoco.mj_inverse(model, data)
    finally:
        model.opt.disableflags = flags
    closure = _closure_jacobians(model, data).reshape(18, model.nv)
    slides = np.zeros((6, model.nv))
    for i in range(6):
        slides[i, model.joint(f"leg{i + 1}").dofadr[0]] = 1.0
    unknowns = np.linalg.solve(np.concatenate([closure, slides]).T, data.qfrc_inverse)
    return unknowns[18:], unknowns[:18].reshape(6, 3)


def _simulate(platform, legs, forces_on_half_steps):
    """MuJoCo's RK4 run of the closed chain from the planned state at t = 0 under slide forces
    tabulated every DT/2 (the stage times). Returns the platform's qpos after every step."""
    model = _model(platform, legs, planned_pose(jnp.zeros(())), dt=DT)
    data = mujoco.MjData(model)
    _set_closed_state(model, data, platform, planned_pose, jnp.zeros(()))

    def control(m, d):
        d.ctrl[:] = forces_on_half_steps[int(round(d.time / (DT / 2)))]

    qpos = []
    mujoco.set_mjcb_control(control)
    try:
        for _ in range(STEPS):
            mujoco.mj_step(model, data)
            qpos.append(data.qpos[:7].copy())
    finally:
        mujoco.set_mjcb_control(None)
    return np.array(qpos)


def _rotations(quaternions):
    out = np.zeros((len(quaternions), 9))
    for row, quat in zip(out, quaternions, strict=True):
        mujoco.mju_quat2Mat(row, quat)
    return out.reshape(-1, 3, 3)


def _forces_along_plan(platform, legs):
    def forces(t):
        r, rd, rdd = (
            planned_pose(t),
            jax.jacfwd(planned_pose)(t),
            jax.jacfwd(jax.jacfwd(planned_pose))(t),
        )
        return gsp_jax.actuator_forces(platform, r, rd, rdd, legs=legs)

    return forces


@pytest.fixture(scope="module")
def chain():
    platform, legs = random_platform(31), _random_legs(31)
    half_steps = jnp.asarray(np.arange(2 * STEPS + 1) * DT / 2)
    with_legs = jax.jit(jax.vmap(_forces_along_plan(platform, legs)))(half_steps)
    legless = jax.jit(jax.vmap(_forces_along_plan(platform, None)))(half_steps)
    return platform, legs, np.asarray(with_legs), np.asarray(legless)


@pytest.mark.parametrize("t", [0.0, 0.37, 1.1])
def test_mujoco_inverse_dynamics_with_legs(chain, t):
    platform, legs, _, _ = chain
    t = jnp.asarray(t)
    model = _model(platform, legs, planned_pose(t))
    data = mujoco.MjData(model)
    rho, rho_dot, rho_ddot = _set_closed_state(model, data, platform, planned_pose, t)
    # The state closes the loops: the pistons' tips move with the platform's anchors.
    closure = _closure_jacobians(model, data)
    assert np.max(np.abs(closure @ data.qvel)) < 1e-12
    assert np.max(np.abs(data.efc_pos[:18])) < 1e-12  # and MuJoCo sees no violation

    Q_mujoco, _ = _mujoco_slide_forces(model, data)
    Q = np.asarray(gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot, legs=legs))
    Q_legless = np.asarray(gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot))
    scale = np.max(np.abs(Q))
    np.testing.assert_allclose(Q, Q_mujoco, rtol=0, atol=1e-12 * scale)  # seen: 8e-16
    assert np.max(np.abs(Q_legless - Q_mujoco)) > 0.1 * scale  # the legs matter here


def test_planned_forces_drive_the_mujoco_chain_along_the_plan(chain):
    platform, legs, with_legs, legless = chain
    planned = np.asarray(jax.vmap(planned_pose)(jnp.asarray(np.arange(1, STEPS + 1) * DT)))[:, :3]

    def drift(forces):
        return np.max(np.linalg.norm(_simulate(platform, legs, forces)[:, :3] - planned, axis=1))

    assert drift(with_legs) < 1e-9  # metres, 0.2 s open loop (seen: 1e-11)
    assert drift(legless) > 0.05  # forces that leave the legs out (seen: 0.1 m)
    assert drift(1.01 * with_legs) > 1e-3


def test_forward_dynamics_with_legs_matches_mujoco(chain):
    """Both integrate the chain under the *legless* forces, a motion far from the plan."""
    platform, legs, _, legless = chain
    mujoco_qpos = _simulate(platform, legs, legless)
    t0 = jnp.zeros(())
    _, rho, _ = gsp_jax.forward_dynamics(
        platform,
        planned_pose(t0),
        jax.jacfwd(planned_pose)(t0),
        _forces_along_plan(platform, None),
        dt=DT,
        steps=STEPS,
        legs=legs,
    )
    rho = np.asarray(rho[1:])
    planned = np.asarray(jax.vmap(planned_pose)(jnp.asarray(np.arange(1, STEPS + 1) * DT)))
    assert np.max(np.abs(rho[:, :3] - planned[:, :3])) > 0.05  # far from the plan
    np.testing.assert_allclose(rho[:, :3], mujoco_qpos[:, :3], rtol=0, atol=1e-9)
    rotations = np.asarray(jax.vmap(gsp_jax.rotation_matrix)(rho[:, 3:]))
    np.testing.assert_allclose(rotations, _rotations(mujoco_qpos[:, 3:]), rtol=0, atol=1e-9)


def test_mujoco_slide_damping_is_the_viscous_friction(chain):
    """MuJoCo's slide-joint damping against JointFriction(viscous=...), legs included."""
    platform, legs, _, _ = chain
    damping = np.array([150.0, 300.0, 80.0, 220.0, 120.0, 260.0])
    t = jnp.asarray(0.37)
    model = _model(platform, legs, planned_pose(t), damping=damping)
    data = mujoco.MjData(model)
    rho, rho_dot, rho_ddot = _set_closed_state(model, data, platform, planned_pose, t)
    Q_mujoco, _ = _mujoco_slide_forces(model, data)
    friction = gsp_jax.JointFriction(viscous=damping)
    Q = np.asarray(
        gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot, legs=legs, friction=friction)
    )
    frictionless = np.asarray(gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot, legs=legs))
    scale = np.max(np.abs(Q))
    np.testing.assert_allclose(Q, Q_mujoco, rtol=0, atol=1e-12 * scale)
    assert np.max(np.abs(frictionless - Q_mujoco)) > 0.05 * scale  # the damping matters here
