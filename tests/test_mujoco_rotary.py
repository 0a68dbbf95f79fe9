"""MuJoCo as referee for rotary (6-RSS) legs, on the library's own MJCF export
(`gsp_jax.mjcf.to_mjcf`): each leg a crank on a hinge about u_i at its pivot
a_i and a rod on a ball joint at the crank's tip C_i, closed on the platform (a free body) at
B_i by a stiff ``connect`` constraint; six ``motor`` actuators (gear 1) on the hinges take the
library's torques open-loop, tabulated every DT/2 (the RK4 stage times) by one
``actuator_forces_batch`` call.

The model follows `gsp_jax.Rotary`'s conventions and is built at the motion's first pose, so
every ball joint is at the identity there (the rod frame's z axis along C_i -> B_i) and every
hinge at its crank angle q(0) (its ``ref``; the crank frame's z axis is u_i, its x axis the
crank at q(0), so a positive hinge turn turns the crank by the right-hand rule about +u_i, as
a positive q does). The crank: a light, gravity-compensated mass at the fixed pivot and the
inertia I about every axis through it (only the one about the shaft does work; equal values
keep MuJoCo's triangle inequality), so gravity does no work on it. The rod: the mass m at the
midpoint, m L²/12 across it and 1e-3 of that along it; started without spin about its own
axis, an axisymmetric rod keeps none (the ball joints' forces act on the axis), so the axial
inertia carries no energy and the rod is the library's uniform slender rod.

Initial velocities, set exactly rather than left to MuJoCo's constraint projection: the free
joint from the planned pose rates, the hinges q̇ = jvp of ``actuator_coordinates`` along ρ̇,
and each ball joint the rod's angular velocity without spin, ω = r × (Ḃ - Ċ) / |r|²
(r = B - C; Ċ and Ḃ by the same jvp), less the crank's q̇ u_i, in the rod's frame (MuJoCo's
ball-joint velocity). MuJoCo then sees no violation of the closures in position or velocity
(< 1e-12).

What limits the comparison: torque-driven legs are an open-loop negative stiffness (errors
grow two- to fourfold per 0.125 s here), and MuJoCo's constraints are soft: their regulariser
scales with the inverse inertia of what they join, so their error grows as (solref time
constant)² / (parts' mass). For the desktop machine's parts (cranks 2e-5 kg m², rods 10 g) it
is invisible (the pose within 6e-10 m over 0.5 s); for near-massless parts it is what bounds
the check (`test_massless_torques_drive_near_massless_parts`).
"""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from rotary_machines import HOME, desktop_rotary
from test_mujoco import set_state

import gsp_jax
from gsp_jax.mjcf import to_mjcf

G = gsp_jax.STANDARD_GRAVITY
DT, STEPS = 1e-4, 5000  # RK4, 0.5 s open loop
SOLREF = 5e-5  # s, the constraints' time constant, below 2 DT: the export then switches
# MuJoCo's refsafe off (2e-5 s diverges at this DT)
SIZE = 0.1  # m, the machine's size (pivot circle radius; plate radius 0.08 m, rods 0.13 m)
#: Crank inertia (kg m²) and rod mass (kg): the desktop machine's, and 1e-4 of them.
MASSIVE = (2e-5, 0.01)
TINY = (2e-9, 1e-6)

# About HOME, tilted 0.12 rad off Z-X-Z's singular theta = 0 (as rotary_machines.motion does):
# ±2-4 mm, ±0.04-0.06 rad at 1-1.8 Hz: up to 0.04 m/s, 0.4 rad/s; 0.5 m/s², 4 rad/s².
CENTER = HOME + np.array([0.0, 0.0, 0.0, 0.0, 0.12, 0.0])
AMPLITUDE = np.array([0.003, 0.002, 0.004, 0.05, 0.04, 0.06])
FREQUENCY = np.array([7.0, 9.0, 11.0, 8.0, 10.0, 6.0])  # rad/s


def planned_states(t):
    """ρ, ρ̇, ρ̈ of the planned motion at the times ``t`` (analytic), ``(n, 6)`` each."""
    phase = FREQUENCY * np.asarray(t, float)[:, None]
    return (
        CENTER + AMPLITUDE * np.sin(phase),
        AMPLITUDE * FREQUENCY * np.cos(phase),
        -AMPLITUDE * FREQUENCY**2 * np.sin(phase),
    )


