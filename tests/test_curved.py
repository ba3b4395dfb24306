"""Curved muscle paths (via points), Hunt-Crossley contact damping and the head-angle feedback
of the activation drives (docs/model.md section 11): each checked against an independent
computation (finite differences of the path potential, the dissipated energy of a bounce, the
drive law)."""
import dataclasses

import numpy as np
import pytest

from headneck import compile_model, load_parameters
from headneck.mechanics.dynamics import activation_rates, make_scratch, Options
from headneck.mechanics.elements import element_forces, element_tension, path_forces, path_length
from headneck.mechanics.energy import element_paths
from headneck.mechanics.facets import facet_forces
from headneck.mechanics.laws import (C_CONTACT_ALPHA, C_DELAY, C_FEEDBACK_RATE, C_TAU_ACT,
                                     C_TAU_DEACT, LAW_SPRING)
from headneck.points import segment_trig

MM = 1e-3


@pytest.fixture(scope="module")
def active():
    return compile_model(load_parameters("active"))


def _via_spring(model, k=2.0e4):
    """The model's arrays with a single element: a linear spring (rest length 90 % of its path)
    from segment 0 to the head through a via point on every segment between (the active set's
    first muscle that has via points, its law swapped for a spring)."""
    A = model.arrays
    e = int(np.flatnonzero(np.diff(A.el_via))[np.argmax(np.diff(A.el_via)[np.diff(A.el_via) > 0])])
    i, j = A.el_via[e], A.el_via[e + 1]
    one = lambda x: x[e:e + 1].copy()
    return A._replace(el_seg=one(A.el_seg), el_r=one(A.el_r), el_law=np.array([LAW_SPRING]),
                      el_k=np.array([k]), el_area=np.zeros(1), el_c=np.zeros(1),
                      el_L0=0.9 * one(A.el_L0),
                      el_p=np.pad([float(k)], (0, A.el_p.shape[1] - 1))[None, :],  # k_t = k
                      el_drive=np.array([-1]), el_via=np.array([0, j - i]),
                      via_seg=A.via_seg[i:j].copy(), via_r=A.via_r[i:j].copy())


def _state(model, rng, amp=0.3):
    n = model.n_segments
    y = np.zeros(model.n_state)
    q = np.column_stack([model.arrays.p0, np.zeros(n)])
    q[:, 2] = rng.uniform(-amp, amp, n)                # rad: a bent column
    q[:, :2] += rng.uniform(-0.01, 0.01, (n, 2))       # m
    y[:3 * n] = q.ravel()
    y[3 * n:6 * n] = rng.uniform(-1, 1, 3 * n)
    return y


def _Q(model, A, y):
    n = model.n_segments
    S = make_scratch(A, 1)
    cs = segment_trig(y, n)
    S.Q[:] = 0.0
    element_forces(y, n, A, cs, S.Q, S.tension, S.strain)
    return S.Q.copy(), S, cs


def test_active_muscles_have_via_points_and_rest_length_of_the_straight_line(active):
    """Every muscle crossing more than one level is curved, with one via point per segment it
    passes; in the initial posture its path is its straight line (rest length unchanged)."""
    A, n = active.arrays, active.n_segments
    nvia = np.diff(A.el_via)
    curved = np.flatnonzero(nvia)
    assert len(curved) > 40
    span = np.abs(A.el_seg[:, 1] - A.el_seg[:, 0]) - 1
    assert np.array_equal(nvia[curved], span[curved])
    a = A.p0[A.el_seg[:, 0]] + A.el_r[:, :2]
    b = A.p0[A.el_seg[:, 1]] + A.el_r[:, 2:]
    assert np.allclose(A.el_L0[curved], np.linalg.norm(b - a, axis=1)[curved], rtol=1e-4)


def test_path_forces_are_the_gradient_of_the_path_potential(active):
    """Q = −∂V/∂q for V = k (L − L0)²/2 along the path (central differences), and the loads are
    internal: zero resultant force and moment about the origin."""
    A = _via_spring(active)
    n = active.n_segments
    y = _state(active, np.random.default_rng(3))
    y[3 * n:6 * n] = 0.0
    Q, S, cs = _Q(active, A, y)

    def V(q):
        yy = y.copy()
        yy[:3 * n] = q
        c = segment_trig(yy, n)
        L, _ = path_length(yy, n, A, 0, c)
        return 0.5 * A.el_k[0] * (L - A.el_L0[0]) ** 2

    h = 1e-7
    grad = np.array([(V(y[:3 * n] + h * np.eye(3 * n)[i]) - V(y[:3 * n] - h * np.eye(3 * n)[i])) / (2 * h)
                     for i in range(3 * n)])
    assert np.max(np.abs(Q + grad)) < 1e-5 * np.max(np.abs(Q))
    x, z = y[0:3 * n:3], y[1:3 * n:3]
    assert abs(Q[0::3].sum()) < 1e-9 and abs(Q[1::3].sum()) < 1e-9
    assert abs(np.sum(Q[2::3] + z * Q[0::3] - x * Q[1::3])) < 1e-9


