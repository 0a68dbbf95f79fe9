"""The six legs as MuJoCo bodies, and their joints' values at a pose.

Prismatic leg i: a cylinder body at A_i whose frame has z along the leg at the build pose and x
across it, horizontal (``z_world × u``); a universal joint (hinges ``leg{i}_base_u`` about x,
then ``leg{i}_base_v`` about y, both 0 at the build pose); the piston body on the slide joint
``leg{i}`` along z, whose value is the leg length (``ref`` at the build pose's). Rotary leg i:
a crank body at the pivot A_i, z along the shaft u_i and x along the crank at the build pose,
on the hinge ``leg{i}`` whose value is the crank angle q_i (``ref``); the rod body at the crank
tip on the ball ``leg{i}_rod``, z along the rod. The loops close at B_i by ``connect``
equalities (the platform's ball joints). Names count legs from 1, as the library's columns do.
"""

import jax.numpy as jnp
import numpy as np

from ..poses._parametrisations import coordinates_from_rotation

#: Mass of a part the file gives none for, as a share of the platform's, per kind of leg;
#: such parts are gravity-compensated. Light enough not to change the library's massless
#: forces much (their inertia is what is left), heavy enough for MuJoCo's soft loop
#: constraints, whose error grows as their time constant² over the parts' mass: at the
#: default timestep, a desktop platform held by its static forces stays within 1.5e-8 m
#: (pistons, 1e-6) and 1.1e-6 m (cranks and rods, 1e-3; 1.1e-3 m at 1e-6).
LIGHT = {"prismatic": 1e-6, "rotary": 1e-3}


def frame(z, x_hint) -> np.ndarray:
    """The rotation whose z axis is ``z`` and whose x axis is ``x_hint`` made perpendicular."""
    z = z / np.linalg.norm(z)
    x = x_hint - (x_hint @ z) * z
    if np.linalg.norm(x) < 1e-9:
        x = np.eye(3)[int(np.argmin(np.abs(z)))]
        x = x - (x @ z) * z
    x = x / np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def leg_frame(u) -> np.ndarray:
    """A cylinder's frame: z along ``u``, x horizontal across it (``z_world × u``)."""
    return frame(u, np.cross([0.0, 0.0, 1.0], u))


def quat(R) -> np.ndarray:
    """The unit quaternion ``(w, x, y, z)`` of a rotation matrix (the library's conversion)."""
    q = np.asarray(coordinates_from_rotation(jnp.asarray(R, jnp.float64), "quaternion"))
    return q / np.linalg.norm(q)


def numbers(values) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(values))


def body_mass(mass, inertia_perp, inertia_axial, light_mass, length):
    """``(mass, perp, axial, gravcomp)``: a part's, or a light, gravity-compensated stand-in
    where the file gives it no mass; inertias floored to keep MuJoCo's mass matrix regular."""
    if mass <= 0:
        perp = light_mass * length**2 / 12
        return light_mass, perp, 1e-3 * perp, True
    floor = 1e-12 * mass * length**2
    return mass, max(inertia_perp, floor), max(inertia_axial, floor), False


