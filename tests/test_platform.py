"""Platform construction and validation."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import gsp_jax
from gsp_jax import Platform


def _anchors():
    p = gsp_jax.paper_platform()
    return np.asarray(p.base_anchors), np.asarray(p.platform_anchors)


def test_paper_platform_fields(paper):
    assert paper.base_anchors.shape == (6, 3)
    assert float(paper.mass) == 15.0
    np.testing.assert_allclose(paper.inertia, 0.1 * np.eye(3))
    # The paper prints 1.414 for 2 cos 45°: radii 2 or 1.9997.
    np.testing.assert_allclose(np.linalg.norm(paper.base_anchors[:, :2], axis=1), 2.0, atol=3.1e-4)
    np.testing.assert_allclose(
        np.linalg.norm(paper.platform_anchors[:, :2], axis=1), 1.6, atol=1.5e-3
    )
    assert paper.leg_min.shape == (6,)


def test_paper_poses_in_radians():
    poses = gsp_jax.paper_poses()
    assert poses.shape == (6, 6)
    np.testing.assert_allclose(np.rad2deg(poses[3, 5]), 31.95832)


def test_platform_is_a_pytree(paper):
    leaves, tree = jax.tree_util.tree_flatten(paper)
    assert len(leaves) == 13  # anchors, mass, inertia, com, stroke, joints, leg diameter, offsets
    doubled = jax.tree_util.tree_unflatten(tree, [2 * x for x in leaves])
    assert float(doubled.mass) == 30.0
    stacked = jax.tree_util.tree_map(lambda *x: jnp.stack(x), paper, paper)
    assert stacked.base_anchors.shape == (2, 6, 3)
    lengths = jax.vmap(gsp_jax.leg_lengths, (0, None))(stacked, gsp_jax.paper_poses()[0])
    assert lengths.shape == (2, 6)


def test_replace_validates(paper):
    assert float(paper.replace(mass=2.0).mass) == 2.0
    with pytest.raises(ValueError, match="Platform.mass"):
        paper.replace(mass=-1.0)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"base_anchors": np.zeros((5, 3))}, r"Platform.base_anchors: expected shape \(6, 3\)"),
        ({"platform_anchors": np.full((6, 3), np.nan)}, "Platform.platform_anchors: contains NaN"),
        ({"mass": 0.0}, "Platform.mass: must be > 0"),
        ({"mass": np.ones(2)}, "Platform.mass: expected shape"),
        ({"inertia": np.diag([1.0, -1.0, 1.0])}, "Platform.inertia: not positive-definite"),
        (
            {"inertia": np.array([[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]])},
            "Platform.inertia: not symmetric",
        ),
        ({"inertia": np.diag([0.1, 0.1, 1.0])}, "triangle inequality"),
        ({"com": np.zeros(2)}, "Platform.com: expected shape"),
        ({"leg_min": 2.0, "leg_max": 1.0}, "Platform.leg_max: must exceed leg_min"),
        ({"leg_min": -1.0}, "Platform.leg_min: must be > 0"),
        ({"leg_min": np.ones(5)}, "Platform.leg_min: expected shape"),
        ({"mass": "heavy"}, "Platform.mass: not a numeric array"),
    ],
)
def test_malformed_platform_raises(changes, message):
    base, plat = _anchors()
    values = {"base_anchors": base, "platform_anchors": plat} | changes
    with pytest.raises(ValueError, match=message):
        Platform(values.pop("base_anchors"), values.pop("platform_anchors"), **values)


def test_semi_regular_layout_is_regular_at_home():
    platform = gsp_jax.semi_regular_platform(2.0, 1.0, 0.2, 0.3)
    home = jnp.array([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    measures = gsp_jax.singularity_measures(platform, home)
    assert measures.condition_number < 20
    np.testing.assert_allclose(
        np.ptp(np.asarray(gsp_jax.leg_lengths(platform, home))), 0.0, atol=1e-12
    )


def test_fields_and_shapes_come_from_one_declaration():
    """The pytree's leaves, their order, the shape checks and replace follow the dataclass
    fields: a wrong shape in any field is refused naming it."""
    import dataclasses

    from gsp_jax.internal import FIELDS, SHAPES

    platform = gsp_jax.paper_platform()
    assert FIELDS == tuple(f.name for f in dataclasses.fields(gsp_jax.Platform))
    leaves = jax.tree_util.tree_leaves(platform)
    assert [leaf.shape for leaf in leaves] == [SHAPES[name] for name in FIELDS]
    for name in FIELDS:
        bad = np.zeros((*SHAPES[name], 2))
        with pytest.raises(ValueError, match=f"Platform.{name}: expected shape"):
            platform.replace(**{name: bad})


def test_whole_numbers_are_floats_and_non_numbers_are_named():
    """Integer anchors, mass and limits (a desktop stage in whole millimetres, say) are floats
    of the default precision, and give the same leg lengths as the float platform; strings and
    booleans are refused naming the field, not by a JAX TypeError."""
    paper = gsp_jax.platform_to_dict(gsp_jax.paper_platform())
    base = np.round(np.asarray(paper["base_anchors"]) * 1000).astype(int)
    top = np.round(np.asarray(paper["platform_anchors"]) * 1000).astype(int)
    whole = gsp_jax.Platform(base, top, mass=15, leg_min=1000, leg_max=4000)
    floats = gsp_jax.Platform(base * 1.0, top * 1.0, mass=15.0, leg_min=1000.0, leg_max=4000.0)
    default = jnp.result_type(float)
    for name in ("base_anchors", "platform_anchors", "mass", "leg_min", "leg_max"):
        assert getattr(whole, name).dtype == default, name
    pose = np.array([0.0, 0.0, 2500.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(
        gsp_jax.leg_lengths(whole, pose), gsp_jax.leg_lengths(floats, pose)
    )
    # Whole-number joint axes beside float32 anchors: float32 unit rows, like the anchors.
    axes = np.tile([0, 0, 2], (6, 1))
    single = gsp_jax.Platform(base.astype(np.float32), top.astype(np.float32), base_joint_axes=axes)
    assert single.base_joint_axes.dtype == np.float32
    np.testing.assert_array_equal(single.base_joint_axes, np.tile([0, 0, 1], (6, 1)))
    with pytest.raises(ValueError, match=r"Platform.base_anchors: not a numeric array \(strings"):
        gsp_jax.Platform(base.astype(str), top)
    with pytest.raises(ValueError, match=r"Platform.leg_max: not a numeric array \(booleans"):
        gsp_jax.Platform(base, top, leg_max=True)


def test_spline_end_velocities_checked_by_name():
    t = np.arange(5)  # whole seconds and whole values: floats inside
    values = np.arange(10).reshape(5, 2)
    spline = gsp_jax.fit_spline(t, values, boundary="natural")
    assert spline.knots.dtype == spline.slopes.dtype == jnp.result_type(float)
    np.testing.assert_allclose(spline.slopes, np.full((5, 2), 2.0), rtol=1e-12)  # a line
    with pytest.raises(ValueError, match=r"end_velocities: expected shape \(2, 2\).*got \(2,\)"):
        gsp_jax.fit_spline(t, values, end_velocities=[0.0, 1.0])
    with pytest.raises(ValueError, match="end_velocities: only with boundary='clamped'"):
        gsp_jax.fit_spline(t, values, boundary="natural", end_velocities=np.zeros((2, 2)))
