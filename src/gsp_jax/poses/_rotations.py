"""Rotations: the paper's Z-X-Z Euler angles, their rate matrix Γ1 (10), and SO(3) helpers.

Conventions (used throughout the library):

* Angles ``(psi, theta, phi)`` in radians, ``R_world_platform = Rz(psi) @ Rx(theta) @ Rz(phi)``
  (proper Euler Z-X-Z, the paper's matrix R01 with entries A11 ... A33). It maps a vector
  written in the platform frame to the world frame.
* Angular velocities are *body* (platform-frame) vectors unless a name says ``_world``:
  ``R_dot = R @ hat(omega_body)``.
* All functions act on one example; batch with `jax.vmap`.
"""

import jax.numpy as jnp
from jax import Array
from jaxtyping import ArrayLike, Float


def rot_x(angle: Array) -> Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    one, zero = jnp.ones_like(c), jnp.zeros_like(c)
    return jnp.stack(
        [jnp.stack([one, zero, zero]), jnp.stack([zero, c, -s]), jnp.stack([zero, s, c])]
    )


def rot_z(angle: Array) -> Array:
    c, s = jnp.cos(angle), jnp.sin(angle)
    one, zero = jnp.ones_like(c), jnp.zeros_like(c)
    return jnp.stack(
        [jnp.stack([c, -s, zero]), jnp.stack([s, c, zero]), jnp.stack([zero, zero, one])]
    )


def rotation_matrix(angles: Float[ArrayLike, "3"]) -> Float[Array, "3 3"]:
    """``R_world_platform`` from the paper's Euler angles.

    Args:
        angles: ``(psi, theta, phi)`` in radians, shape ``(3,)``.

    Returns:
        ``Rz(psi) @ Rx(theta) @ Rz(phi)``, shape ``(3, 3)``; the paper's R01.

    Examples:
        >>> import jax.numpy as jnp
        >>> rotation_matrix(jnp.zeros(3)).tolist()
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    psi, theta, phi = jnp.asarray(angles)
    return rot_z(psi) @ rot_x(theta) @ rot_z(phi)


def euler_rate_matrix(angles: Float[ArrayLike, "3"]) -> Float[Array, "3 3"]:
    """Γ1 of the paper's eq. (10): ``omega_body = Γ1 @ (psi_dot, theta_dot, phi_dot)``.

    Singular at ``theta = 0`` (det Γ1 = -sin θ), where ψ and φ turn about the same axis.

    Args:
        angles: ``(psi, theta, phi)`` in radians, shape ``(3,)``.

    Returns:
        shape ``(3, 3)``, the map from Euler-angle rates to the platform-frame angular velocity.
    """
    _, theta, phi = jnp.asarray(angles)
    st, ct, sp, cp = jnp.sin(theta), jnp.cos(theta), jnp.sin(phi), jnp.cos(phi)
    zero, one = jnp.zeros_like(st), jnp.ones_like(st)
    return jnp.stack(
        [
            jnp.stack([sp * st, cp, zero]),
            jnp.stack([st * cp, -sp, zero]),
            jnp.stack([ct, zero, one]),
        ]
    )


def hat(v: Float[ArrayLike, "3"]) -> Float[Array, "3 3"]:
    """The skew matrix with ``hat(v) @ w == cross(v, w)``."""
    x, y, z = jnp.asarray(v)
    zero = jnp.zeros_like(x)
    return jnp.stack([jnp.stack([zero, -z, y]), jnp.stack([z, zero, -x]), jnp.stack([-y, x, zero])])


def so3_exp(rotation_vector: Float[ArrayLike, "3"]) -> Float[Array, "3 3"]:
    """Rodrigues' formula: the rotation by ``|w|`` radians about ``w / |w|``.

    Finite with finite derivatives at ``w = 0`` (Taylor branch behind a double ``where``).
    """
    w = jnp.asarray(rotation_vector)
    theta_sq = w @ w
    small = theta_sq < jnp.finfo(w.dtype).eps ** 0.5
    safe_sq = jnp.where(small, jnp.ones_like(theta_sq), theta_sq)
    safe_theta = jnp.sqrt(safe_sq)
    a = jnp.where(small, 1.0 - theta_sq / 6.0, jnp.sin(safe_theta) / safe_theta)
    b = jnp.where(small, 0.5 - theta_sq / 24.0, (1.0 - jnp.cos(safe_theta)) / safe_sq)
    W = hat(w)
    return jnp.eye(3, dtype=w.dtype) + a * W + b * (W @ W)


def wrap_angle(angle: Array) -> Array:
    """Angle wrapped to (-π, π]."""
    return jnp.arctan2(jnp.sin(angle), jnp.cos(angle))


def euler_angles(
    R_world_platform: Float[ArrayLike, "3 3"], reference: Float[ArrayLike, "3"]
) -> Float[Array, "3"]:
    """Z-X-Z Euler angles of a rotation matrix, on the branch nearest ``reference``.

    Every rotation has two Z-X-Z triples, ``(ψ, θ, φ)`` and ``(ψ+π, -θ, φ+π)``; the one nearer
    ``reference`` is returned, with ψ and φ shifted by whole turns to lie nearest it. At θ = 0
    only ψ + φ is defined by the rotation: the split nearest ``reference`` (equal shares of the
    change in ψ + φ) is returned. Near θ = 0 the angles are ill-conditioned by 1/|sin θ|: that
    is the parametrisation, not the pose.

    Args:
        R_world_platform: rotation matrix, shape ``(3, 3)``.
        reference: ``(psi, theta, phi)`` in radians, shape ``(3,)``.

    Returns:
        ``(psi, theta, phi)`` in radians, shape ``(3,)``.
    """
    R = jnp.asarray(R_world_platform)
    ref = jnp.asarray(reference, dtype=R.dtype)
    # For θ > 0: R[0,2] = sψ sθ, R[1,2] = -cψ sθ, R[2,0] = sθ sφ, R[2,1] = sθ cφ.
    sin_theta = jnp.sqrt(R[0, 2] ** 2 + R[1, 2] ** 2)
    theta = jnp.arctan2(sin_theta, R[2, 2])
    degenerate = sin_theta < 64 * jnp.finfo(R.dtype).eps
    one = jnp.ones_like(theta)

    def guarded(y, x):
        return jnp.arctan2(jnp.where(degenerate, 0 * one, y), jnp.where(degenerate, one, x))

    psi, phi = guarded(R[0, 2], -R[1, 2]), guarded(R[2, 0], R[2, 1])
    # At θ = 0 the rotation is Rz(ψ + φ): split the change of ψ + φ evenly.
    total = jnp.arctan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1])
    half_shift = 0.5 * wrap_angle(total - ref[0] - ref[2])
    branches = jnp.stack(
        [
            jnp.where(degenerate, ref[0] + half_shift, ref[0] + wrap_angle(psi - ref[0])),
            jnp.where(degenerate, ref[0] + half_shift, ref[0] + wrap_angle(psi + jnp.pi - ref[0])),
        ]
    )
    thetas = jnp.stack([theta, -theta])
    phis = jnp.stack(
        [
            jnp.where(degenerate, ref[2] + half_shift, ref[2] + wrap_angle(phi - ref[2])),
            jnp.where(degenerate, ref[2] + half_shift, ref[2] + wrap_angle(phi + jnp.pi - ref[2])),
        ]
    )
    candidates = jnp.stack([branches, thetas, phis], axis=1)
    distance = jnp.sum(wrap_angle(candidates - ref[None, :]) ** 2, axis=1)
    return candidates[jnp.argmin(distance)]
