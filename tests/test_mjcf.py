"""The MJCF export, checked with the exported file itself: MuJoCo loads it assembled at home and
at a keyframe pose (loops closed to 1e-9 m), the library's forces as ctrl hold it at rest and
drive it along a trajectory open-loop, and the legs' masses and friction in the file change the
forces it needs as the library's models say. (tests/test_mujoco_legs.py and
tests/test_mujoco_rotary.py run their inverse and forward dynamics on the export too.)"""

import json

import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from rotary_machines import LIMITS, desktop_rotary

import gsp_jax
from gsp_jax import cli
from gsp_jax.mjcf import to_mjcf

LEGS = {"m1": 0.05, "e1": 0.05, "i1_perp": 2e-4, "i1_axial": 1e-6}
LEGS |= {"m2": 0.03, "e2": 0.04, "i2_perp": 1e-4, "i2_axial": 1e-6}
FRICTION = {"viscous": 40.0}
DT, STEPS = 1e-3, 500  # the simulations: RK4, 0.5 s
AMPLITUDE = np.array([0.004, -0.003, 0.005, 0.03, 0.02, 0.04])  # m and rad
OMEGA = 2 * np.pi * 2.0  # rad/s


def _desktop():
    return gsp_jax.semi_regular_platform(
        0.12, 0.08, 0.15, 0.45, leg_min=0.17, leg_max=0.23, mass=1.0, inertia=1e-3 * np.eye(3)
    )


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A desktop positioner's file with legs, friction and a force rating, exported by the
    command with a keyframe pose, and MuJoCo's model of that file."""
    tmp = tmp_path_factory.mktemp("mjcf")
    platform = _desktop()
    data = gsp_jax.platform_to_dict(platform)
    data |= {"legs": LEGS, "friction": FRICTION, "force_limit": 80.0}
    (tmp / "desktop.json").write_text(json.dumps(data))
    home = gsp_jax.home_pose(platform)
    tilted = home + np.array([0.01, -0.005, 0.004, 0.1, 0.08, -0.05])
    out = tmp / "desktop.xml"
    args = ["export", "--platform", str(tmp / "desktop.json"), "--mjcf", str(out)]
    assert cli.main([*args, "--pose", *map(str, tilted)]) == 0
    machine = gsp_jax.load_machine(tmp / "desktop.json")
    return machine, home, tilted, mujoco.MjModel.from_xml_path(str(out)), tmp


def _leg_ends(model, data, kind):
    """Where MuJoCo's kinematics puts each leg's top, world frame ``(6, 3)``: a piston's
    origin, or a rod's far end (the ``connect`` equalities close at the build configuration
    whatever it is, so they do not tell)."""
    if kind == "prismatic":
        return np.stack([data.xpos[model.body(f"piston{i}").id] for i in range(1, 7)])
    ends = []
    for i in range(1, 7):
        rod = model.body(f"rod{i}").id
        length = 2 * model.body_ipos[rod][2]  # the rod's centre of mass is at its middle
        ends.append(data.xpos[rod] + data.xmat[rod].reshape(3, 3) @ [0.0, 0.0, length])
    return np.stack(ends)


def _anchors(platform, pose):
    R = np.asarray(gsp_jax.rotation_matrix(pose[3:]))
    return pose[:3] + np.asarray(platform.platform_anchors) @ R.T


def _residual(model, key):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
    mujoco.mj_forward(model, data)
    assert data.ne == 18  # six connect constraints, three rows each
    return float(np.max(np.abs(data.efc_pos[: data.ne]))), data


