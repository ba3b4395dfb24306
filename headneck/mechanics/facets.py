"""Contact between two line surfaces (kernel): articular facets (the paper's Eqs. 9-13), and the
optional endplate and chin-chest pairs that use the same law.

Paper: contact when the two surfaces intersect within both lengths (Eqs. 9-10); F = K_eff δ
(Eq. 13) with δ the perpendicular distance, to the other surface, of the facet end point closest
to the intersection. Of the two penetrating end points (one per surface) the one closest to the
intersection is the one with the smaller depth, and it is the only penetrating end point whose
projection falls on the other surface (when the lines cross at angle φ, end points at distances
r_a < r_b from the intersection project r_a cos φ < r_b along the other surface).

Continuous form used here (docs/model.md, section 4): every end point P of either surface is a
candidate, with depth d_P behind the other surface's line (0 in front) and a span window
ω(t_P) = 1 while its projection t_P lies on the other surface, falling smoothly (C¹) to 0 over
``SPAN_FADE`` of that surface's length beyond its ends; e_P = d_P ω(t_P) depends only on P's
coordinates in the other segment's frame and is continuous in the state. The penetration is
the smooth maximum δ = (Σ e_P^p)^(1/p), p = ``NORM_P``: the paper's δ when one end point
qualifies (the usual crossing), at most 2^(1/p) − 1 (9 %) above the deepest when two do. The
forces are the gradient of the potential K_eff δ²/2: on each candidate's segment
K_eff δ (e_P/δ)^(p−1) (−∂e_P/∂P) at P, and the opposite force on the other segment at the same
point, so the law is conservative and conserves linear and angular momentum.

Contact damping (optional, ``[laws.contact] alpha``; 0 keeps the law conservative): the
Hunt & Crossley (1975) form with a linear spring, F = K_eff δ (1 + 3/2 α δ̇), never pulling
(the factor is clipped at 0). δ̇ = Σ (∂δ/∂e_P) ė_P with ė_P = ∂e_P/∂P · (v_P − v_other(P)), the
rate of P's depth in the other segment's frame. The damping acts along the same directions and
points as the elastic part, so momentum is still conserved, and it vanishes with δ, so the force
stays continuous; it dissipates K_eff δ · 3/2 α δ̇² ≥ 0.
"""
from __future__ import annotations

import math

from numba import njit

from .damping import damping_add, g_add
from .kinematics import point_state, torque
from .laws import C_CONTACT_ALPHA

SPAN_FADE = 0.1   # fraction of the other surface's length over which a candidate fades out
NORM_P = 8.0      # exponent of the smooth maximum that combines the candidates' depths (pow8)


@njit(cache=True, error_model="numpy")
def _apply(Q, y, seg, px, pz, fx, fz):
    """Add force (fx, fz) (N) acting at global point (px, pz) (m) of segment seg to Q."""
    Q[3 * seg] += fx
    Q[3 * seg + 1] += fz
    Q[3 * seg + 2] += torque(px - y[3 * seg], pz - y[3 * seg + 1], fx, fz)


@njit(cache=True, error_model="numpy")
def pow8(x: float) -> float:
    """x^NORM_P by three squarings (NORM_P = 8; pow is several times slower)."""
    x2 = x * x
    x4 = x2 * x2
    return x4 * x4


@njit(cache=True, error_model="numpy")
def span_window(t: float) -> tuple[float, float]:
    """ω(t) and dω/dt: 1 on [0, 1], falling to 0 at -SPAN_FADE and 1 + SPAN_FADE along a
    smoothstep 3s² − 2s³ (C¹, so the forces, which contain dω/dt, are continuous)."""
    if 0.0 <= t <= 1.0:
        return 1.0, 0.0
    if t < 0.0:
        s, sgn = 1.0 + t / SPAN_FADE, 1.0
    else:
        s, sgn = 1.0 - (t - 1.0) / SPAN_FADE, -1.0
    if s <= 0.0:
        return 0.0, 0.0
    return s * s * (3.0 - 2.0 * s), sgn * 6.0 * s * (1.0 - s) / SPAN_FADE


