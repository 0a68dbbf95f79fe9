"""The actuation seam: everything that depends on how a leg is driven, behind one interface.

A leg joins the base anchor A_i (world frame) to the platform anchor B_i; its actuator has one
coordinate q_i. How q_i enters the position equation Ψ (1), how it follows from a pose in
closed form, what the actuator's encoder reads, which readings are allowed, and which moving
bodies the leg has (`Actuation.leg_bodies`), is the actuation's. Everything else —
the forces of (15) by both methods, forward kinematics, singularity measures, sweeps, design,
calibration, tolerance and the command line — is written once against this interface, and
`jax.jvp` of `Actuation.psi` gives ∂Ψ/∂q wherever a subclass does not say it in closed
form.

An actuation is a pytree carried by the [`Platform`][gsp_jax.Platform]: its class is static
(part of the tree's structure, so a jitted function compiles once per kind), its parameters
are array leaves, so gradients reach them. Subclass it as a frozen dataclass registered with
`jax.tree_util.register_dataclass` (see `Prismatic`).
"""

import jax
import jax.numpy as jnp
from jax import Array


class Actuation:
    """How a leg is driven. Every method acts on one pose (batch with ``jax.vmap``).

    Class attributes:
        name: the kind's name, as platform files write it.
        coordinate_unit: the unit of q (``"m"``, ``"rad"``).
        force_unit: the unit of the actuator's generalised force Q, dual to q (``"N"``,
            ``"N m"``).
    """

    name: str = "actuation"
    coordinate_unit: str = "m"
    force_unit: str = "N"
    #: Whether each leg is a cylinder and a piston on the line A_i B_i, joined by a prismatic
    #: joint: the bodies [`Legs`][gsp_jax.Legs] gives masses to and the joints
    #: [`JointFriction`][gsp_jax.JointFriction] models (their models, in ``gsp_jax.legs``,
    #: refuse a platform whose actuation says otherwise).
    leg_bodies: bool = False
    #: Whether every actuator coordinate is positive (a length): forward kinematics then
    #: refuses coordinates that are not.
    positive_coordinates: bool = False
    #: Whether the actuation's own parts (cranks, rods) carry mass: the forces and Lagrange's
    #: equations then add `parts_wrench` and `parts_energies`.
    moving_parts: bool = False
    #: Whether ∂Ψ_i/∂q_i can vanish inside the workspace (a crank at its dead centre): design
    #: optimisation then weighs the actuators' authority with the platform's conditioning.
    serial_singularities: bool = False

    def psi(self, platform, q: Array, legs_world: Array) -> Array:
        """Ψ_i(q, ρ) of the paper's eq. (1), ``(6,)``, given q ``(6,)`` and the leg vectors
        ``legs_world = p + R b_i - a_i`` (world frame, m, ``(6, 3)``); zero where they agree."""
        raise NotImplementedError

    def coordinates(self, platform, legs_world: Array) -> Array:
        """Inverse kinematics in closed form: the q ``(6,)`` at which Ψ vanishes for these leg
        vectors (on the branch the kind documents)."""
        raise NotImplementedError

    def psi_q_derivative(self, platform, q: Array, legs_world: Array) -> Array:
        """The diagonal of ∂Ψ/∂q, ``(6,)`` (Ψ_i depends on q_i alone), by `jax.jvp` of
        `psi`; a subclass may give it in closed form."""
        return jax.jvp(lambda c: self.psi(platform, c, legs_world), (q,), (jnp.ones_like(q),))[1]

    def readings(self, platform, q: Array) -> Array:
        """What the actuators' encoders read at coordinates q (``(..., 6)``): the numbers
        the controller limits and calibration fits."""
        raise NotImplementedError

    def from_readings(self, platform, readings: Array) -> Array:
        """The coordinates q at which the encoders read ``readings`` (`readings`' inverse)."""
        raise NotImplementedError

    def limits(self, platform) -> tuple[Array, Array]:
        """The allowed readings ``(lower, upper)``, each ``(6,)``, in the readings' unit."""
        raise NotImplementedError

    def reachable(self, platform, legs_world: Array) -> Array:
        """Which legs can close their loop at these leg vectors, bool ``(6,)``; where one
        cannot, `coordinates` returns a finite stand-in. Default: every leg (a length always
        exists)."""
        return jnp.ones(legs_world.shape[:-1], bool)

    def reach_margin(self, platform, legs_world: Array) -> Array | None:
        """How far inside its reach each leg is, dimensionless ``(6,)``, ≥ 0 where it closes
        its loop (smooth, for the design objective's workspace goal); None where every leg
        always reaches (a length)."""
        return None

    def coordinate_lever(self, platform) -> Array:
        """How far the leg's lower joint moves per unit of q, m per unit, ``(6,)``: 1 for a
        length, the crank's length for an angle. Normalises the actuator's authority."""
        return jnp.ones(6, platform.base_anchors.dtype)

    def authority(self, platform, dpsi_dq: Array, J: Array) -> Array:
        """Each actuator's authority, ``(6,)`` in [0, 1]: ``|∂Ψ_i/∂q_i|`` (``dpsi_dq``, the
        derivative the forces use) over its most, ``|∂Ψ_i/∂p| · lever_i`` (the translational
        part of the twist Jacobian ``J``'s row times `coordinate_lever`): 1 for a length, the
        sine of the rod–crank angle for a crank (0 at its dead centre)."""
        lever = self.coordinate_lever(platform)
        return jnp.abs(dpsi_dq) / (jnp.linalg.norm(J[:, :3], axis=-1) * lever)

    def coordinate_scale(self, q: Array) -> Array:
        """The size of the coordinates, in their unit, that forward kinematics' default
        tolerance is relative to (a length: the longest leg)."""
        return jnp.max(jnp.abs(q))

    def lower_joints(self, platform, q: Array) -> tuple[Array, Array]:
        """The leg's (rod's) lower joint centres and their mounting axes, world frame,
        ``(6, 3)`` each, at coordinates q: the joints' angles and the legs' clearance are judged
        on the segment from there to B_i. Default: the base anchors and ``base_joint_axes``."""
        return platform.base_anchors, platform.base_joint_axes

    def moved(self, old_base: Array, new_base: Array) -> "Actuation":
        """The actuation of a machine whose base anchors move from ``old_base`` to
        ``new_base`` (world frame, ``(6, 3)``), as design optimisation moves them: default
        unchanged (a prismatic leg has nothing mounted at its anchor but the joint)."""
        return self

    def parts_energies(self, platform, legs_world, legs_velocity, gravity):
        """``(T, V)`` of the actuation's own moving parts, J, from the leg vectors and their
        rates (world frame), for Lagrange's equations; None where they carry none (a prismatic
        leg's bodies are [`Legs`][gsp_jax.Legs], given apart)."""
        return None

    def parts_wrench(self, platform, legs_of_twist, motion_legs, gravity):
        """The actuation's moving parts' gravity and inertia as a wrench dual to the platform
        twist (like F1 of (12)), for the virtual-work solve; None where they carry none."""
        return None