def test_path_rate_is_the_time_derivative_of_the_path_length(active):
    """L̇ of the kernel equals dL/dt along the motion (central difference in time), and the
    numpy helper for non-kernel code gives the same length and rate."""
    A = _via_spring(active)
    n = active.n_segments
    y = _state(active, np.random.default_rng(5))
    _, S, cs = _Q(active, A, y)
    L, Ld = path_length(y, n, A, 0, cs)
    dt = 1e-7

    def length_at(t):
        yy = y.copy()
        yy[:3 * n] += t * y[3 * n:6 * n]
        c = segment_trig(yy, n)
        return path_length(yy, n, A, 0, c)[0]

    assert Ld == pytest.approx((length_at(dt) - length_at(-dt)) / (2 * dt), rel=1e-6)
    m = active
    Lh, Ldh = element_paths(m, y)
    e = int(np.flatnonzero(np.diff(m.arrays.el_via))[0])
    Lk, Ldk = path_length(y, n, m.arrays, e, cs)
    assert Lh[e] == pytest.approx(Lk, rel=1e-12) and Ldh[e] == pytest.approx(Ldk, rel=1e-12)


def test_kernel_paths_equal_path_length_and_path_forces(active):
    """The element loop's written-out curved paths (elements.element_forces) give exactly what
    path_length, element_tension and path_forces give, element by element: the same tension and
    strain to the bit and the same generalised forces (each curved element alone)."""
    A0, n = active.arrays, active.n_segments
    y = _state(active, np.random.default_rng(11))
    curved = np.flatnonzero(np.diff(A0.el_via))
    assert len(curved) > 40
    for e in curved[::7]:
        i, j = A0.el_via[e], A0.el_via[e + 1]
        one = lambda x: x[e:e + 1].copy()
        A = A0._replace(el_seg=one(A0.el_seg), el_r=one(A0.el_r), el_law=one(A0.el_law),
                        el_k=one(A0.el_k), el_area=one(A0.el_area), el_c=one(A0.el_c),
                        el_L0=one(A0.el_L0),
                        el_p=one(A0.el_p), el_drive=one(A0.el_drive),
                        el_via=np.array([0, j - i]), via_seg=A0.via_seg[i:j].copy(),
                        via_r=A0.via_r[i:j].copy())
        Q, S, cs = _Q(active, A, y)
        L, Ld = path_length(y, n, A, 0, cs)
        d = A.el_drive[0]
        F = element_tension(A.el_law[0], L, Ld, A.el_L0[0], A.el_k[0], A.el_area[0], A.el_c[0],
                            A.consts,
                            A.el_p[0, 0], A.el_p[0, 1], y[6 * n + d] if d >= 0 else 0.0)
        assert S.tension[0] == F and S.strain[0] == (L - A.el_L0[0]) / A.el_L0[0]
        Qr = np.zeros_like(Q)
        path_forces(y, n, A, 0, F, cs, Qr)
        assert np.array_equal(Q, Qr)


def _contact_model(active, alpha):
    consts = active.arrays.consts.copy()
    consts[C_CONTACT_ALPHA] = alpha
    A = active.arrays._replace(fc_seg=np.array([[1, 0]], dtype=np.int64),
                               fc_up=np.array([[-5 * MM, 1 * MM, 5 * MM, 1 * MM]]),
                               fc_lo=np.array([[-5 * MM, 0.0, 5 * MM, 0.0]]),
                               fc_k=np.array([1.0e6]), fc_side=np.array([[1.0, -1.0]]), consts=consts)
    return A, make_scratch(A, 1)