@njit(cache=True, error_model="numpy")
def candidate(px, pz, ox, oz, dx, dz, side, length, row):
    """Windowed depth e = d ω(t) (m) of point p behind the line o + t d (length m, rest side
    ``side``) into row = [e, px, pz, gx, gz], g = -∂e/∂p: the direction of the force on p."""
    nx, nz = -side * dz / length, side * dx / length     # unit normal toward p's rest side
    depth = -((px - ox) * nx + (pz - oz) * nz)           # > 0 behind the surface
    row[0], row[1], row[2], row[3], row[4] = 0.0, px, pz, 0.0, 0.0
    if depth <= 0.0:
        return
    l2 = length * length
    w, dw = span_window(((px - ox) * dx + (pz - oz) * dz) / l2)
    row[0] = depth * w
    row[3] = w * nx - depth * dw * dx / l2               # -∂e/∂p = ω n - d ω' d/|d|²
    row[4] = w * nz - depth * dw * dz / l2


@njit(cache=True, error_model="numpy")
def pair_contact(a1x, a1z, a2x, a2z, b1x, b1z, b2x, b2z, side_b, side_a, cand):
    """Penetration δ = (Σ e^P)^(1/P) (m) of surfaces A (upper) and B (lower); fills cand (4, ≥5)
    per end point (A1, A2, B1, B2) with e, px, pz and g = -∂e/∂p (see :func:`candidate`)."""
    dax, daz, dbx, dbz = a2x - a1x, a2z - a1z, b2x - b1x, b2z - b1z
    la, lb = math.sqrt(dax * dax + daz * daz), math.sqrt(dbx * dbx + dbz * dbz)
    candidate(a1x, a1z, b1x, b1z, dbx, dbz, side_b, lb, cand[0])
    candidate(a2x, a2z, b1x, b1z, dbx, dbz, side_b, lb, cand[1])
    candidate(b1x, b1z, a1x, a1z, dax, daz, side_a, la, cand[2])
    candidate(b2x, b2z, a1x, a1z, dax, daz, side_a, la, cand[3])
    emax = max(max(cand[0, 0], cand[1, 0]), max(cand[2, 0], cand[3, 0]))
    if emax <= 0.0:
        return 0.0
    acc = 0.0
    for i in range(4):
        acc += pow8(cand[i, 0] / emax)
    return emax * math.sqrt(math.sqrt(math.sqrt(acc)))   # the 8th root


@njit(cache=True, error_model="numpy")
def depth_rate(y, n: int, su: int, sl: int, delta: float, cand) -> float:
    """δ̇ (m/s) of a pair in contact: Σ (e_i/δ)^(p−1) ė_i, ė_i = −g_i · (v_i − v_other(p_i)),
    with cand[:, 5:7] the velocities of the candidate end points (A1, A2 upper; B1, B2 lower)."""
    rate = 0.0
    for i in range(4):
        e = cand[i, 0]
        if e <= 0.0:
            continue
        other = sl if i < 2 else su
        px, pz = cand[i, 1], cand[i, 2]
        om = y[3 * n + 3 * other + 2]
        vox = y[3 * n + 3 * other] + om * (pz - y[3 * other + 1])    # Eq. 4 at p, other segment
        voz = y[3 * n + 3 * other + 1] - om * (px - y[3 * other])
        r = e / delta
        rate -= pow8(r) / r * (cand[i, 3] * (cand[i, 5] - vox) + cand[i, 4] * (cand[i, 6] - voz))
    return rate


