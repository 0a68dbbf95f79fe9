"""The machine of a platform file as a self-contained MuJoCo model (MJCF), assembled at home.

The model: the base (a plate in the world body), the platform (a free body named ``platform``
with the file's mass, centre of mass and inertia), six legs as `gsp_jax.mjcf._legs` builds
them, the loops closed at B_i by ``connect`` equalities, one actuator per actuated joint named
``leg1`` … ``leg6`` (``"force"``: ctrl is Q, N or N m, gear 1, so the library's forces drive it
as they are; ``"position"``: a servo on the leg length or crank angle with stiffness ``kp``),
gravity along -z, keyframes ``home`` and any poses given. Parts the file gives no mass (a file
without a ``legs`` section, cranks, rods) are light (`LIGHT`: 1e-6 of the platform's mass for
pistons and cylinders, 1e-3 for cranks and rods) and gravity-compensated, so that the
library's forces for that file hold the model. A
``friction`` section's prismatic friction becomes the slides' damping (viscous) and friction
loss (Coulomb; MuJoCo's is dry, the library's a smoothed sign); its spherical-joint friction
has no joint to go on in MuJoCo's ``connect`` and is left out.

Limits: the slides' range is the stroke ``[leg_min, leg_max]``, the cranks' ``crank_limits``,
both less the encoders' offsets of a calibrated file (the joints' values are leg lengths and
crank angles, the limits bound the readings). The home pose and every keyframe pose must be
reachable by every leg (``ValueError`` naming the pose). The passive joints' cones are not
given to MuJoCo: its ball's range is measured from the joint's reference orientation, a
universal joint's two hinges bound a box, neither the library's cone about the joint's axis
(`gsp_jax.reachable` judges them). Geometry: capsules for the legs (``leg_diameter``, or a
share of the characteristic length) and discs for the base and the platform, without
contacts (``contype=0``), for MuJoCo's viewer.
"""

import functools
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ..actuation._rotary import Rotary
from ..forces._loads import STANDARD_GRAVITY
from ..io._atomic import replacing
from ..io._platform_files import Machine
from ..kinematics._kinematics import actuator_coordinates, characteristic_length, leg_vectors
from ..legs._legs import Legs
from ..platform._platform import Platform, actuator_limits
from ..poses._rotations import rotation_matrix
from ..reach._checks import CHECKS, reachable
from ..reach._home import home_pose
from ._legs import (
    LIGHT,
    ball_quaternion,
    frame,
    leg_frame,
    numbers,
    prismatic_leg,
    quat,
    rotary_leg,
    universal_angles,
)

ACTUATORS = ("force", "position")


def _machine(machine) -> Machine:
    if isinstance(machine, Platform):
        return Machine(machine)
    if not isinstance(machine, Machine):
        raise TypeError(f"machine: a Platform or a Machine, got {type(machine).__name__}")
    return machine


def _in_float64(function):
    """``function`` run with JAX in float64 and its platform argument's arrays cast to it: the
    model's geometry closes its loops to 1e-16 m whatever the session's default dtype (a
    scoped switch, not the global config)."""

    @functools.wraps(function)
    def wrapped(machine, *args, **kwargs):
        with jax.enable_x64(True):
            machine = _machine(machine)
            platform = jax.tree.map(lambda x: jnp.asarray(x, jnp.float64), machine.platform)
            if isinstance(platform.actuation, Rotary):  # unit axes again in float64
                platform = platform.replace(actuation=platform.actuation.astype(jnp.float64))
            return function(machine._replace(platform=platform), *args, **kwargs)

    return wrapped


def _pose(name, pose) -> np.ndarray:
    pose = np.asarray(pose, float)
    if pose.shape != (6,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"{name}: a finite pose (x, y, z, psi, theta, phi), m and rad (Z-X-Z)")
    return pose


def _leg_geometry(platform, pose):
    """At a pose: the actuator coordinates q, and for prismatic legs the unit legs u; for
    cranks the crank tips C and the rods' unit directions (world)."""
    pose = np.asarray(pose)
    q = np.asarray(actuator_coordinates(platform, pose))
    legs = np.asarray(leg_vectors(platform, pose))
    B = legs + np.asarray(platform.base_anchors)
    if platform.actuation.name == "rotary":
        C = np.asarray(platform.base_anchors) + np.asarray(platform.actuation.tips(q))
        rods = B - C
        return q, C, rods / np.linalg.norm(rods, axis=1, keepdims=True)
    return q, None, legs / np.linalg.norm(legs, axis=1, keepdims=True)


