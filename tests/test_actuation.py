"""The actuation seam is real: a third way of driving a leg, defined here and nowhere in the
library, gets forces (both methods), forward kinematics and a calibration that agree with the
prismatic ones transformed by hand.

The third actuation: a prismatic leg read through a linear transmission, ``q_i = k_i ·
length_i`` (a lead screw's motor turns, an encoder's counts per metre). Its Ψ is
``|l_i|² - (q_i / k_i)²``; nothing else is said: ∂Ψ/∂q comes from `jax.jvp` of Ψ through the
seam's default. Virtual work then fixes every answer by hand: ``Q = Q_prismatic / k`` (from
``Q δq = Q_prismatic δlength``), the pose from ``k · length`` is the pose from ``length``, and
readings ``k · r`` calibrate to the same anchors with offsets ``k`` times the prismatic ones.
"""

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_calibration import as_built, desktop, reachable_poses, readings_at

import gsp_jax
from gsp_jax import Actuation

#: Agreement of two routes that differ by rounding only (float64, forces of order 10-100 N).
RTOL = 1e-10


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class LinearTransmission(Actuation):
    """q = k · length; readings ``q + leg_offsets``, bounded by ``k · [leg_min, leg_max]``."""

    k: jax.Array  # (6,), the coordinate's units per metre of leg

    name = "linear transmission"

    def psi(self, platform, q, legs_world):
        return jnp.sum(legs_world**2, axis=-1) - (q / self.k) ** 2

    def coordinates(self, platform, legs_world):
        return self.k * jnp.linalg.norm(legs_world, axis=-1)

    def readings(self, platform, q):
        return q + jnp.broadcast_to(platform.leg_offsets, jnp.shape(q))

    def from_readings(self, platform, readings):
        return readings - jnp.broadcast_to(platform.leg_offsets, jnp.shape(readings))

    def limits(self, platform):
        return self.k * platform.leg_min, self.k * platform.leg_max


K = np.array([2.0, 2.5, 1.5, 3.0, 2.2, 1.8])


def geared(platform, k=K):
    """``platform`` driven through the transmission, its offsets in the coordinate's units."""
    return platform.replace(
        actuation=LinearTransmission(jnp.asarray(k)), leg_offsets=k * platform.leg_offsets
    )


@pytest.fixture(scope="module")
def motion():
    """Poses of the paper's machine with rates and accelerations."""
    rho = np.asarray(gsp_jax.paper_poses())[:3]
    rng = np.random.default_rng(0)
    return rho, rng.uniform(-0.3, 0.3, rho.shape), rng.uniform(-1.0, 1.0, rho.shape)


@pytest.mark.parametrize("method", ["twist", "paper"])
def test_forces_are_the_prismatic_ones_over_k(motion, method):
    prismatic = gsp_jax.paper_platform()
    wrench = jnp.asarray(gsp_jax.PAPER_EXTERNAL_WRENCH)
    options = dict(external_wrench=wrench, method=method)
    Q = gsp_jax.actuator_forces_batch(prismatic, *motion, **options)
    Q_geared = gsp_jax.actuator_forces_batch(geared(prismatic), *motion, **options)
    np.testing.assert_allclose(np.asarray(Q_geared), np.asarray(Q) / K, rtol=RTOL)


def test_force_analysis_reads_the_limits_through_the_seam(motion):
    """Stroke flags from the actuation's limits: the same states within limits as prismatic."""
    prismatic = gsp_jax.paper_platform().replace(leg_max=3.5)  # the third pose beyond it
    flags = gsp_jax.force_analysis(prismatic, *motion).within_stroke
    flags_geared = gsp_jax.force_analysis(geared(prismatic), *motion).within_stroke
    assert np.array_equal(np.asarray(flags), [True, True, False])
    assert np.array_equal(np.asarray(flags_geared), np.asarray(flags))


def test_force_analysis_rates_and_measures_through_the_seam(motion):
    """q̇ and q̈ are k times the lengths' rates, the power and the condition number the
    prismatic ones (the same machine and motion, the same Jacobian)."""
    prismatic = gsp_jax.paper_platform()
    a = gsp_jax.force_analysis(prismatic, *motion)
    b = gsp_jax.force_analysis(geared(prismatic), *motion)
    np.testing.assert_allclose(np.asarray(b.leg_lengths), K * np.asarray(a.leg_lengths), rtol=RTOL)
    for name in ("leg_velocities", "leg_accelerations"):
        np.testing.assert_allclose(
            np.asarray(getattr(b, name)), K * np.asarray(getattr(a, name)), rtol=RTOL, atol=1e-12
        )
    np.testing.assert_allclose(np.asarray(b.power), np.asarray(a.power), rtol=RTOL, atol=1e-9)
    np.testing.assert_allclose(
        np.asarray(b.condition_number), np.asarray(a.condition_number), rtol=RTOL
    )