def test_exported_file_is_the_machine_assembled_at_home(exported, tmp_path, capsys):
    """Names, masses, ranges, damping and ctrl limits are the file's; home and the --pose
    keyframe close every loop (seen: 1e-16 m); a position servo without --kp is refused."""
    machine, home, tilted, model, tmp = exported
    for key, pose in (("home", home), ("pose1", tilted)):
        residual, data = _residual(model, key)
        assert residual <= 1e-9
        ends = _leg_ends(model, data, "prismatic")
        np.testing.assert_allclose(ends, _anchors(machine.platform, pose), atol=1e-12)
    np.testing.assert_allclose(data.xpos[model.body("platform").id], tilted[:3], atol=1e-15)
    assert [model.actuator(i).name for i in range(6)] == [f"leg{i}" for i in range(1, 7)]
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-80.0, 80.0]] * 6)
    assert model.body("platform").mass[0] == 1.0
    assert model.body("cylinder3").mass[0] == 0.05 and model.body("piston3").mass[0] == 0.03
    slide = model.joint("leg2")
    np.testing.assert_allclose(model.jnt_range[slide.id], [0.17, 0.23])
    assert model.dof_damping[slide.dofadr[0]] == 40.0
    np.testing.assert_allclose(  # the slides read the leg lengths
        data.qpos[[model.joint(f"leg{i}").qposadr[0] for i in range(1, 7)]],
        gsp_jax.leg_lengths(machine.platform, tilted),
        atol=1e-12,
    )
    args = ["export", "--platform", str(tmp / "desktop.json"), "--mjcf", str(tmp_path / "x.xml")]
    assert cli.main([*args, "--actuators", "position"]) == 2
    assert "--kp" in capsys.readouterr().err and not (tmp_path / "x.xml").exists()


def _planned(t):
    """Rest to motion: ρ = home + A (1 - cos ωt), ρ̇(0) = 0 (the keyframe's rest state)."""
    t = np.asarray(t, float)[:, None]
    home = gsp_jax.home_pose(_desktop()) + np.array([0, 0, 0, 0, 0.1, 0])  # off θ = 0
    return (
        home + AMPLITUDE * (1 - np.cos(OMEGA * t)),
        AMPLITUDE * OMEGA * np.sin(OMEGA * t),
        AMPLITUDE * OMEGA**2 * np.cos(OMEGA * t),
    )