def _check(machine: Machine, actuators, kp, timestep, gravity):
    if actuators not in ACTUATORS:
        raise ValueError(f"actuators: one of {', '.join(ACTUATORS)}, got {actuators!r}")
    if actuators == "position" and not (kp is not None and np.isfinite(kp) and kp > 0):
        raise ValueError(f"kp: position actuators need a stiffness kp > 0, got {kp!r}")
    if not (np.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep: > 0 s, got {timestep!r}")
    if not np.isfinite(gravity):
        raise ValueError(f"gravity: a finite m/s², got {gravity!r}")
    kind = machine.platform.actuation.name
    if kind not in ("prismatic", "rotary"):
        raise ValueError(
            f"platform.actuation: MJCF export knows prismatic and rotary legs, got {kind}"
        )
    if (
        np.any(~np.isfinite(np.asarray(actuator_limits(machine.platform))))
        and actuators == "position"
    ):
        raise ValueError("actuators: position servos need the stroke limits (leg_min, leg_max)")


@_in_float64
def to_mjcf(
    machine: Machine | Platform,
    *,
    home=None,
    poses=None,
    actuators: str = "force",
    kp: float | None = None,
    gravity: float = STANDARD_GRAVITY,
    timestep: float = 1e-3,
    integrator: str = "RK4",
    constraint_time: float | None = None,
    model_name: str = "gsp_hexapod",
) -> str:
    """The machine as MJCF text (see the module), built and assembled at ``home`` (Z-X-Z, m and
    rad; default [`home_pose`][gsp_jax.home_pose]), a keyframe ``home`` and one per entry of
    ``poses`` (a dict name → pose, or a list: ``pose1``, ``pose2``, …).

    Args:
        machine: a [`Machine`][gsp_jax.Machine] (a platform file's) or a bare platform.
        actuators: ``"force"`` (ctrl = Q, N or N m; limited to the rated force where
            `Machine.ratings` has one) or ``"position"`` (ctrl = leg length or crank angle,
            stiffness ``kp``, N/m or N m/rad; ctrl limited to the stroke).
        gravity: m/s² along -z. timestep: s.
        integrator: MuJoCo's (``"RK4"``, ``"implicitfast"``, ``"Euler"``, ``"implicit"``).
        constraint_time: the loops' constraint time constant, s (MuJoCo's ``solref``; default
            twice the timestep, MuJoCo's least safe one; below it, its safety clamp is
            switched off). Their error grows as its square over the parts' mass.
    """
    _check(machine, actuators, kp, timestep, gravity)
    platform = machine.platform
    home = home_pose(platform) if home is None else _pose("home", home)
    named = _named_poses(poses)
    rotary = platform.actuation.name == "rotary"
    length = float(characteristic_length(platform))
    radius = (
        float(np.max(np.asarray(platform.leg_diameter))) / 2
        if np.any(np.asarray(platform.leg_diameter) > 0)
        else 0.02 * length
    )
    light = LIGHT[platform.actuation.name] * max(float(platform.mass), 1e-3)
    a = np.asarray(platform.base_anchors, float)
    b = np.asarray(platform.platform_anchors, float)
    _check_assembly(platform, "home", home)
    for key, pose in named.items():
        _check_assembly(platform, f"poses[{key!r}]", pose)
    q, C, u = _leg_geometry(platform, home)
    low, high = _coordinate_limits(platform)
    legs = machine.legs if machine.legs is not None else Legs()
    parts = np.stack([np.broadcast_to(np.asarray(x, float), (6,)) for x in legs], 1)
    friction = _friction(machine)
    bodies, closures = [], []
    stiff = 2 * timestep if constraint_time is None else float(constraint_time)
    if not (np.isfinite(stiff) and stiff > 0):
        raise ValueError(f"constraint_time: > 0 s, got {constraint_time!r}")
    solref = f'solref="{stiff:.17g} 1" solimp="0.9999 0.9999 0.001"'
    for i in range(6):
        n = i + 1
        if rotary:
            act = platform.actuation
            h = float(np.linalg.norm(C[i] - a[i]))
            crank = frame(np.asarray(act.crank_axes[i]), (C[i] - a[i]) / h)
            rod = leg_frame(u[i])
            L = float(np.asarray(act.rod_length)[i])
            bodies.append(
                rotary_leg(
                    n,
                    a[i],
                    crank,
                    rod,
                    float(q[i]),
                    h,
                    L,
                    (low[i], high[i]),
                    np.broadcast_to(np.asarray(act.crank_inertia), (6,))[i],
                    np.broadcast_to(np.asarray(act.rod_mass), (6,))[i],
                    light,
                    radius,
                )
            )
            closures.append(
                f'<connect name="leg{n}_top" body1="rod{n}" body2="platform" '
                f'anchor="0 0 {L:.17g}" {solref}/>'
            )
        else:
            bodies.append(
                prismatic_leg(
                    n,
                    a[i],
                    u[i],
                    float(q[i]),
                    parts[i],
                    (low[i], high[i]),
                    friction[i],
                    light,
                    radius,
                )
            )
            closures.append(
                f'<connect name="leg{n}_top" body1="platform" body2="piston{n}" '
                f'anchor="{numbers(b[i])}" {solref}/>'
            )
    keys = {"home": home, **named}
    keyframes = "".join(
        f'\n    <key name="{name}" qpos="{numbers(_qpos(platform, pose, home))}"/>'
        for name, pose in keys.items()
    )
    option = (
        f'<option timestep="{timestep:.17g}" gravity="0 0 {-gravity:.17g}" '
        f'integrator="{integrator}">\n    <flag refsafe="'
        f'{"disable" if stiff < 2 * timestep else "enable"}"/>\n  </option>'
    )
    return _document(
        machine,
        home,
        option=option,
        body="".join(bodies),
        equality="\n    ".join(closures),
        actuator=_actuators(machine, actuators, kp, low, high),
        keyframes=keyframes,
        name=model_name,
        sizes=(radius, length),
    )


def _coordinate_limits(platform):
    """The actuated joints' limits on their value q (leg length, crank angle): the readings'
    limits less the encoders' offsets (a calibrated file's readings are q + offsets)."""
    low, high = (jnp.broadcast_to(jnp.asarray(x), (6,)) for x in actuator_limits(platform))
    act = platform.actuation
    return (np.asarray(act.from_readings(platform, x), float) for x in (low, high))


def _check_assembly(platform, name, pose) -> None:
    """Every leg reaches its anchor at ``pose``, and the model's legs end at B_i there (the
    ``connect`` equalities close at the build configuration whatever it is, so they would not
    tell); ``ValueError`` naming the pose otherwise."""
    verdict = reachable(platform, pose[None])
    if not bool(np.asarray(verdict.margins)[0, CHECKS.index("unreachable")] >= 0):
        raise ValueError(f"{name}: a leg cannot reach its anchor at {np.round(pose, 6).tolist()}")
    q, C, u = _leg_geometry(platform, pose)
    B = np.asarray(leg_vectors(platform, pose)) + np.asarray(platform.base_anchors)
    if platform.actuation.name == "rotary":
        ends = C + np.asarray(platform.actuation.rod_length)[:, None] * u
    else:
        ends = np.asarray(platform.base_anchors) + q[:, None] * u
    gap = float(np.max(np.linalg.norm(ends - B, axis=1)))
    if not gap <= 1e-9 * max(1.0, float(characteristic_length(platform))):
        raise ValueError(f"{name}: the legs end {gap:.3g} m from their anchors")


def _named_poses(poses) -> dict:
    if poses is None:
        return {}
    items = (
        poses.items()
        if isinstance(poses, dict)
        else ((f"pose{k + 1}", pose) for k, pose in enumerate(poses))
    )
    named = {}
    for name, pose in items:
        if not str(name).replace("_", "").isalnum() or name == "home":
            raise ValueError(f"poses: a keyframe name of letters, digits and _, not {name!r}")
        named[str(name)] = _pose(f"poses[{name!r}]", pose)
    return named


def _friction(machine) -> np.ndarray:
    """(viscous, coulomb) per leg, ``(6, 2)``."""
    friction = machine.friction
    if friction is None:
        return np.zeros((6, 2))
    return np.stack(
        [np.broadcast_to(np.asarray(x, float), (6,)) for x in (friction.viscous, friction.coulomb)],
        1,
    )


def _actuators(machine, kind, kp, low, high) -> str:
    rated = machine.ratings.force_limit if machine.ratings is not None else None
    lines = []
    for i in range(6):
        n = i + 1
        if kind == "force":
            limit = (
                f'ctrlrange="{-rated[i]:.17g} {rated[i]:.17g}"'
                if rated is not None
                else 'ctrllimited="false"'
            )
            lines.append(f'<motor name="leg{n}" joint="leg{n}" gear="1" {limit}/>')
        else:
            force = f' forcerange="{-rated[i]:.17g} {rated[i]:.17g}"' if rated is not None else ""
            lines.append(
                f'<position name="leg{n}" joint="leg{n}" kp="{kp:.17g}" '
                f'ctrlrange="{low[i]:.17g} {high[i]:.17g}"{force}/>'
            )
    return "\n    ".join(lines)


def _document(machine, home, *, option, body, equality, actuator, keyframes, name, sizes) -> str:
    """The MJCF text around the legs' bodies, closures, actuators and keyframes."""
    radius, length = sizes
    platform = machine.platform
    c, I = np.asarray(platform.com, float), np.asarray(platform.inertia, float)
    a, b = np.asarray(platform.base_anchors, float), np.asarray(platform.platform_anchors, float)
    R = np.asarray(rotation_matrix(np.asarray(home[3:])))
    base_radius = 1.15 * float(np.max(np.linalg.norm(a[:, :2], axis=1)))
    plate_radius = 1.15 * float(np.max(np.linalg.norm(b[:, :2], axis=1)))
    thick = 0.5 * radius
    full = numbers([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
    return f"""<mujoco model="{name}">
  <!-- Written by gsp_jax from a platform file: SI units, radians; actuators leg1..leg6 act on
       the joints leg1..leg6 (leg lengths in m or crank angles in rad). -->
  <compiler angle="radian" autolimits="true"/>
  {option}
  <visual><global offwidth="1280" offheight="960"/></visual>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
    <default class="leg"><geom type="capsule" rgba="0.25 0.45 0.8 1"/></default>
    <default class="piston"><geom type="capsule" rgba="0.8 0.8 0.85 1"/></default>
    <default class="crank"><geom type="capsule" rgba="0.85 0.45 0.2 1"/></default>
  </default>
  <worldbody>
    <light pos="0 0 {4 * length:.17g}" dir="0 0 -1" diffuse="0.8 0.8 0.8"/>
    <geom name="base" type="cylinder" pos="0 0 {float(np.mean(a[:, 2])) - thick:.17g}" \
size="{base_radius:.17g} {thick:.17g}" rgba="0.35 0.35 0.4 1"/>
    <body name="platform" pos="{numbers(home[:3])}" quat="{numbers(quat(R))}">
      <freejoint name="platform"/>
      <inertial pos="{numbers(c)}" mass="{float(platform.mass):.17g}" fullinertia="{full}"/>
      <geom name="plate" type="cylinder" pos="0 0 {float(np.mean(b[:, 2])) + thick:.17g}" \
size="{plate_radius:.17g} {thick:.17g}" rgba="0.85 0.85 0.9 1"/>
    </body>{body}
  </worldbody>
  <equality>
    {equality}
  </equality>
  <actuator>
    {actuator}
  </actuator>
  <keyframe>{keyframes}
  </keyframe>
</mujoco>
"""


@_in_float64
def pose_qpos(machine: Machine | Platform, pose, *, home=None) -> np.ndarray:
    """MuJoCo's ``qpos`` of the exported model at ``pose`` (Z-X-Z, m and rad), the model built
    at ``home`` (default [`home_pose`][gsp_jax.home_pose]): the platform's free joint
    (position, then quaternion w, x, y, z), then leg by leg the universal joint's two angles
    and the leg length (prismatic), or the crank angle and the rod's ball quaternion (rotary);
    every loop closed at B_i."""
    platform = machine.platform
    pose = _pose("pose", pose)
    home = home_pose(platform) if home is None else _pose("home", home)
    return _qpos(platform, pose, home)


def _qpos(platform, pose, home) -> np.ndarray:
    q, C, u = _leg_geometry(platform, pose)
    q0, C0, u0 = _leg_geometry(platform, home)
    R = np.asarray(rotation_matrix(pose[3:]))
    values = [pose[:3], quat(R)]
    a = np.asarray(platform.base_anchors, float)
    for i in range(6):
        if platform.actuation.name == "rotary":
            axis = np.asarray(platform.actuation.crank_axes[i])
            h = np.linalg.norm(C0[i] - a[i])
            crank0 = frame(axis, (C0[i] - a[i]) / h)
            turn = q[i] - q0[i]
            spin = np.array(
                [[np.cos(turn), -np.sin(turn), 0], [np.sin(turn), np.cos(turn), 0], [0, 0, 1]]
            )
            rod_home = crank0 @ spin @ (crank0.T @ leg_frame(u0[i]))
            values += [[q[i]], ball_quaternion(rod_home, u[i])]
        else:
            values += [universal_angles(leg_frame(u0[i]), u[i]), [q[i]]]
    return np.concatenate([np.ravel(v) for v in values])


def write_mjcf(path, machine: Machine | Platform, **options) -> Path:
    """Write [`to_mjcf`][gsp_jax.mjcf.to_mjcf]'s model to ``path``, atomically (an existing file is
    replaced only by a complete one)."""
    text = to_mjcf(machine, **options)
    path = Path(path)
    with replacing(path) as f:
        f.write(text)
    return path