def _legs(platform, rho):
    """Crank angles q, crank tips C and platform anchors B (world frame) at the pose ρ."""
    q = gsp_jax.actuator_coordinates(platform, rho)
    B = rho[None, :3] + platform.platform_anchors @ gsp_jax.rotation_matrix(rho[3:]).T
    return q, platform.base_anchors + platform.actuation.tips(q), B


def _model(crank_inertia, rod_mass, rho0):
    """The desktop machine with these parts as the library exports it, built at ``rho0``, with
    the stiffer constraints of this file (``SOLREF``'s time constant)."""
    platform = desktop_rotary(crank_inertia=crank_inertia, rod_mass=rod_mass)
    xml = to_mjcf(platform, home=np.asarray(rho0), timestep=DT, constraint_time=SOLREF)
    return mujoco.MjModel.from_xml_string(xml)


def _set_initial_state(model, data, platform, rho, rho_dot):
    """The planned state at t = 0 in the model built there (hinges at zero, balls at identity)."""
    (q, C, B), (q_dot, C_dot, B_dot) = (
        [np.asarray(x) for x in xs]
        for xs in jax.jvp(
            lambda r: _legs(platform, r), (jnp.asarray(rho),), (jnp.asarray(rho_dot),)
        )
    )
    mujoco.mj_resetData(model, data)
    set_state(data, rho, rho_dot)  # the free joint: qpos[:7], qvel[:6]
    mujoco.mj_kinematics(model, data)  # the rods' frames
    u = np.asarray(platform.actuation.crank_axes)
    for i in range(6):
        r = B[i] - C[i]
        omega = np.cross(r, B_dot[i] - C_dot[i]) / (r @ r)  # the rod's, without spin
        rod_frame = data.xmat[model.body(f"rod{i + 1}").id].reshape(3, 3)
        ball = model.joint(f"leg{i + 1}_rod").dofadr[0]
        data.qvel[model.joint(f"leg{i + 1}").dofadr[0]] = q_dot[i]
        data.qvel[ball : ball + 3] = rod_frame.T @ (omega - q_dot[i] * u[i])
    mujoco.mj_forward(model, data)


def _simulate(platform, parts, torques_on_half_steps):
    """MuJoCo's RK4 run from the planned state at t = 0; the platform's qpos after each step
    and the crank angles q at the end."""
    rho, rho_dot, _ = (x[0] for x in planned_states([0.0]))
    model = _model(*parts, rho)
    data = mujoco.MjData(model)
    _set_initial_state(model, data, platform, rho, rho_dot)
    assert np.max(np.abs(data.efc_pos)) < 1e-12  # m: the loops closed (seen: 3e-17)
    assert np.max(np.abs(data.efc_vel)) < 1e-12  # m/s: and moving with the plate (seen: 2e-16)

    def control(m, d):
        d.ctrl[:] = torques_on_half_steps[int(round(d.time / (DT / 2)))]

    qpos = []
    mujoco.set_mjcb_control(control)
    try:
        for _ in range(STEPS):
            mujoco.mj_step(model, data)
            qpos.append(data.qpos[:7].copy())
    finally:
        mujoco.set_mjcb_control(None)
    hinges = [model.joint(f"leg{i + 1}").qposadr[0] for i in range(6)]
    return np.array(qpos), data.qpos[hinges]  # the export's hinges read the crank angle


def _tracking_errors(qpos):
    """Position error (m) and rotation angle (rad) of MuJoCo's platform from the plan, per step."""
    rho = planned_states(np.arange(1, STEPS + 1) * DT)[0]
    planned = np.asarray(jax.vmap(gsp_jax.rotation_matrix)(jnp.asarray(rho[:, 3:])))
    simulated = np.zeros((STEPS, 9))
    for row, quat in zip(simulated, qpos[:, 3:], strict=True):
        mujoco.mju_quat2Mat(row, quat)
    relative = simulated.reshape(-1, 3, 3) @ planned.transpose(0, 2, 1)
    skew = relative - relative.transpose(0, 2, 1)
    sine = 0.5 * np.linalg.norm(np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], 1), axis=1)
    return np.linalg.norm(qpos[:, :3] - rho[:, :3], axis=1), np.arcsin(np.minimum(sine, 1.0))


