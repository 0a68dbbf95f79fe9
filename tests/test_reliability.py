"""No silent wrong answer in the library: a method's flags from the matrix it solves, inputs of
the wrong kind refused naming the argument, empty batches, rotations, thresholds."""

import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import gsp_jax

POSE = np.asarray([0.3, -0.3, 2.5, -0.3, 0.4, 0.3])
ZEROS = np.zeros((3, 6))


def test_paper_method_is_flagged_where_its_euler_angles_degenerate(paper):
    """At θ = 0 the paper method inverts a singular ∂Ψ/∂ρ: its forces are garbage there, and its
    flags say so (the twist method's stay ok: the mechanism is regular)."""
    rho = gsp_jax.sample_poses(jax.random.key(0), 200, jnp.asarray(POSE)).at[:, 4].set(0.0)
    zeros = jnp.zeros_like(rho)
    twist = gsp_jax.force_analysis(paper, rho, zeros, zeros)
    literal = gsp_jax.force_analysis(paper, rho, zeros, zeros, method="paper")
    assert np.all(np.asarray(twist.ok))
    assert not np.any(np.asarray(literal.ok))
    assert np.all(np.asarray(literal.condition_number) > 1e12)
    # Near θ = 0 the condition number grows like 1/θ (measured 7.2e3 at θ = 1e-3).
    near = gsp_jax.force_analysis(paper, rho.at[:, 4].set(1e-3), zeros, zeros, method="paper")
    assert np.all(np.asarray(near.condition_number) > 1e3)
    with pytest.warns(gsp_jax.NearSingularWarning, match="condition number"):
        gsp_jax.actuator_forces(paper, rho[0], zeros[0], zeros[0], method="paper")


@pytest.mark.parametrize(
    ("rho", "message"),
    [
        (np.zeros((3, 6), int), "rho: expected real floating-point values, got dtype int64"),
        (np.zeros((3, 6), bool), "rho: expected real floating-point values, got dtype bool"),
        (np.zeros((3, 6), complex), "rho: expected real"),
        (np.full((3, 6), "a"), "rho: expected real"),
        (np.zeros((3, 6), np.float32), "rho: dtype float32 differs from the platform's float64"),
    ],
    ids=["int", "bool", "complex", "str", "float32-on-float64"],
)
def test_inputs_of_the_wrong_kind_are_refused(paper, rho, message):
    for call in (gsp_jax.actuator_forces_batch, gsp_jax.force_analysis):
        with pytest.raises(ValueError, match=message):
            call(paper, rho, ZEROS, ZEROS)
    with pytest.raises(ValueError, match=message.replace("rho:", "rho:")):
        gsp_jax.actuator_forces(paper, rho[0], ZEROS[0], ZEROS[0])


def test_mixed_rates_are_refused_naming_the_argument(paper):
    with pytest.raises(ValueError, match="rho_ddot: dtype float32 differs"):
        gsp_jax.actuator_forces_batch(paper, ZEROS + POSE, ZEROS, ZEROS.astype(np.float32))


def test_lists_of_python_ints_are_numbers(paper):
    """Plain Python numbers carry no dtype: they take the platform's."""
    ref = gsp_jax.actuator_forces(paper, POSE, np.zeros(6), np.zeros(6))
    got = gsp_jax.actuator_forces(paper, POSE.tolist(), [0] * 6, [0] * 6)
    np.testing.assert_array_equal(got, ref)


def test_empty_batches_give_empty_results(paper):
    empty = np.zeros((0, 6))
    assert gsp_jax.actuator_forces_batch(paper, empty, empty, empty).shape == (0, 6)
    analysis = gsp_jax.force_analysis(paper, empty, empty, empty)
    assert analysis.forces.shape == (0, 6) and analysis.ok.shape == (0,)
    assert gsp_jax.sweep(paper, empty, empty, empty).condition_number.shape == (0,)
    grid = np.zeros((2, 0, 6))
    assert gsp_jax.force_analysis(paper, grid, grid, grid).leg_lengths.shape == (2, 0, 6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"threshold": float("nan")}, "threshold: contains NaN"),
        ({"threshold": -1.0}, "threshold: must be > 0"),
        ({"threshold": 0.0}, "threshold: must be > 0"),
    ],
)
def test_bad_thresholds_are_refused(paper, kwargs, message):
    with pytest.raises(ValueError, match=message):
        gsp_jax.force_analysis(paper, ZEROS + POSE, ZEROS, ZEROS, **kwargs)
    with pytest.raises(ValueError, match=message):
        gsp_jax.sweep(paper, ZEROS + POSE, ZEROS, ZEROS, **kwargs)