def _drive(model, home_key, forces_on_half_steps):
    """RK4 from the keyframe at rest under ctrl tabulated every DT/2; the platform's largest
    distance from the plan (m)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(home_key).id)
    planned = _planned(np.arange(1, STEPS + 1) * DT)[0][:, :3]

    def control(m, d):
        d.ctrl[:] = forces_on_half_steps[int(round(d.time / (DT / 2)))]

    error = 0.0
    mujoco.set_mjcb_control(control)
    try:
        for k in range(STEPS):
            mujoco.mj_step(model, data)
            error = max(error, float(np.linalg.norm(data.qpos[:3] - planned[k])))
    finally:
        mujoco.set_mjcb_control(None)
    return error


def test_library_forces_drive_the_exported_file_along_a_trajectory(exported):
    """2 Hz, ±5 mm and ±0.04 rad from rest, 0.5 s open loop on the file's model built at the
    motion's first pose: the library's forces with the file's legs and friction track it within
    1e-6 m (seen: 4.3e-8 m); leaving out the legs' masses (tens of grams) or the friction
    drifts > 1e-4 m (seen: 4.8e-3 m, 1.8e-2 m), no ctrl > 1e-2 m (seen: 2.7e-2 m)."""
    machine, _, _, _, _ = exported
    start = _planned([0.0])[0][0]
    model = mujoco.MjModel.from_xml_string(to_mjcf(machine, home=start, timestep=DT))
    states = tuple(jnp.asarray(x) for x in _planned(np.arange(2 * STEPS + 1) * DT / 2))

    def forces(**parts):
        return np.asarray(gsp_jax.actuator_forces_batch(machine.platform, *states, **parts))

    full = forces(legs=machine.legs, friction=machine.friction)
    drifts = {
        "full": _drive(model, "home", full),
        "no legs": _drive(model, "home", forces(friction=machine.friction)),
        "no friction": _drive(model, "home", forces(legs=machine.legs)),
        "no ctrl": _drive(model, "home", 0 * full),
    }
    assert drifts["full"] < 1e-6
    assert min(drifts["no legs"], drifts["no friction"]) > 1e-4
    assert drifts["no ctrl"] > 1e-2


def test_light_parts_hold_the_library_forces_at_rest():
    """Files without masses for the legs' parts (a bare prismatic file, a servo platform
    without crank inertia or rod mass): the light, gravity-compensated parts let the library's
    static forces hold the platform within 1e-6 of the machine's size over 1 s at the default
    timestep (seen: 1.5e-8 m, 1.1e-6 m), where no ctrl lets it fall > 1e-2 m within 0.25 s;
    the cranks' hinges read the crank angles, their ranges are the crank limits."""
    for platform, bound in [(_desktop(), 2e-7), (desktop_rotary(), 2e-6)]:
        home = gsp_jax.home_pose(platform)
        model = mujoco.MjModel.from_xml_string(to_mjcf(platform))
        residual, data = _residual(model, "home")
        assert residual <= 1e-9
        Q = np.asarray(gsp_jax.actuator_forces(platform, home, np.zeros(6), np.zeros(6)))
        falls = []
        for ctrl, steps in [(Q, 1000), (0 * Q, 250)]:
            mujoco.mj_resetDataKeyframe(model, data, 0)
            data.ctrl[:] = ctrl
            error = 0.0
            for _ in range(steps):
                mujoco.mj_step(model, data)
                error = max(error, float(np.linalg.norm(data.qpos[:3] - home[:3])))
            falls.append(error)
        assert falls[0] < bound and falls[1] > 1e-2, falls
    hinges = [model.joint(f"leg{i}") for i in range(1, 7)]
    mujoco.mj_resetDataKeyframe(model, data, 0)
    np.testing.assert_allclose(
        data.qpos[[h.qposadr[0] for h in hinges]],
        gsp_jax.actuator_coordinates(platform, home),
        atol=1e-12,
    )
    np.testing.assert_allclose(model.jnt_range[[h.id for h in hinges]], [LIMITS] * 6)


def test_rotary_keyframes_and_calibrated_ranges():
    """A servo platform's keyframe away from home puts every rod's end on its anchor (MuJoCo's
    kinematics, not the closures' residual); a calibrated file's ranges are on the joints'
    values (crank angles = readings - offsets); a pose no rod reaches is refused by name."""
    platform = desktop_rotary(crank_inertia=2e-5, rod_mass=0.01)
    offsets = np.array([0.02, -0.01, 0.0, 0.03, -0.02, 0.01])
    platform = platform.replace(leg_offsets=offsets)
    home = gsp_jax.home_pose(platform)
    tilted = home + np.array([0.008, -0.006, 0.005, 0.15, 0.1, -0.2])
    model = mujoco.MjModel.from_xml_string(to_mjcf(platform, poses={"tilted": tilted}))
    for key, pose in (("home", home), ("tilted", tilted)):
        _, data = _residual(model, key)
        np.testing.assert_allclose(
            _leg_ends(model, data, "rotary"), _anchors(platform, pose), atol=1e-12
        )
        hinges = [model.joint(f"leg{i}").qposadr[0] for i in range(1, 7)]
        np.testing.assert_allclose(
            data.qpos[hinges], gsp_jax.actuator_coordinates(platform, pose), atol=1e-12
        )
    ranges = model.jnt_range[[model.joint(f"leg{i}").id for i in range(1, 7)]]
    np.testing.assert_allclose(ranges, np.array(LIMITS)[None] - offsets[:, None], atol=1e-15)
    with pytest.raises(ValueError, match="poses\\['far'\\]: a leg cannot reach"):
        to_mjcf(platform, poses={"far": home + np.array([0, 0, 0.2, 0, 0, 0])})