def prismatic_leg(i, a, u, q, parts, limits, friction, light_mass, radius) -> str:
    """The bodies of prismatic leg ``i`` (1-based) built along ``u`` (unit, world) at length
    ``q``: ``parts`` (m1, e1, i1_perp, i1_axial, m2, e2, i2_perp, i2_axial) of this leg,
    ``limits`` (low, high) of the stroke (±inf: none), ``friction`` (viscous, coulomb)."""
    m1, e1, i1p, i1a, m2, e2, i2p, i2a = (float(x) for x in parts)
    m1, i1p, i1a, comp1 = body_mass(m1, i1p, i1a, light_mass, q)
    m2, i2p, i2a, comp2 = body_mass(m2, i2p, i2a, light_mass, q)
    low, high = limits
    limited = f' range="{low:.17g} {high:.17g}"' if np.isfinite(low) and np.isfinite(high) else ""
    viscous, coulomb = friction
    return f"""
    <body name="cylinder{i}" pos="{numbers(a)}" quat="{numbers(quat(leg_frame(u)))}"\
{' gravcomp="1"' if comp1 else ""}>
      <joint name="leg{i}_base_u" type="hinge" axis="1 0 0"/>
      <joint name="leg{i}_base_v" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 {e1:.17g}" mass="{m1:.17g}" diaginertia="{i1p:.17g} {i1p:.17g} \
{i1a:.17g}"/>
      <geom class="leg" fromto="0 0 0 0 0 {0.6 * q:.17g}" size="{radius:.17g}"/>
      <body name="piston{i}" pos="0 0 {q:.17g}"{' gravcomp="1"' if comp2 else ""}>
        <joint name="leg{i}" type="slide" axis="0 0 1" ref="{q:.17g}"{limited} \
damping="{viscous:.17g}" frictionloss="{coulomb:.17g}"/>
        <inertial pos="0 0 {-e2:.17g}" mass="{m2:.17g}" diaginertia="{i2p:.17g} {i2p:.17g} \
{i2a:.17g}"/>
        <geom class="piston" fromto="0 0 {-0.5 * q:.17g} 0 0 0" size="{0.6 * radius:.17g}"/>
      </body>
    </body>"""


def rotary_leg(i, a, crank, rod, q, h, L, limits, inertia, rod_mass, light_mass, radius) -> str:
    """The bodies of rotary leg ``i`` (1-based) at crank angle ``q``: ``crank`` the crank
    body's frame (world), ``rod`` the rod's, ``h`` and ``L`` the crank and rod lengths."""
    comp = ' gravcomp="1"'
    crank_inertia = float(inertia) if inertia > 0 else light_mass * h**2 / 12
    m, perp, axial, rod_comp = body_mass(
        float(rod_mass), float(rod_mass) * L**2 / 12, 0.0, light_mass, L
    )
    low, high = limits
    return f"""
    <body name="crank{i}" pos="{numbers(a)}" quat="{numbers(quat(crank))}"{comp}>
      <joint name="leg{i}" type="hinge" axis="0 0 1" ref="{q:.17g}" \
range="{low:.17g} {high:.17g}"/>
      <inertial pos="0 0 0" mass="{light_mass:.17g}" diaginertia="{crank_inertia:.17g} \
{crank_inertia:.17g} {crank_inertia:.17g}"/>
      <geom class="crank" fromto="0 0 0 {h:.17g} 0 0" size="{radius:.17g}"/>
      <body name="rod{i}" pos="{h:.17g} 0 0" quat="{numbers(quat(crank.T @ rod))}"\
{comp if rod_comp else ""}>
        <joint name="leg{i}_rod" type="ball"/>
        <inertial pos="0 0 {L / 2:.17g}" mass="{m:.17g}" diaginertia="{perp:.17g} \
{perp:.17g} {max(axial, 1e-3 * perp):.17g}"/>
        <geom class="leg" fromto="0 0 0 0 0 {L:.17g}" size="{0.6 * radius:.17g}"/>
      </body>
    </body>"""


def universal_angles(frame0, u) -> tuple[float, float]:
    """The hinges' angles (about x, then y of ``frame0``) that turn its z onto ``u``."""
    w = frame0.T @ u
    return float(np.arctan2(-w[1], w[2])), float(np.arcsin(np.clip(w[0], -1.0, 1.0)))


def ball_quaternion(parent, z_new) -> np.ndarray:
    """The ball's quaternion turning its body's z (``parent`` its frame at zero) onto
    ``z_new`` (world) by the least rotation."""
    w = parent.T @ z_new
    w = w / np.linalg.norm(w)
    axis = np.cross([0.0, 0.0, 1.0], w)
    sine, cosine = np.linalg.norm(axis), w[2]
    if sine < 1e-15:
        return np.array([1.0, 0.0, 0.0, 0.0]) if cosine > 0 else np.array([0.0, 1.0, 0.0, 0.0])
    angle = np.arctan2(sine, cosine)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis / sine])