def _contact_force(active, A, S, dz, vz):
    n = active.n_segments
    y = np.zeros(active.n_state)
    y[4] = dz                    # segment 1 moved down by -dz into segment 0's surface
    y[3 * n + 4] = vz
    cs = segment_trig(y, n)
    S.Q[:] = 0.0
    facet_forces(y, n, A, cs, S.Q, S.fc_force, S.fc_depth, S.fc_app, S.cand)
    return S.Q[4], S.fc_depth[0]


@pytest.mark.parametrize("vz", [-0.5, 0.0, 0.3, 2.0])
def test_hunt_crossley_force(active, vz):
    """Surfaces 1 mm apart at rest, pressed 0.5 mm into each other: the force is the conservative
    one times max(0, 1 + 3/2 α δ̇), δ̇ the time derivative of the penetration along the motion
    (central difference), and exactly the conservative one when α = 0."""
    alpha = 0.8
    A, S = _contact_model(active, alpha)
    A0, S0 = _contact_model(active, 0.0)
    z, dt = -1.5 * MM, 1e-9
    Fz, d = _contact_force(active, A, S, z, vz)
    F0, d0 = _contact_force(active, A0, S0, z, vz)
    assert d == d0 > 0.4 * MM
    rate = (_contact_force(active, A0, S0, z + vz * dt, vz)[1]
            - _contact_force(active, A0, S0, z - vz * dt, vz)[1]) / (2 * dt)
    assert Fz == pytest.approx(F0 * max(0.0, 1.0 + 1.5 * alpha * rate), rel=1e-6, abs=1e-9)
    assert F0 == pytest.approx(_contact_force(active, A0, S0, z, 0.0)[0], rel=1e-12)


def test_hunt_crossley_force_vanishes_at_first_touch(active):
    """Continuity: the damping term scales with δ, so the force → 0 as δ → 0 at any speed."""
    A, S = _contact_model(active, 0.8)
    f = [_contact_force(active, A, S, -(1 * MM + d), -3.0)[0] for d in (1e-6, 1e-8)]
    assert f[1] == pytest.approx(f[0] * 1e-2, rel=1e-3) and f[0] < 1.0e6 * 1e-6 * 10


def _rates(model, y, u, O):
    ydot = np.zeros(model.n_state)
    activation_rates(y, u, model.n_segments, O, model.arrays, ydot)
    return ydot


def test_head_angle_feedback_sets_the_drive_target(active):
    """After the reflex, u_j = clip(level_j + g_j (θ + T θ̇), 0, 1) with θ the head's flexion
    relative to segment 0; before it, the postural hold clip(base_j + k_j (θ + T θ̇), 0, 1). Checked through the activation rate at a = 0:
    a' = u (u/τ_act + (1 − u)/τ_deact)."""
    A, n = active.arrays, active.n_segments
    nd = len(active.drive_names)
    c = A.consts
    gains = np.array([-1.5, 2.0])[:nd]
    A2 = A._replace(act_gain=gains)
    m2 = dataclasses.replace(active, arrays=A2)
    O = Options(0.0, 0.0, False, False, 1, False)
    y = np.zeros(active.n_state)
    h = n - 1
    y[3 * h + 2], y[3 * n + 3 * h + 2] = 0.2, 1.0      # rad, rad/s
    y[6 * n + nd + 1] = c[C_DELAY] + 1e-3               # time since the onset: after the reflex
    rd = _rates(m2, y, np.zeros(7), O)
    err = 0.2 + c[C_FEEDBACK_RATE] * 1.0
    for j in range(nd):
        u = min(1.0, max(0.0, A.act_level[j] + gains[j] * err))
        assert rd[6 * n + j] == pytest.approx(u * (u / c[C_TAU_ACT] + (1 - u) / c[C_TAU_DEACT]), rel=1e-12)
    y[6 * n + nd + 1] = 0.5 * c[C_DELAY]               # before the reflex: the base and the hold
    rd = _rates(m2, y, np.zeros(7), O)
    for j in range(nd):
        u = min(1.0, max(0.0, A.act_base[j] + A.act_hold[j] * err))
        assert rd[6 * n + j] == pytest.approx(u * (u / c[C_TAU_ACT] + (1 - u) / c[C_TAU_DEACT]), rel=1e-12)


def test_chin_chest_contact_is_not_a_neck_load(active):
    """The chin-chest pair loads the head from the chest: no neck section counts it."""
    cc = [i for i, nm in enumerate(active.contact_names) if nm.startswith("chin_chest")]
    assert cc
    for cut in active.cuts:
        assert all(cut.fc_cross[i] == 0.0 for i in cc)
