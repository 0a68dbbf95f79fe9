"""Parametrised anchor layouts: what a design optimiser moves.

A layout is a small pytree of design parameters (NamedTuple of arrays) that
`anchors` maps, differentiably, to the two anchor arrays of a [`Platform`][gsp_jax.Platform]:
base anchors A_i in the world frame and platform anchors B_i in the platform frame, metres.
Layouts with a ``height`` place the base plane at world ``z = home_z - height``, where
``home_z`` is the height of the platform origin at the home pose (level, above the world
origin) given by the design problem; the platform plane is the platform frame's ``z = 0``.

Leg order follows [`semi_regular_platform`][gsp_jax.semi_regular_platform]: base anchors of legs (0,
1), (2, 3), (4, 5) form pairs, platform anchors of legs (1, 2), (3, 4), (5, 0).
"""

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jax import Array

from ..platform._platform import Platform


def _rot_z(angle) -> Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    zero, one = jnp.zeros_like(c), jnp.ones_like(c)
    return jnp.stack(
        [jnp.stack([c, -s, zero]), jnp.stack([s, c, zero]), jnp.stack([zero, zero, one])]
    )


def _ring(radius, angles) -> Array:
    return jnp.stack([radius * jnp.cos(angles), radius * jnp.sin(angles), 0 * angles], axis=1)


class SemiRegularLayout(NamedTuple):
    """The classic semi-regular hexapod: anchor pairs at 120° spacing on two circles.

    Base pairs sit at ``120° k ± base_half_angle``, platform pairs at
    ``60° + 120° k ± platform_half_angle``, each leg crossing to the neighbouring pair.

    Attributes:
        base_radius, platform_radius: circle radii, m.
        base_half_angle, platform_half_angle: half the angle between the anchors of a pair, rad.
        height: platform plane above the base plane at the home pose, m.
    """

    base_radius: Array
    platform_radius: Array
    base_half_angle: Array
    platform_half_angle: Array
    height: Array

    #: The fields in metres (the others are angles, rad).
    LENGTH_FIELDS = ("base_radius", "platform_radius", "height")

    def anchors(self, home_z) -> tuple[Array, Array]:
        """``(base_anchors_world, platform_anchors_body)``, each ``(6, 3)``, metres."""
        k = jnp.arange(3, dtype=jnp.result_type(self.base_radius)) * (2 * jnp.pi / 3)
        base = jnp.stack([k - self.base_half_angle, k + self.base_half_angle], 1).ravel()
        plat = jnp.stack(
            [k + jnp.pi / 3 - self.platform_half_angle, k + jnp.pi / 3 + self.platform_half_angle],
            1,
        ).ravel()
        base_world = _ring(self.base_radius, base)
        base_world = base_world.at[:, 2].set(home_z - self.height)
        return base_world, _ring(self.platform_radius, jnp.roll(plat, 1))


def _cube_frame() -> np.ndarray:
    """Rows: cube-frame axes in the world, the body diagonal (1, 1, 1) vertical, vertex
    (1, -1, -1) at azimuth 0."""
    up = np.ones(3) / np.sqrt(3)
    x = np.array([2.0, -1.0, -1.0]) / np.sqrt(6)
    return np.stack([x, np.cross(up, x), up])


# The zigzag of six cube edges that touch neither end of the vertical diagonal, as (lower
# vertex, upper vertex) sign patterns, ordered so that base and platform anchors pair up.
_LOWER = np.array([[1, -1, -1], [1, -1, -1], [-1, 1, -1], [-1, 1, -1], [-1, -1, 1], [-1, -1, 1]])
_UPPER = np.array([[1, -1, 1], [1, 1, -1], [1, 1, -1], [-1, 1, 1], [-1, 1, 1], [1, -1, 1]])


class CubicLayout(NamedTuple):
    """The cubic configuration: the six legs lie on the lines of six edges of a cube whose body
    diagonal is vertical (the zigzag of edges that touch neither end of that diagonal), so the
    legs are mutually orthogonal in pairs. Anchors are where those lines cross the base plane
    and the platform plane.

    Attributes:
        edge: edge length of the cube, m.
        center: the cube's centre relative to the platform origin at the home pose, platform
            frame (level there), m, ``(3,)``; classic designs put it at the tool point.
        height: platform plane above the base plane at the home pose, m.
    """

    edge: Array
    center: Array
    height: Array

    LENGTH_FIELDS = ("edge", "center", "height")

    def anchors(self, home_z) -> tuple[Array, Array]:
        """``(base_anchors_world, platform_anchors_body)``, each ``(6, 3)``, metres."""
        frame = jnp.asarray(_cube_frame(), self.center.dtype)
        lower = 0.5 * self.edge * jnp.asarray(_LOWER, frame.dtype) @ frame.T + self.center[None, :]
        upper = 0.5 * self.edge * jnp.asarray(_UPPER, frame.dtype) @ frame.T + self.center[None, :]
        direction = upper - lower

        def crossing(z):  # points on each leg line at height z, platform frame at home pose
            t = (z - lower[:, 2]) / direction[:, 2]
            return lower + t[:, None] * direction

        platform_body = crossing(jnp.zeros_like(self.height))
        base_world = crossing(-self.height).at[:, 2].add(home_z)
        return base_world, platform_body


