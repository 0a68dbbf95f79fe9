"""MuJoCo as referee: the platform as a free body, driven open-loop by the computed forces.

Each leg pushes with Q_i(t) along its *actual* direction (from A_i to the simulated B_i), as a
force-controlled actuator would; the resulting wrench is applied at the centre of mass through
``xfrc_applied`` from MuJoCo's control callback, so that every RK4 stage sees the forces of its
own time and pose. Force-driven legs are a negative stiffness: open-loop drift grows
exponentially (here tenfold per 0.1 s), so the horizon is kept at 0.5 s (dt = 1e-4 s), and
the drift of the exact forces is compared with that of forces 5 % off and of forces computed
without gravity. A second test compares MuJoCo's accelerations under the planned wrench with
the planned ones, state by state, where there is no drift at all.
"""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from reference import random_platform

import gsp_jax

G = gsp_jax.STANDARD_GRAVITY
DT = 1e-4
HORIZON = 0.5


def planned_pose(t):
    center = jnp.array([0.1, -0.1, 2.2, 0.2, 0.3, -0.1])
    amplitude = jnp.array([0.05, 0.04, 0.06, 0.1, 0.08, 0.12])
    return center + amplitude * jnp.sin(jnp.array([3.0, 4.0, 5.0, 3.5, 4.5, 2.5]) * t)


def _states(t):
    return (
        jax.vmap(planned_pose)(t),
        jax.vmap(jax.jacfwd(planned_pose))(t),
        jax.vmap(jax.jacfwd(jax.jacfwd(planned_pose)))(t),
    )


def _model(platform):
    c, I = np.asarray(platform.com), np.asarray(platform.inertia)
    xml = f"""
    <mujoco>
      <option timestep="{DT}" gravity="0 0 {-G}" integrator="RK4"/>
      <worldbody>
        <body name="platform">
          <freejoint/>
          <inertial pos="{c[0]} {c[1]} {c[2]}" mass="{float(platform.mass)}"
            fullinertia="{I[0, 0]} {I[1, 1]} {I[2, 2]} {I[0, 1]} {I[0, 2]} {I[1, 2]}"/>
        </body>
      </worldbody>
    </mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def _leg_wrench(platform, qpos, Q):
    """World force and moment about the centre of mass of legs pushing with Q along A_i -> B_i."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, qpos[3:7])
    R = R.reshape(3, 3)
    arms = np.asarray(platform.platform_anchors) @ R.T
    legs = qpos[:3] + arms - np.asarray(platform.base_anchors)
    u = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    arms_from_com = arms - R @ np.asarray(platform.com)
    return np.concatenate([Q @ u, np.sum(np.cross(arms_from_com, Q[:, None] * u), axis=0)])


def set_state(data, rho, rho_dot):
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(gsp_jax.rotation_matrix(rho[3:])).ravel())
    omega_body = gsp_jax.motion_from_euler(rho, rho_dot, jnp.zeros(6)).omega_body
    data.qpos[:7] = np.concatenate([np.asarray(rho[:3]), quat])
    # Free joint: linear velocity of the body origin in the world, angular velocity in the body.
    data.qvel[:6] = np.concatenate([np.asarray(rho_dot[:3]), np.asarray(omega_body)])


def _simulate(platform, forces_on_half_steps):
    """Open-loop run; forces tabulated every DT/2 (the RK4 stage times). Returns the drift."""
    model = _model(platform)
    data = mujoco.MjData(model)
    body = model.body("platform").id
    rho, rho_dot, _ = _states(jnp.zeros(1))
    set_state(data, rho[0], rho_dot[0])

    def control(m, d):
        Q = forces_on_half_steps[int(round(d.time / (DT / 2)))]
        d.xfrc_applied[body] = _leg_wrench(platform, d.qpos, Q)

    steps = int(round(HORIZON / DT))
    planned = np.asarray(jax.vmap(planned_pose)(np.arange(1, steps + 1) * DT))[:, :3]
    drift = 0.0
    mujoco.set_mjcb_control(control)
    try:
        for k in range(steps):
            mujoco.mj_step(model, data)
            drift = max(drift, float(np.linalg.norm(data.qpos[:3] - planned[k])))
    finally:
        mujoco.set_mjcb_control(None)
    return drift


@pytest.fixture(scope="module")
def planned():
    platform = random_platform(21)
    t = np.arange(2 * int(round(HORIZON / DT)) + 1) * DT / 2
    exact = gsp_jax.actuator_forces_batch(platform, *_states(t))
    no_gravity = gsp_jax.actuator_forces_batch(platform, *_states(t), gravity=0.0)
    return platform, np.asarray(exact), np.asarray(no_gravity)


def test_planned_forces_track_the_trajectory(planned):
    platform, exact, no_gravity = planned
    drift_exact = _simulate(platform, exact)
    drift_off = _simulate(platform, 1.05 * exact)
    drift_no_gravity = _simulate(platform, no_gravity)
    assert drift_exact < 1e-9  # metres, over 0.5 s open loop (seen: 3e-12)
    assert drift_off > 1e-3
    assert drift_no_gravity > 1e-1
    assert drift_exact < 1e-6 * min(drift_off, drift_no_gravity)


def test_mujoco_accelerations_match_the_plan(planned):
    platform, _, _ = planned
    model = _model(platform)
    data = mujoco.MjData(model)
    body = model.body("platform").id
    t = np.linspace(0.0, 2.0, 40)
    rho, rho_dot, rho_ddot = _states(t)
    Q = np.asarray(gsp_jax.actuator_forces_batch(platform, rho, rho_dot, rho_ddot))
    for i in range(len(t)):
        set_state(data, rho[i], rho_dot[i])
        data.xfrc_applied[body] = _leg_wrench(platform, data.qpos, Q[i])
        mujoco.mj_forward(model, data)
        motion = gsp_jax.motion_from_euler(rho[i], rho_dot[i], rho_ddot[i])
        planned_acc = np.concatenate([motion.acceleration, motion.epsilon_body])
        np.testing.assert_allclose(data.qacc, planned_acc, rtol=0, atol=1e-9)
