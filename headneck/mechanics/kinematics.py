"""Planar rigid-body kinematics (kernels). State layout: q = [x, z, theta] per segment (global CG
position, m, and rotation from the initial posture, rad, flexion +), v = their rates.

Rotation of a moving-frame vector r by theta (flexion +): R r = (rx c + rz s, -rx s + rz c)."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def rotate(theta: float, rx: float, rz: float) -> tuple[float, float]:
    """R(theta) r (Eq. 1's r[cos(theta+psi), sin(theta+psi)] in Cartesian form), m."""
    c, s = math.cos(theta), math.sin(theta)
    return rx * c + rz * s, -rx * s + rz * c


@njit(cache=True, error_model="numpy")
def segment_trig(y, n: int, cs) -> None:
    """cs[i] = (cos theta_i, sin theta_i) for every segment (computed once per evaluation)."""
    for i in range(n):
        cs[i, 0] = math.cos(y[3 * i + 2])
        cs[i, 1] = math.sin(y[3 * i + 2])


@njit(cache=True, error_model="numpy")
def point_state(y, n: int, seg: int, rx: float, rz: float, cs):
    """Global position (m) and velocity (m/s) of a point of segment `seg` (Eqs. 1 and 4), with
    cs from :func:`segment_trig`. Returns (px, pz, vx, vz, ox, oz), (ox, oz) = R r the arm."""
    x, z = y[3 * seg], y[3 * seg + 1]
    vx, vz, om = y[3 * n + 3 * seg], y[3 * n + 3 * seg + 1], y[3 * n + 3 * seg + 2]
    c, s = cs[seg, 0], cs[seg, 1]
    ox, oz = rx * c + rz * s, -rx * s + rz * c
    # d(R r)/dt = omega * (oz, -ox) for this rotation sense (Eq. 4)
    return x + ox, z + oz, vx + om * oz, vz - om * ox, ox, oz


@njit(cache=True, error_model="numpy")
def torque(ox: float, oz: float, fx: float, fz: float) -> float:
    """Torque about the CG (flexion +) of force f at arm o: tau = oz fx - ox fz (Eq. 7)."""
    return oz * fx - ox * fz