class FreeLayout(NamedTuple):
    """All 36 anchor coordinates free.

    Attributes:
        base_anchors: A_i, world frame, m, ``(6, 3)``.
        platform_anchors: B_i, platform frame, m, ``(6, 3)``.
    """

    base_anchors: Array
    platform_anchors: Array

    LENGTH_FIELDS = ("base_anchors", "platform_anchors")

    @classmethod
    def from_platform(cls, platform: Platform) -> "FreeLayout":
        return cls(platform.base_anchors, platform.platform_anchors)

    def anchors(self, home_z) -> tuple[Array, Array]:
        """The anchors as they are (``home_z`` unused)."""
        return self.base_anchors, self.platform_anchors


class SymmetricLayout(NamedTuple):
    """Free anchors with three-fold symmetry about the world z axis: legs 0 and 1 are free
    (12 coordinates), legs 2k and 2k+1 are them turned by 120° k.

    Attributes:
        base_pair: A_0, A_1, world frame, m, ``(2, 3)``.
        platform_pair: B_0, B_1, platform frame, m, ``(2, 3)``.
    """

    base_pair: Array
    platform_pair: Array

    LENGTH_FIELDS = ("base_pair", "platform_pair")

    @classmethod
    def from_platform(cls, platform: Platform) -> "SymmetricLayout":
        """Legs 0 and 1 of ``platform`` (the rest is replaced by their turned copies)."""
        return cls(platform.base_anchors[:2], platform.platform_anchors[:2])

    def anchors(self, home_z) -> tuple[Array, Array]:
        """``(base_anchors_world, platform_anchors_body)``, each ``(6, 3)``, metres."""
        turns = [_rot_z(jnp.asarray(2 * jnp.pi * k / 3, self.base_pair.dtype)) for k in range(3)]
        base = jnp.concatenate([self.base_pair @ R.T for R in turns])
        plat = jnp.concatenate([self.platform_pair @ R.T for R in turns])
        return base, plat


Layout = SemiRegularLayout | CubicLayout | FreeLayout | SymmetricLayout


def scale_lengths(layout: Layout, factor) -> Layout:
    """``layout`` with its fields in metres multiplied by ``factor`` (angles unchanged): to
    and from the dimensionless coordinates the optimiser steps in."""
    return layout._replace(**{f: getattr(layout, f) * factor for f in layout.LENGTH_FIELDS})


def layout_platform(layout: Layout, template: Platform, home_z=0.0) -> Platform:
    """``template`` (mass, inertia, stroke limits) with the anchors of ``layout``; its actuation
    follows the base anchors where it mounts something there (a servo turns with its pivot,
    `Actuation.moved`).

    Differentiable in the layout; validated when called outside ``jit``.
    """
    base_world, platform_body = layout.anchors(jnp.asarray(home_z, template.base_anchors.dtype))
    actuation = template.actuation.moved(template.base_anchors, base_world)
    return template.replace(
        base_anchors=base_world, platform_anchors=platform_body, actuation=actuation
    )


#: The layout classes by the names the command line uses.
LAYOUTS = {
    "semi-regular": SemiRegularLayout,
    "cubic": CubicLayout,
    "free": FreeLayout,
    "symmetric": SymmetricLayout,
}


def semi_regular_platform(
    base_radius: float,
    platform_radius: float,
    base_half_angle: float,
    platform_half_angle: float,
    **kwargs,
) -> Platform:
    """A [`Platform`][gsp_jax.Platform] with a [`SemiRegularLayout`][gsp_jax.SemiRegularLayout],
    base plane at world z = 0.

    Angles in radians. Extra keyword arguments are passed to [`Platform`][gsp_jax.Platform].
    """
    layout = SemiRegularLayout(
        *(jnp.asarray(x, float) for x in (base_radius, platform_radius)),
        *(jnp.asarray(x, float) for x in (base_half_angle, platform_half_angle)),
        jnp.asarray(0.0),
    )
    base_world, platform_body = layout.anchors(0.0)
    return Platform(base_world, platform_body, **kwargs)


def initial_layout(kind: str, platform: Platform, home_z) -> Layout:
    """A starting layout of ``kind`` (a key of [`LAYOUTS`][gsp_jax.LAYOUTS]) taken from
    ``platform``.

    ``"free"`` and ``"symmetric"`` take its anchors (legs 0 and 1 for the latter). The
    parametric kinds match its mean anchor radii and its base height below ``home_z``:
    ``"semi-regular"`` with half-angles of 15°, ``"cubic"`` with the cube centred on the
    platform origin and an edge of √2 times the mean platform radius (the platform plane
    through the cube centre then meets the legs at that radius).
    """
    if kind not in LAYOUTS:
        raise ValueError(f"layout: expected one of {', '.join(LAYOUTS)}, got {kind!r}")
    if kind in ("free", "symmetric"):
        return LAYOUTS[kind].from_platform(platform)

    def mean_radius(points):
        return jnp.mean(jnp.linalg.norm(points[:, :2], axis=-1))

    height = jnp.asarray(home_z) - jnp.mean(platform.base_anchors[:, 2])
    r_plat = mean_radius(platform.platform_anchors)
    if kind == "cubic":
        return CubicLayout(jnp.sqrt(2.0) * r_plat, jnp.zeros(3, r_plat.dtype), height)
    half = jnp.asarray(np.deg2rad(15.0), r_plat.dtype)
    return SemiRegularLayout(mean_radius(platform.base_anchors), r_plat, half, half, height)
