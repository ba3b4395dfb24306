"""headneck.points, the numpy point kinematics of non-kernel code, against the kernels'
(headneck.mechanics.kinematics) and against its own inverse."""
from __future__ import annotations

import numpy as np

from headneck.mechanics.kinematics import point_state, rotate as kernel_rotate
from headneck.mechanics.kinematics import segment_trig as kernel_trig
from headneck.points import point_states, rotate, segment_trig, to_frame

N = 9  # segments


def _state(rng: np.random.Generator) -> np.ndarray:
    y = rng.normal(size=6 * N)
    y[2:3 * N:3] *= 2.0   # angles of a few rad
    return y


def test_point_states_equal_the_kernel_point_state():
    rng = np.random.default_rng(10)
    for _ in range(5):
        y = _state(rng)
        seg = rng.integers(0, N, size=7)
        r = rng.normal(scale=0.05, size=(7, 2))
        cs = np.zeros((N, 2))
        kernel_trig(y, N, cs)
        np.testing.assert_array_equal(segment_trig(y, N), cs)
        p, v = point_states(y, N, seg, r)
        for k in range(len(seg)):
            px, pz, vx, vz, _, _ = point_state(y, N, int(seg[k]), r[k, 0], r[k, 1], cs)
            np.testing.assert_allclose(p[k], (px, pz), rtol=0, atol=1e-15)
            np.testing.assert_allclose(v[k], (vx, vz), rtol=0, atol=1e-14)


def test_velocity_is_the_time_derivative_of_position():
    """v of point_states equals the central difference of the positions along y + t ydot."""
    rng = np.random.default_rng(3)
    y = _state(rng)
    seg, r = np.arange(N), rng.normal(scale=0.05, size=(N, 2))
    h = 1e-6
    drift = np.concatenate([y[3 * N:], np.zeros(3 * N)])   # positions move with their rates
    p1, _ = point_states(y + h * drift, N, seg, r)
    p0, _ = point_states(y - h * drift, N, seg, r)
    _, v = point_states(y, N, seg, r)
    np.testing.assert_allclose((p1 - p0) / (2 * h), v, rtol=1e-7, atol=1e-8)


def test_rotate_matches_the_kernel_and_to_frame_inverts_a_pose():
    rng = np.random.default_rng(7)
    th, rx, rz = rng.normal(size=3)
    assert np.allclose(rotate(th, rx, rz), kernel_rotate(th, rx, rz), rtol=0, atol=1e-15)
    assert np.allclose(rotate(0.3, 1.0, 0.0), (np.cos(0.3), -np.sin(0.3)))   # flexion +: ex down
    x, z, t = 0.1, -0.2, 0.7
    lx, lz = rng.normal(size=(2, 5))
    ox, oz = rotate(t, lx, lz)
    bx, bz = to_frame(x, z, t, x + ox, z + oz, origin=(0.5, 0.25))
    np.testing.assert_allclose(bx, lx + 0.5, atol=1e-15)
    np.testing.assert_allclose(bz, lz + 0.25, atol=1e-15)