@pytest.fixture(scope="module")
def torques():
    """The torques on the half steps: the desktop machine with its parts, and without."""
    states = planned_states(np.arange(2 * STEPS + 1) * DT / 2)
    massive = desktop_rotary(crank_inertia=MASSIVE[0], rod_mass=MASSIVE[1])
    massless = desktop_rotary()
    with_parts = gsp_jax.actuator_forces_batch(massive, *states, backend="vmap")
    without = gsp_jax.actuator_forces_batch(massless, *states, backend="vmap")
    return massive, massless, np.asarray(with_parts), np.asarray(without)


def _final_crank_angles(platform):
    rho_end = planned_states([STEPS * DT])[0][0]
    return np.asarray(gsp_jax.actuator_coordinates(platform, jnp.asarray(rho_end)))


def test_torques_with_parts_drive_the_desktop_machine_along_the_plan(torques):
    """Cranks 2e-5 kg m², 10 g rods, 0.8 kg plate, 0.5 s open loop. Bounds:

    - the library's torques: the pose within 1e-8 m (1e-7 of the machine's size) and 2e-7 rad,
      the cranks within 1e-6 rad at the end (seen: 5.8e-10 m, 1.4e-8 rad, 4.4e-8 rad; MuJoCo's
      side: 8.2e-10 m at DT = 5e-5 s, 1.9e-9 m with SOLREF 2e-5 s too, unchanged by a
      solver tolerance of 1e-14);
    - the parts' terms 1 % off: > 5e-4 m (seen: 1.3e-3 m), so the drift above leaves room for
      an error of at most ~5e-9 of them (the drift being about linear at these sizes);
    - torques leaving the parts out (the same machine's with crank_inertia = rod_mass = 0, up
      to 3.6 mN m off torques up to 62 mN m): > 1e-2 m (seen: 2.4e-2 m, 0.44 rad).
    """
    massive, _, with_parts, without = torques
    qpos, q_end = _simulate(massive, MASSIVE, with_parts)
    position, angle = _tracking_errors(qpos)
    assert np.max(position) < 1e-7 * SIZE
    assert np.max(angle) < 2e-7
    np.testing.assert_allclose(q_end, _final_crank_angles(massive), rtol=0, atol=1e-6)  # rad

    off, _ = _simulate(massive, MASSIVE, without + 1.01 * (with_parts - without))
    ignored, _ = _simulate(massive, MASSIVE, without)
    drift_off, drift_ignored = (np.max(_tracking_errors(x)[0]) for x in (off, ignored))
    assert drift_off > 5e-4
    assert drift_ignored > 1e-2
    assert np.max(position) < 1e-5 * drift_ignored


def test_massless_torques_drive_near_massless_parts(torques):
    """The massless library (no moving parts: the same torques as the parts-ignored ones
    above) against MuJoCo's parts at 1e-4 of the desktop machine's (cranks 2e-9 kg m², rods
    1 mg), about the size that keeps MuJoCo's error smallest. Two errors of ~1e-5 m remain:

    - the tiny parts' own inertia, which the massless torques leave out: seen 1.9e-4 m with
      parts at 1e-3 of the desktop machine's, so ~1.9e-5 m at 1e-4;
    - MuJoCo's softness, ∝ 1 / parts' mass: the library's own torques for these very parts
      drift 1.3e-5 m (1.3e-6 m at 1e-3 of the desktop parts, 1.3e-4 m at 1e-5).

    Here they partly cancel (seen: 6.8e-6 m, 2.0e-4 rad, the cranks 6.4e-4 rad at the end;
    5.7e-7 m at 0.125 s, 1.8e-6 m at 0.25 s); the bounds hold for their sum: 5e-5 m (5e-4 of
    the machine's size), 1e-3 rad, 3e-3 rad. The same torques drive the desktop machine's
    parts 2.4e-2 m off (the test above).
    """
    _, massless, _, without = torques
    qpos, q_end = _simulate(massless, TINY, without)
    position, angle = _tracking_errors(qpos)
    assert np.max(position) < 5e-4 * SIZE
    assert np.max(angle) < 1e-3
    np.testing.assert_allclose(q_end, _final_crank_angles(massless), rtol=0, atol=3e-3)  # rad
