"""Point kinematics of the planar segments in numpy, for all code that is not a numba kernel
(energy, validation, figures, tests); the kernels' own are in ``headneck.mechanics.kinematics``.

Numpy only (no model, no numba), so every room may import it: the figures of crashsim's
recorded poses as much as the library's energy check. The convention is docs/architecture.md's:
a segment-frame vector r = (rx, rz) turned by theta (flexion +) is
R(theta) r = (rx cos theta + rz sin theta, -rx sin theta + rz cos theta), and a point of a
segment moving with angular rate omega has d(R r)/dt = omega (oz, -ox) (Eqs. 1 and 4 of the
paper). State layout: y = [x, z, theta per segment (m, m, rad), their rates (m/s, m/s, rad/s)].
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["rotate", "segment_trig", "point_states", "to_frame"]


def rotate(theta: ArrayLike, rx: ArrayLike, rz: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """R(theta) r (m, for r in m; theta in rad, flexion +), element-wise over broadcast arrays:
    returns (ox, oz)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.multiply(rx, c) + np.multiply(rz, s), -np.multiply(rx, s) + np.multiply(rz, c)


def segment_trig(y: ArrayLike, n: int) -> np.ndarray:
    """(n, 2) array of (cos theta_i, sin theta_i) of the n segments of state y: the ``cs`` the
    kernels take (``headneck.mechanics.kinematics.segment_trig`` fills the same array)."""
    th = np.asarray(y, dtype=float)[2:3 * n:3]
    return np.column_stack([np.cos(th), np.sin(th)])


def point_states(y: ArrayLike, n: int, seg: ArrayLike, r: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Global positions (k, 2), m, and velocities (k, 2), m/s, of the local points r (k, 2), m,
    of segments seg (k,) at state y of n segments (Eqs. 1 and 4); as the kernel
    ``headneck.mechanics.kinematics.point_state``, for many points at once."""
    y = np.asarray(y, dtype=float)
    seg = np.asarray(seg, dtype=np.int64)
    r = np.asarray(r, dtype=float).reshape(-1, 2)
    q = y[:3 * n].reshape(n, 3)[seg]
    v = y[3 * n:6 * n].reshape(n, 3)[seg]
    ox, oz = rotate(q[:, 2], r[:, 0], r[:, 1])
    return (np.column_stack([q[:, 0] + ox, q[:, 1] + oz]),
            np.column_stack([v[:, 0] + v[:, 2] * oz, v[:, 1] - v[:, 2] * ox]))


def to_frame(x: ArrayLike, z: ArrayLike, theta: ArrayLike, px: ArrayLike, pz: ArrayLike,
             origin: ArrayLike = (0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Global points (px, pz), m, into the frame of a body at (x, z), m, turned by theta, rad:
    R(theta)^T (P - X) + origin, m (origin: where that frame's point X sits; the inverse of
    the pose)."""
    rx, rz = rotate(np.negative(theta), np.subtract(px, x), np.subtract(pz, z))
    return rx + origin[0], rz + origin[1]