@pytest.mark.parametrize("chunk_size", [0, -5, 2.5, True])
def test_bad_chunk_sizes_are_refused(paper, chunk_size):
    with pytest.raises(ValueError, match="chunk_size: expected an integer >= 1"):
        gsp_jax.sweep(paper, ZEROS + POSE, ZEROS, ZEROS, chunk_size=chunk_size)
    with pytest.raises(ValueError, match="chunk_size: expected an integer >= 1"):  # even empty
        gsp_jax.sweep(paper, ZEROS[:0], ZEROS[:0], ZEROS[:0], chunk_size=chunk_size)


@pytest.mark.parametrize(
    ("rotation", "message"),
    [
        (2 * np.eye(3), "rotation: not a rotation matrix"),
        (np.diag([1.0, 1.0, -1.0]), "rotation: a reflection"),
        (np.ones((3, 3)), "rotation: not a rotation matrix"),
    ],
)
def test_twist_form_refuses_a_matrix_that_is_not_a_rotation(paper, rotation, message):
    zero = np.zeros(3)
    with pytest.raises(ValueError, match=message):
        gsp_jax.actuator_forces_twist(paper, POSE[:3], rotation, zero, zero, zero)


def test_twist_form_accepts_a_rotation_printed_to_four_decimals(paper):
    R = np.asarray(gsp_jax.rotation_matrix(POSE[3:]))
    zero = np.zeros(3)
    exact = gsp_jax.actuator_forces_twist(paper, POSE[:3], R, zero, zero, zero)
    rounded = gsp_jax.actuator_forces_twist(paper, POSE[:3], np.round(R, 4), zero, zero, zero)
    np.testing.assert_allclose(rounded, exact, rtol=1e-3)


def test_float64_inputs_with_x64_off_warn_once():
    code = (
        "import warnings, numpy as np, gsp_jax\n"
        "p = gsp_jax.paper_platform()\n"
        "rho = np.array([[0.3, -0.3, 2.5, -0.3, 0.4, 0.3]] * 2)\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    for _ in range(3):\n"
        "        q = gsp_jax.actuator_forces_batch(p, rho, 0 * rho, 0 * rho)\n"
        "print(q.dtype, sum('x64 mode is off' in str(w.message) for w in caught))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["float32", "1"]


def test_trajectory_noise_is_judged_on_the_accelerations_used():
    """A desktop log printed to 4 decimals at 500 Hz: the spline's accelerations are noise and
    the warning says so, also when only velocities were logged; logged accelerations are used
    as given, and nothing about derived ones is claimed."""
    base = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3)
    desk = base.replace(mass=2.0, inertia=0.005 * np.eye(3), leg_min=0.15, leg_max=0.25)
    t = np.arange(400) / 500.0
    z, theta = 0.2 + 0.01 * np.sin(3 * np.pi * t), 0.05 * np.sin(2 * np.pi * t)
    exact = np.column_stack([0 * t, 0 * t, z, 0.1 + 0 * t, theta, -0.1 + 0 * t])
    poses = np.round(exact, 4)
    accelerations = np.zeros_like(exact)
    accelerations[:, 2] = -0.01 * (3 * np.pi) ** 2 * np.sin(3 * np.pi * t)
    accelerations[:, 4] = -0.05 * (2 * np.pi) ** 2 * np.sin(2 * np.pi * t)

    def run(**rates):
        return gsp_jax.trajectory_forces(desk, t, poses, samples_per_interval=2, **rates)

    derived = run(velocities=np.gradient(exact, t, axis=0))
    assert derived.noise is not None and derived.noise.noisy
    assert any("smooth the data" in line for line in derived.warnings)
    logged = run(accelerations=accelerations)
    assert logged.noise is None and not any("smooth" in line for line in logged.warnings)
    # The logged accelerations reach the forces: within 1 % of the exact motion's.
    exact_forces = gsp_jax.actuator_forces_batch(
        desk, exact, np.gradient(exact, t, axis=0), accelerations
    )
    scale = np.abs(np.asarray(exact_forces)).max()
    assert np.abs(np.asarray(logged.analysis.forces - exact_forces)).max() < 0.01 * scale


