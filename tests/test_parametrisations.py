"""Pose parametrisations: each rotation checked against SciPy's (an independent
implementation), the inverse maps on their branches, the rate maps against finite differences
of the rotation, and the forces and flags of one motion equal whatever writes its poses."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import world_rates
from scipy.spatial.transform import Rotation

import gsp_jax
from gsp_jax import (
    PARAMETRISATIONS,
    body_rate_matrix,
    convert_pose,
    coordinates_from_rotation,
    rotation_from_coordinates,
)

#: Float64 rounding of a few products of unit-size numbers.
EXACT = 1e-14

RNG = np.random.default_rng(20)
ROTATIONS = Rotation.random(20, random_state=RNG)


def _scipy_coordinates(rotation: Rotation, parametrisation: str) -> np.ndarray:
    if parametrisation == "zxz":
        return rotation.as_euler("ZXZ")
    if parametrisation == "xyz":  # lower case: about the fixed axes
        return rotation.as_euler("xyz")
    if parametrisation == "zyx":
        return rotation.as_euler("ZYX")
    if parametrisation == "quaternion":
        x, y, z, w = rotation.as_quat()
        return np.array([w, x, y, z])
    if parametrisation == "rotvec":
        return rotation.as_rotvec()
    return rotation.as_matrix().reshape(9)


@pytest.mark.parametrize("parametrisation", PARAMETRISATIONS)
def test_rotations_agree_with_scipy(parametrisation):
    to_matrix = jax.jit(jax.vmap(lambda c: rotation_from_coordinates(c, parametrisation)))
    coordinates = np.stack([_scipy_coordinates(r, parametrisation) for r in ROTATIONS])
    np.testing.assert_allclose(to_matrix(coordinates), ROTATIONS.as_matrix(), atol=EXACT)
    # And back: the principal branch is SciPy's (Z-X-Z with θ in [0, π], |pitch| <= π/2,
    # qw >= 0, |rotvec| <= π), up to the sign SciPy leaves a quaternion with.
    back = jax.jit(jax.vmap(lambda R: coordinates_from_rotation(R, parametrisation)))
    got = np.asarray(back(ROTATIONS.as_matrix()))
    if parametrisation == "quaternion":
        coordinates = coordinates * np.sign(coordinates[:, :1])
    np.testing.assert_allclose(got, coordinates, atol=1e-12)


@pytest.mark.parametrize("parametrisation", ["zxz", "xyz", "zyx", "quaternion"])
def test_reference_picks_the_branch(parametrisation):
    """Both Euler branches and both quaternion signs come back when the reference is near."""
    R = ROTATIONS.as_matrix()[3]
    principal = coordinates_from_rotation(R, parametrisation)
    if parametrisation == "quaternion":
        other = -principal
    else:
        flip = {"zxz": [np.pi, -1, np.pi], "xyz": [np.pi, -1, np.pi], "zyx": [np.pi, -1, np.pi]}
        a, b, c = np.asarray(principal)
        s0, _, s2 = flip[parametrisation]
        other = np.array([a + s0, np.pi - b if parametrisation != "zxz" else -b, c + s2])
        other = np.arctan2(np.sin(other), np.cos(other)) + np.array([2 * np.pi, 0, -2 * np.pi])
    np.testing.assert_allclose(rotation_from_coordinates(other, parametrisation), R, atol=EXACT)
    near = np.asarray(other) + 1e-3
    np.testing.assert_allclose(
        coordinates_from_rotation(R, parametrisation, near), other, atol=1e-12
    )


def test_pure_pitch_is_pitch():
    beta = 0.2
    R = Rotation.from_euler("y", beta).as_matrix()
    np.testing.assert_allclose(coordinates_from_rotation(R, "xyz"), [0, beta, 0], atol=EXACT)
    np.testing.assert_allclose(coordinates_from_rotation(R, "zyx"), [0, beta, 0], atol=EXACT)
    pose = convert_pose(jnp.array([0, 0, 1.0, 0, beta, 0]), "xyz", "zxz")
    # Rz(π/2) Rx(β) Rz(-π/2) turns by β about Rz(π/2) x = y.
    np.testing.assert_allclose(pose, [0, 0, 1, np.pi / 2, beta, -np.pi / 2], atol=EXACT)


@pytest.mark.parametrize("parametrisation", PARAMETRISATIONS)
def test_rate_map_matches_finite_differences(parametrisation):
    """ω_body from Γ ċ against the central difference of R(c + h ċ): vee(Rᵀ Ṙ)."""
    c = jnp.asarray(_scipy_coordinates(ROTATIONS[5], parametrisation))
    c_dot = jnp.asarray(RNG.normal(size=c.shape))
    if parametrisation == "matrix":  # a rate tangent to SO(3): Ṙ = R hat(w)
        w = RNG.normal(size=3)
        hat_w = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        c_dot = (c.reshape(3, 3) @ hat_w).reshape(9)
    h = 1e-6

    def R(x):
        return np.asarray(rotation_from_coordinates(x, parametrisation))

    R_dot = (R(c + h * c_dot) - R(c - h * c_dot)) / (2 * h)
    W = R(c).T @ R_dot
    omega_fd = 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])
    # Central differences with h = 1e-6 on unit-size entries: error ~ h² + eps/h ~ 1e-10.
    np.testing.assert_allclose(body_rate_matrix(c, parametrisation) @ c_dot, omega_fd, atol=1e-9)


def test_zxz_rate_map_is_the_papers():
    angles = jnp.array([0.3, 0.4, -0.2])
    np.testing.assert_allclose(
        body_rate_matrix(angles, "zxz"), gsp_jax.euler_rate_matrix(angles), atol=EXACT
    )


def test_inverse_maps_are_finite_at_the_identity():
    """The degenerate points of the inverse maps (a zero rotation vector) keep finite
    derivatives (double where)."""
    for parametrisation in ("rotvec", "quaternion", "xyz"):
        d = jax.jacfwd(lambda R, p=parametrisation: coordinates_from_rotation(R, p))(jnp.eye(3))
        assert np.all(np.isfinite(d)), parametrisation


def _desktop():
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3)
    return platform.replace(mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.12, leg_max=0.3)


def _track(t, height):
    """A heave-and-tilt motion in Z-X-Z, θ kept away from 0 so that its rates exist."""
    return jnp.stack(
        [
            0.02 * height * jnp.sin(3 * t),
            -0.01 * height * t,
            height * (1 + 0.05 * jnp.cos(2 * t)),
            0.2 * jnp.sin(t),
            0.25 + 0.1 * t,
            -0.3 * t,
        ]
    )


MACHINES = {"paper": (gsp_jax.paper_platform, 2.3), "desktop": (_desktop, 0.2)}


@jax.jit
def _states(height, times):
    """Poses and their two time derivatives along :func:`_track`, in every parametrisation
    (one program: each compiled apart costs seconds)."""

    def along(parametrisation):
        def pose(t):
            return convert_pose(_track(t, height), "zxz", parametrisation)

        return tuple(
            jax.vmap(f)(times) for f in (pose, jax.jacfwd(pose), jax.jacfwd(jax.jacfwd(pose)))
        )

    return {parametrisation: along(parametrisation) for parametrisation in PARAMETRISATIONS}


@pytest.mark.parametrize("machine", MACHINES)
def test_forces_and_flags_agree_across_parametrisations(machine):
    make, height = MACHINES[machine]
    platform = make()
    states = _states(height, jnp.linspace(0.0, 1.0, 7))
    # The evaluators' equivalence is tested elsewhere: vmap compiles fastest.
    expected = gsp_jax.force_analysis(platform, *states["zxz"], backend="vmap")
    scale = np.max(np.abs(expected.forces))
    for parametrisation in PARAMETRISATIONS[1:]:
        options = dict(parametrisation=parametrisation, backend="vmap")
        forces = gsp_jax.actuator_forces_batch(platform, *states[parametrisation], **options)
        # 1e-12 of the largest force: a few roundings of the rate maps, amplified by cond ~ 30.
        np.testing.assert_allclose(forces, expected.forces, atol=1e-12 * scale)
    # The flags, the kinematics and the default evaluator on the quaternion (the flags judge
    # the twist Jacobian, one piece of code whatever writes the pose).
    quaternion = states["quaternion"]
    got = gsp_jax.force_analysis(platform, *quaternion, parametrisation="quaternion")
    np.testing.assert_allclose(got.forces, expected.forces, atol=1e-12 * scale)
    np.testing.assert_allclose(got.condition_number, expected.condition_number, rtol=1e-12)
    np.testing.assert_allclose(got.leg_velocities, expected.leg_velocities, atol=1e-12)
    np.testing.assert_allclose(got.leg_accelerations, expected.leg_accelerations, atol=1e-11)
    np.testing.assert_array_equal(got.ok, expected.ok)
    one = gsp_jax.actuator_forces(
        platform, *(x[2] for x in quaternion), parametrisation="quaternion"
    )
    np.testing.assert_allclose(one, expected.forces[2], atol=1e-12 * scale)


def test_level_motion_in_roll_pitch_yaw_matches_the_twist_form(paper):
    """Through the level pose, where Z-X-Z rates do not exist: roll-pitch-yaw against
    actuator_forces_twist given ω and ε by finite differences of R(t)."""

    def pose(t):
        return jnp.stack([0.0, 0.0, 2.3, 0.1 * jnp.sin(t), 0.05 * t, 0.0])

    t = 0.0
    rho, rho_dot = pose(t), jax.jacfwd(pose)(t)
    rho_ddot = jax.jacfwd(jax.jacfwd(pose))(t)
    Q = gsp_jax.actuator_forces(paper, rho, rho_dot, rho_ddot, parametrisation="xyz")

    def R(s):
        return np.asarray(rotation_from_coordinates(pose(s)[3:], "xyz"))

    omega_world, epsilon_world = world_rates(R, t)
    twist = gsp_jax.actuator_forces_twist(
        paper, rho[:3], R(t), rho_ddot[:3], omega_world, epsilon_world, frame="world"
    )
    # Nested central differences with h = 1e-4: ~1e-7 relative in ε; Q is dominated by gravity.
    np.testing.assert_allclose(Q, twist, rtol=1e-6)


def test_forward_kinematics_in_another_parametrisation(paper):
    rho_xyz = jnp.array([0.1, -0.05, 2.3, 0.05, -0.1, 0.2])
    q = gsp_jax.leg_lengths(paper, rho_xyz, parametrisation="xyz")
    guess = rho_xyz + 0.02
    result = gsp_jax.forward_kinematics(paper, q, guess, parametrisation="xyz")
    assert bool(result.converged)
    np.testing.assert_allclose(result.rho, rho_xyz, atol=1e-12)


def test_bad_parametrisation_inputs_are_named(paper):
    rho = jnp.zeros(6).at[2].set(2.3)
    with pytest.raises(ValueError, match="parametrisation: expected one of zxz"):
        gsp_jax.leg_lengths(paper, rho, parametrisation="euler")
    with pytest.raises(ValueError, match=r"rho: expected shape \(7,\)"):
        gsp_jax.leg_lengths(paper, rho, parametrisation="quaternion")
    with pytest.raises(ValueError, match=r"\(\.\.\., 7\) for parametrisation 'quaternion'"):
        gsp_jax.force_analysis(paper, rho[None], rho[None], rho[None], parametrisation="quaternion")
    pose7 = jnp.array([0, 0, 2.3, 1.0, 0, 0, 0])
    with pytest.raises(ValueError, match="method='paper' needs three orientation coordinates"):
        gsp_jax.actuator_forces(
            paper, pose7, 0 * pose7, 0 * pose7, parametrisation="quaternion", method="paper"
        )