def test_pose_sensitivity_through_the_seam():
    """Anchor columns the prismatic ones; an offset of one coordinate unit is 1/k metres."""
    prismatic = gsp_jax.paper_platform()
    rho = gsp_jax.paper_poses()[0]
    S = np.asarray(gsp_jax.pose_sensitivity(prismatic, rho))
    S_geared = np.asarray(gsp_jax.pose_sensitivity(geared(prismatic), rho))
    np.testing.assert_allclose(S_geared[:, :36], S[:, :36], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(S_geared[:, 36:], S[:, 36:] / K, rtol=1e-9, atol=1e-12)


def test_gradients_reach_the_actuation_parameters(motion):
    """d/dk of Q = Q_prismatic / k is -Q_prismatic / k² (a leaf of the platform's pytree)."""
    prismatic = gsp_jax.paper_platform()
    rho, rho_dot, rho_ddot = (x[0] for x in motion)
    Q = np.asarray(gsp_jax.actuator_forces(prismatic, rho, rho_dot, rho_ddot))

    def total(k):
        platform = prismatic.replace(actuation=LinearTransmission(k))
        return jnp.sum(gsp_jax.actuator_forces(platform, rho, rho_dot, rho_ddot))

    grad = jax.grad(total)(jnp.asarray(K))
    np.testing.assert_allclose(np.asarray(grad), -Q / K**2, rtol=1e-9)


def test_forward_kinematics_from_geared_coordinates():
    prismatic = gsp_jax.paper_platform()
    rho = gsp_jax.paper_poses()[1]
    lengths = gsp_jax.leg_lengths(prismatic, rho)
    q = gsp_jax.actuator_coordinates(geared(prismatic), rho)
    np.testing.assert_allclose(np.asarray(q), K * np.asarray(lengths), rtol=1e-14)
    guess = rho + jnp.asarray([0.02, -0.01, 0.03, 0.02, -0.01, 0.01])
    fk = gsp_jax.forward_kinematics(prismatic, lengths, guess)
    fk_geared = gsp_jax.forward_kinematics(geared(prismatic), q, guess)
    assert bool(fk.converged) and bool(fk_geared.converged)
    np.testing.assert_allclose(np.asarray(fk_geared.rho), np.asarray(rho), atol=1e-12)
    np.testing.assert_allclose(np.asarray(fk_geared.rho), np.asarray(fk.rho), atol=1e-12)


def test_calibration_through_the_seam():
    """The as-built desktop machine calibrated from exact readings, prismatic and geared: the
    same anchors, offsets k times the prismatic ones, both the true corrections."""
    nominal = desktop()
    true, delta = as_built(nominal)
    poses = reachable_poses(nominal, 30, seed=3)
    readings = readings_at(true, poses)
    result = gsp_jax.calibrate(nominal, poses, readings)
    geared_result = gsp_jax.calibrate(geared(nominal), poses, K * readings)
    for name in ("base_anchors", "platform_anchors"):
        found = np.asarray(getattr(geared_result.platform, name))
        np.testing.assert_allclose(found, np.asarray(getattr(result.platform, name)), atol=1e-10)
        np.testing.assert_allclose(found, np.asarray(getattr(true, name)), atol=1e-9)
    np.testing.assert_allclose(geared_result.leg_offsets, K * result.leg_offsets, atol=1e-10)
    np.testing.assert_allclose(result.leg_offsets, np.asarray(true.leg_offsets), atol=1e-9)


def test_legs_and_friction_are_the_prismatic_kind_s():
    """An actuation that models no leg bodies says so, naming the argument."""
    platform = geared(gsp_jax.paper_platform())
    rho, zeros = gsp_jax.paper_poses()[0], jnp.zeros(6)
    with pytest.raises(ValueError, match="legs"):
        gsp_jax.actuator_forces(platform, rho, zeros, zeros, legs=gsp_jax.ILLUSTRATIVE_LEGS)


def test_lagrange_with_legs_refuses_an_actuation_without_leg_bodies():
    platform = geared(gsp_jax.paper_platform())
    rho, zeros = gsp_jax.paper_poses()[0], jnp.zeros(6)
    with pytest.raises(ValueError, match="legs"):
        gsp_jax.mass_matrix(platform, rho, legs=gsp_jax.ILLUSTRATIVE_LEGS)
    # without legs the Lagrange forces are the prismatic ones over k, as the virtual work's
    Q = gsp_jax.actuator_forces_lagrange(gsp_jax.paper_platform(), rho, zeros, zeros)
    Q_geared = gsp_jax.actuator_forces_lagrange(platform, rho, zeros, zeros)
    np.testing.assert_allclose(np.asarray(Q_geared), np.asarray(Q) / K, rtol=RTOL)


def test_an_unregistered_actuation_and_a_file_for_one_are_refused(tmp_path):
    class Unregistered(Actuation):
        pass

    with pytest.raises(ValueError, match="Platform.actuation: Unregistered is not registered"):
        gsp_jax.paper_platform().replace(actuation=Unregistered())
    with pytest.raises(ValueError, match="no platform-file form"):
        gsp_jax.write_platform_json(tmp_path / "geared.json", geared(gsp_jax.paper_platform()))
    assert not (tmp_path / "geared.json").exists()