@njit(cache=True, error_model="numpy")
def contact_damping(y, su: int, sl: int, it: int, delta: float, c: float, cand, D, g, touched,
                    mark, rb: int) -> None:
    """D += c g gᵀ of a pair in contact (penetration delta > 0, cand from :func:`pair_contact`):
    g = −∂δ̇/∂v, the direction of its elastic force, over the candidates' two segments."""
    nt = 0
    for i in range(8):                # candidate i // 2, its own (even) or other segment
        ep = cand[i // 2, 0]
        if ep <= 0.0:
            continue
        w = pow8(ep / delta) / (ep / delta) * (1.0 if i % 2 == 0 else -1.0)   # ∂δ/∂e
        sg = (su if i < 4 else sl) if i % 2 == 0 else (sl if i < 4 else su)
        px, pz = cand[i // 2, 1], cand[i // 2, 2]
        wx, wz = w * cand[i // 2, 3], w * cand[i // 2, 4]
        nt = g_add(g, touched, mark, it, nt, sg, wx, wz,
                   torque(px - y[3 * sg], pz - y[3 * sg + 1], wx, wz))
    damping_add(D, g, touched, nt, rb, c)


@njit(cache=True, error_model="numpy")
def facet_forces(y, n: int, A, cs, Q, fc_force, fc_depth, fc_app, cand, I=None, rb: int = 0):
    """Contact forces of every pair into Q (the gradient of K_eff δ²/2); stores the magnitude of
    the resultant contact force on the upper segment (N; K_eff δ when one end point is in
    contact), penetration δ (m) and, per pair, fc_app = (fx, fz, px, pz): the resultant force on the
    upper segment and a point of its line of action (m). ``cand`` is (4, 7) scratch: per end point
    e, px, pz, gx, gz (:func:`candidate`) and its velocity vx, vz (m/s).

    With the IMEX scratch I (integrators.ImexScratch), also add each damped contact's
    c g gᵀ to I.D (rows of the free segments rb .. n − 1) as
    :func:`headneck.mechanics.integrators.damping_matrix` defines it, in the same walk (I None:
    compiled out)."""
    alpha = A.consts[C_CONTACT_ALPHA]
    ne = A.el_law.shape[0]
    for f in range(A.fc_k.shape[0]):
        su, sl = A.fc_seg[f, 0], A.fc_seg[f, 1]
        a1x, a1z, cand[0, 5], cand[0, 6], _, _ = point_state(y, n, su, A.fc_up[f, 0], A.fc_up[f, 1], cs)
        a2x, a2z, cand[1, 5], cand[1, 6], _, _ = point_state(y, n, su, A.fc_up[f, 2], A.fc_up[f, 3], cs)
        b1x, b1z, cand[2, 5], cand[2, 6], _, _ = point_state(y, n, sl, A.fc_lo[f, 0], A.fc_lo[f, 1], cs)
        b2x, b2z, cand[3, 5], cand[3, 6], _, _ = point_state(y, n, sl, A.fc_lo[f, 2], A.fc_lo[f, 3], cs)
        delta = pair_contact(a1x, a1z, a2x, a2z, b1x, b1z, b2x, b2z, A.fc_side[f, 0],
                             A.fc_side[f, 1], cand)
        fc_depth[f] = delta
        fc_app[f, 0] = 0.0
        fc_app[f, 1] = 0.0
        fc_app[f, 2] = 0.5 * (a1x + a2x)
        fc_app[f, 3] = 0.5 * (a1z + a2z)
        if delta <= 0.0:
            fc_force[f] = 0.0
            continue
        if I is not None:
            if alpha > 0.0:        # Hunt-Crossley damping: c = 3/2 α K δ along g = −∂δ̇/∂v
                contact_damping(y, su, sl, ne + f, delta, 1.5 * alpha * A.fc_k[f] * delta, cand,
                                I.D, I.g, I.touched, I.mark, rb)
        F = A.fc_k[f] * delta                              # Eq. 13 (series pedicles, model.py)
        if alpha > 0.0:                                    # Hunt & Crossley 1975: K δ (1 + 3/2 α δ̇)
            F *= max(0.0, 1.0 + 1.5 * alpha * depth_rate(y, n, su, sl, delta, cand))
        fux, fuz, mu = 0.0, 0.0, 0.0                       # resultant on the upper segment
        for i in range(4):
            e = cand[i, 0]
            if e <= 0.0:
                continue
            r = e / delta
            Fi = F * pow8(r) / r                           # K δ ∂δ/∂e_i = K δ (e_i/δ)^(p-1)
            px, pz = cand[i, 1], cand[i, 2]
            fx, fz = Fi * cand[i, 3], Fi * cand[i, 4]      # on p's segment; reaction at p
            own, other = (su, sl) if i < 2 else (sl, su)
            _apply(Q, y, own, px, pz, fx, fz)
            _apply(Q, y, other, px, pz, -fx, -fz)
            sgn = 1.0 if i < 2 else -1.0
            fux += sgn * fx
            fuz += sgn * fz
            mu += sgn * torque(px, pz, fx, fz)             # moment about the global origin
        fc_app[f, 0] = fux
        fc_app[f, 1] = fuz
        f2 = fux * fux + fuz * fuz
        fc_force[f] = math.sqrt(f2)                        # = K_eff δ with one candidate
        if f2 > 0.0:                                       # the point r ⟂ F with torque(r, F) = mu
            fc_app[f, 2] = -mu * fuz / f2
            fc_app[f, 3] = mu * fux / f2