def test_trajectory_noise_of_angles_printed_in_degrees():
    """A tilt printed in degrees to 4 decimals and converted: the step is read in degrees, so
    the angles' noise is judged, not taken as absent (radians show no printed step)."""
    platform = gsp_jax.semi_regular_platform(0.15, 0.10, 0.3, 0.3).replace(
        leg_min=0.15, leg_max=0.25
    )
    t = np.arange(400) / 500.0
    theta_deg = np.round(np.rad2deg(0.05 * np.sin(2 * np.pi * t)), 4)
    poses = np.column_stack([0 * t, 0 * t, 0.2 + 0 * t, 0 * t + 0.1, np.deg2rad(theta_deg), 0 * t])

    def run(printed_degrees):
        return gsp_jax.trajectory_forces(
            platform, t, poses, samples_per_interval=2, printed_degrees=printed_degrees
        ).noise

    blind = run(False)  # what radians alone show: no step, no noise, a silent "fine"
    assert blind.resolution[4] == 0.0 and not blind.noisy
    noise = run(True)
    np.testing.assert_allclose(noise.resolution[4], np.deg2rad(1e-4), rtol=1e-9)
    # Measured 0.58 of the tilt's RMS acceleration: well above the warning's 0.1.
    assert noise.noisy and noise.fraction[4] > 3 * gsp_jax.NOISE_WARNING_FRACTION


def _default_objective(platform, **lengths):
    return gsp_jax.default_objective(platform, peak_force_weight=0.1, **lengths)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda p: gsp_jax.trajectory_forces(
                p,
                [0.0, 1.0],
                [[0, 0, 2500, 0, 0, 0], [100, 0, 2500, 0, 0, 0]],
                samples_per_interval=2,
            ),
            r"poses: the positions reach 2502 m, 313 times the platform's size \(8 m\): is the log "
            r"in mm\?",
        ),
        (
            lambda p: gsp_jax.tolerance_map(p, POSE, anchor_tol=50.0, leg_tol=1e-6),
            r"anchor_tol: 50 m is more than 0.05 of the machine's size \(8 m\), .*typed in µm or mm",
        ),
        (
            lambda p: gsp_jax.tolerance_map(
                p, POSE, anchor_tol=1e-4, leg_tol=np.r_[0, 0, 0, 0, 0, 1.0]
            ),
            r"leg_tol: 1 m is more than 0.05 of the stroke \(4.5 m\)",
        ),
        (
            lambda p: _default_objective(p, stroke_margin=3.0),
            r"stroke_margin: 3 m leaves no reading of the least stroke \(4.5 m\) within both margins",
        ),
        (
            lambda p: _default_objective(p, min_spacing=20.0),
            r"min_spacing: 20 m is more than any two base anchors can be apart .*at most 5 m\)",
        ),
        (
            lambda p: _default_objective(p, height_tolerance=100.0),
            r"height_tolerance: 100 m is more than the machine's size \(8 m\)",
        ),
        (
            lambda p: _default_objective(p, platform_radius=(1000.0, 2000.0)),
            r"platform_radius: the bounds reach 2000 m, 250 times the platform's size",
        ),
    ],
    ids=["log-in-mm", "anchor-tol", "leg-tol", "stroke-margin", "spacing", "height", "radius"],
)
def test_library_refuses_lengths_in_another_unit(paper, call, message):
    """The library's entry points judge lengths against the machine as the command line does,
    naming the argument (issue 43)."""
    with pytest.raises(ValueError, match=message):
        call(paper)


def test_plausible_lengths_of_a_desktop_stage_pass():
    """No false alarm at desktop scale: a 0.2 m stage's defaults and small real values pass."""
    desk = gsp_jax.semi_regular_platform(0.12, 0.08, 0.15, 0.45, leg_min=0.17, leg_max=0.23)
    objective = _default_objective(
        desk, stroke_margin=0.004, min_spacing=0.02, height_tolerance=0.01
    )
    assert objective.stroke_margin == 0.004 and objective.min_spacing == 0.02
    from gsp_jax.platform._plausible import reach_beyond, tolerance_beyond

    assert tolerance_beyond(desk, 5e-4, "length") is None  # half a millimetre
    assert tolerance_beyond(desk, 5e-3, "angle") is None
    assert reach_beyond(desk, [0.25, 0.3]) is None
