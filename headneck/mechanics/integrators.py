"""Explicit Runge-Kutta integration. A method is data (a Butcher tableau), as in scipy's
``solve_ivp``; one kernel steps any explicit tableau with the inputs sampled at the stage times,
and one kernel steps any embedded pair with error control.

The paper's method is the classical 4th-order Runge-Kutta scheme (RK4, fixed step). The embedded
pairs (``BS3``: Bogacki & Shampine 1989, 3(2), 4 stages, first same as last; ``DOPRI5``: Dormand &
Prince 1980, 5(4), 7 stages, first same as last) carry error weights ``e`` = b − b̂: the local
error estimate of a step is h Σ e_i k_i, and :func:`rk_adaptive` accepts a step when its RMS
norm, scaled by atol + rtol |y|, is at most 1 (Hairer, Nørsett & Wanner, Solving ODEs I, II.4).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .dynamics import (N_INPUTS, Options, Scratch, make_scratch, resting_activations, rhs,  # noqa: F401  (Scratch re-exported)
                       switch_correction)


class Tableau(NamedTuple):
    """Butcher tableau of an explicit method: A (s, s) strictly lower, b (s,), c (s,).

    An embedded pair also has ``e`` (s,) = b − b̂, the weights of the local error estimate
    (b̂ of order ``order_embedded``), and ``fsal`` (the last stage is the first of the next step:
    A[s-1] = b, c[s-1] = 1). ``e`` None: a fixed-step method.

    An additive (IMEX) pair also has ``AI`` (s, s), the lower-triangular tableau of the implicit
    part (an ESDIRK: AI[0, 0] = 0, then the diagonal γ), with the same b and c: the linear dashpot
    forces are taken implicitly (:func:`imex_steps`), everything else explicitly with A."""
    name: str
    order: int
    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    e: np.ndarray | None = None
    order_embedded: int = 0
    fsal: bool = False
    AI: np.ndarray | None = None

    @property
    def adaptive(self) -> bool:
        """True for an embedded pair (error-controlled stepping)."""
        return self.e is not None

    @property
    def imex(self) -> bool:
        """True for an additive pair (dashpots implicit, the rest explicit)."""
        return self.AI is not None


RK4 = Tableau("RK4", 4, np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]]),
              np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]), np.array([0, 0.5, 0.5, 1.0]))
HEUN = Tableau("Heun", 2, np.array([[0, 0], [1.0, 0]]), np.array([0.5, 0.5]), np.array([0, 1.0]))
EULER = Tableau("Euler", 1, np.array([[0.0]]), np.array([1.0]), np.array([0.0]))
# Bogacki & Shampine (1989), "A 3(2) pair of Runge-Kutta formulas", Appl. Math. Lett. 2:321.
_BS3_B = np.array([2 / 9, 1 / 3, 4 / 9, 0.0])
BS3 = Tableau("BS3", 3, np.array([[0, 0, 0, 0], [1 / 2, 0, 0, 0], [0, 3 / 4, 0, 0],
                                  [2 / 9, 1 / 3, 4 / 9, 0]]),
              _BS3_B, np.array([0, 1 / 2, 3 / 4, 1.0]),
              _BS3_B - np.array([7 / 24, 1 / 4, 1 / 3, 1 / 8]), 2, True)
# Dormand & Prince (1980), "A family of embedded Runge-Kutta formulae", J. Comp. Appl. Math.
# 6:19 (RK5(4)7M, scipy's RK45).
_DP_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
DOPRI5 = Tableau("DOPRI5", 5, np.array([
    [0, 0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0]]),
    _DP_B, np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0]),
    _DP_B - np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100,
                      1 / 40]), 4, True)
# Additive (IMEX) pairs of Kennedy & Carpenter (2003), "Additive Runge-Kutta schemes for
# convection-diffusion-reaction equations", Appl. Numer. Math. 44:139 (their coefficient tables
# of ARK3(2)4L[2]SA and ARK4(3)6L[2]SA; the ESDIRK parts L-stable and stiffly accurate, AI[-1] = b).
_G3 = 0.4358665215084589994160194511935568425293
_ARK3_B = np.array([1471266399579 / 7840856788654, -4482444167858 / 7529755066697,
                    11266239266428 / 11593286722821, 1767732205903 / 4055673282236])
ARK3 = Tableau("ARK3", 3, np.array([
    [0, 0, 0, 0],
    [1767732205903 / 2027836641118, 0, 0, 0],
    [5535828885825 / 10492691773637, 788022342437 / 10882634858940, 0, 0],
    [6485989280629 / 16251701735622, -4246266847089 / 9704473918619,
     10755448449292 / 10357097424841, 0]]),
    _ARK3_B, np.array([0, 1767732205903 / 2027836641118, 3 / 5, 1.0]), AI=np.array([
        [0, 0, 0, 0],
        [_G3, _G3, 0, 0],
        [0.2576482460664272457999960162840797092643, -0.09351476757488624521601546747763655179361,
         _G3, 0],
        list(_ARK3_B)]))
_ARK4_B = np.array([82889 / 524892, 0, 15625 / 83664, 69875 / 102672, -2260 / 8211, 1 / 4])
ARK4 = Tableau("ARK4", 4, np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 2, 0, 0, 0, 0, 0],
    [13861 / 62500, 6889 / 62500, 0, 0, 0, 0],
    [-116923316275 / 2393684061468, -2731218467317 / 15368042101831,
     9408046702089 / 11113171139209, 0, 0, 0],
    [-451086348788 / 2902428689909, -2682348792572 / 7519795681897,
     12662868775082 / 11960479115383, 3355817975965 / 11060851509271, 0, 0],
    [647845179188 / 3216320057751, 73281519250 / 8382639484533, 552539513391 / 3454668386233,
     3354512671639 / 8306763924573, 4040 / 17871, 0]]),
    _ARK4_B, np.array([0, 1 / 2, 83 / 250, 31 / 50, 17 / 20, 1.0]), AI=np.array([
        [0, 0, 0, 0, 0, 0],
        [1 / 4, 1 / 4, 0, 0, 0, 0],
        [8611 / 62500, -1743 / 31250, 1 / 4, 0, 0, 0],
        [5012029 / 34652500, -654441 / 2922500, 174375 / 388108, 1 / 4, 0, 0],
        [15267082809 / 155376265600, -71443401 / 120774400, 730878875 / 902184768,
         2285395 / 8070912, 1 / 4, 0],
        list(_ARK4_B)]))
METHODS = {t.name: t for t in (RK4, HEUN, EULER, BS3, DOPRI5, ARK3, ARK4)}

#: Tolerances of the embedded pairs (Simulator ``rtol``/``atol`` defaults): relative, and
#: absolute in the state's units (m, rad, m/s, rad/s, 1, m/s², s).
DEFAULT_RTOL = 1.0e-6
DEFAULT_ATOL = 1.0e-8

# Runaway bounds: a state beyond them is reported, not integrated on.
MAX_SPEED = 1.0e3     # m/s
MAX_RATE = 1.0e5      # rad/s


@njit(cache=True, error_model="numpy")
def check_state(y, n: int) -> int:
    """-1 if the state is finite and bounded, else the index of the first offending segment."""
    for i in range(n):
        for j in range(3):
            if not math.isfinite(y[3 * i + j]) or not math.isfinite(y[3 * n + 3 * i + j]):
                return i
        vx, vz, om = y[3 * n + 3 * i], y[3 * n + 3 * i + 1], y[3 * n + 3 * i + 2]
        if vx * vx + vz * vz > MAX_SPEED * MAX_SPEED or abs(om) > MAX_RATE:
            return i
    return -1


@njit(cache=True, error_model="numpy")
def rk_step(y, h: float, Ustep, O, A, tA, tb, S) -> None:
    """One explicit-RK step of size h in place: stage i evaluates the RHS at
    y + h sum_l A[i, l] k_l with the inputs Ustep[i] (Ustep (s, N_INPUTS)), then
    y += h sum_i b_i k_i (the Butcher tableau tA, tb)."""
    m = y.shape[0]
    s = tb.shape[0]
    for i in range(s):
        for j in range(m):
            acc = y[j]
            for l in range(i):
                if tA[i, l] != 0.0:
                    acc += h * tA[i, l] * S.k[l, j]
            S.ytmp[j] = acc
        rhs(S.ytmp, Ustep[i], O, A, S, S.k[i])
    for j in range(m):
        acc = 0.0
        for i in range(s):
            acc += tb[i] * S.k[i, j]
        y[j] += h * acc


@njit(cache=True, error_model="numpy")
def rk_steps(y, h: float, nsteps: int, U, O, A, tA, tb, S, rec_every: int, Y):
    """Advance y in place by nsteps explicit-RK steps of size h.

    U has shape (nsteps, s, N_INPUTS): the inputs at every stage time t_n + c_i h. Every
    ``rec_every`` steps the state is copied into the next row of Y (row 0 = initial state).
    Returns (steps_done, bad_segment): bad_segment >= 0 if the state left the bounds."""
    n = A.mass.shape[0]
    row = 0
    if rec_every > 0:
        Y[0, :] = y
        row = 1
    y0 = np.empty_like(y)
    for step in range(nsteps):
        y0[:] = y
        rk_step(y, h, U[step], O, A, tA, tb, S)
        switch_correction(y0, y, h, n, O, A)
        bad = check_state(y, n)
        if bad >= 0:
            return step + 1, bad
        if rec_every > 0 and (step + 1) % rec_every == 0:
            Y[row, :] = y
            row += 1
    return nsteps, -1


@njit(cache=True, error_model="numpy")
def relax_steps(y, h: float, nsteps: int, U, zeta: float, O, A, tA, tb, S) -> int:
    """Dynamic relaxation: nsteps explicit-RK steps with the stage inputs U (s, N_INPUTS) held
    and a fraction zeta of every segment velocity removed after each step (the onset states
    held, the activations at their resting values: the postural hold's targets at the step's
    posture, in either activation mode). Returns the bad segment (>= 0) if the state
    left the bounds, else -1."""
    n = A.mass.shape[0]
    hold = y[6 * n:].copy()
    for _ in range(nsteps):
        rk_step(y, h, U, O, A, tA, tb, S)
        for j in range(3 * n, 6 * n):
            y[j] *= 1.0 - zeta
        y[6 * n:] = hold
        resting_activations(y, n, A)
        bad = check_state(y, n)
        if bad >= 0:
            return bad
    return -1


@njit(cache=True, error_model="numpy")
def input_at(t: float, Ut0: float, Udt: float, U, out) -> None:
    """Inputs at time t (s) into out: U (nu, N_INPUTS) sampled at Ut0 + k Udt, linear between
    samples, held beyond the ends; one row: held constant (zero-order hold)."""
    nu = U.shape[0]
    if nu == 1:
        out[:] = U[0]
        return
    x = (t - Ut0) / Udt
    if x <= 0.0:
        out[:] = U[0]
        return
    k = int(math.floor(x))
    if k >= nu - 1:
        out[:] = U[nu - 1]
        return
    w = x - k
    for j in range(out.shape[0]):
        out[j] = U[k, j] + w * (U[k + 1, j] - U[k, j])


@njit(cache=True, error_model="numpy")
def rk_adaptive(y, t0: float, t_rec, Y, h: float, Ut0: float, Udt: float, U, O, A, tA, tb, tc,
                te, fsal: bool, q: int, rtol: float, atol: float, hmax: float, S, ustage, yerr,
                max_steps: int):
    """Error-controlled stepping with an embedded pair from t0 through the increasing times
    t_rec (s), y in place; the state at each t_rec[i] into Y[i] (steps end exactly there).

    h: the first trial step (s). Inputs: :func:`input_at` (U, Ut0, Udt) at every stage time. A
    step is accepted when err = RMS_i(h Σ e_k K_ki / (atol + rtol max(|y_i|, |y_new,i|))) ≤ 1;
    the next step is h · min(5, max(0.2, 0.9 err^(−1/(q+1)))) (no growth right after a rejection),
    capped at hmax; q is the order of the embedded solution. ustage (N_INPUTS,), yerr (m,):
    scratch. Returns (h_next, accepted, rejected, records_done, bad): bad ≥ 0 is the segment
    whose state left the bounds, or -2 if more than max_steps steps were tried, else -1."""
    n = A.mass.shape[0]
    m = y.shape[0]
    s = tb.shape[0]
    t = t0
    acc_n, rej_n = 0, 0
    have_k0 = False
    last_rejected = False
    expo = -1.0 / (q + 1.0)
    for r in range(t_rec.shape[0]):
        t_end = t_rec[r]
        while t < t_end:
            if acc_n + rej_n >= max_steps:
                return h, acc_n, rej_n, r, -2
            if h > hmax:
                h = hmax
            hs = h                                 # this step; h: the controller's size
            last = False
            if t + hs >= t_end - 1e-12 * max(1.0, abs(t_end)):
                hs = t_end - t
                last = True
            for i in range(s):
                if i == 0 and have_k0:
                    continue
                for j in range(m):
                    a = y[j]
                    for l in range(i):
                        if tA[i, l] != 0.0:
                            a += hs * tA[i, l] * S.k[l, j]
                    S.ytmp[j] = a
                input_at(t + tc[i] * hs, Ut0, Udt, U, ustage)
                rhs(S.ytmp, ustage, O, A, S, S.k[i])
            err = 0.0
            for j in range(m):
                b_acc = 0.0
                e_acc = 0.0
                for i in range(s):
                    b_acc += tb[i] * S.k[i, j]
                    e_acc += te[i] * S.k[i, j]
                ynew = y[j] + hs * b_acc
                yerr[j] = ynew
                sc = atol + rtol * max(abs(y[j]), abs(ynew))
                z = hs * e_acc / sc
                err += z * z
            err = math.sqrt(err / m)
            if err <= 1.0:                     # accept (a NaN error is a rejection)
                moved = switch_correction(y, yerr, hs, n, O, A)
                for j in range(m):
                    y[j] = yerr[j]
                t = t_end if last else t + hs
                acc_n += 1
                bad = check_state(y, n)
                if bad >= 0:
                    return h, acc_n, rej_n, r, bad
                if fsal:                           # k_s = f(t + h, y_new): the next k_1
                    for j in range(m):
                        S.k[0, j] = S.k[s - 1, j]
                have_k0 = fsal and not moved       # a located switch moved y: evaluate afresh
                fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** expo))
                if last_rejected and fac > 1.0:
                    fac = 1.0
                if not last or fac < 1.0:          # a step cut short to a record time
                    h = hs * fac                   # keeps the controller's larger h
                else:
                    h = max(h, hs * fac)
                last_rejected = False
            else:                                  # reject: (t, y) and so k_1 stand
                rej_n += 1
                have_k0 = True
                h = hs * (0.2 if not math.isfinite(err) else max(0.2, 0.9 * err ** expo))
                last_rejected = True
                if h < 1e-14:
                    return h, acc_n, rej_n, r, n - 1
        for j in range(m):
            Y[r, j] = y[j]
    return h, acc_n, rej_n, t_rec.shape[0], -1


# --- additive (IMEX) stepping: the damping implicit ----------------------------------------

class ImexScratch(NamedTuple):
    """Work arrays of :func:`imex_steps` (allocated once per simulator)."""
    kI: np.ndarray     # (s, m) stage derivatives of the implicit (damping) part
    D: np.ndarray      # (3n, 3n) the damping matrix D = Σ c g gᵀ at the step's start, N s/m
    K: np.ndarray      # (3n, 3n) Cholesky factor of M + h γ D over the free rows
    r: np.ndarray      # (3n,) right-hand side / solution of a stage's solve
    g: np.ndarray      # (n, 3) one element's g = ∂L̇/∂v per segment (x, z, θ)
    touched: np.ndarray  # (n,) int64: the segments of that g
    mark: np.ndarray   # (n,) int64: the element that last touched each segment
    cand: np.ndarray   # (4, 7) contact candidates (facets.pair_contact)


def make_imex_scratch(arrays, stages: int) -> ImexScratch:
    n = arrays.mass.shape[0]
    m = 6 * n + (arrays.act_base.shape[0] + 2 if arrays.act_base.shape[0] else 0)
    return ImexScratch(np.zeros((stages, m)), np.zeros((3 * n, 3 * n)), np.zeros((3 * n, 3 * n)),
                       np.zeros(3 * n), np.zeros((n, 3)), np.zeros(n, dtype=np.int64),
                       np.zeros(n, dtype=np.int64), np.zeros((4, 7)))


def damping_matrix(y, n: int, rb: int, A, cs, I) -> None:  # noqa: ARG001  (n, cs: from y)
    """I.D = Σ c g gᵀ (3n × 3n, N s/m): the velocity dependence of the generalised forces at y,
    Q(v) ≈ Q(0) − D v (cs: the segments' cos, sin at y). Each element adds its slope
    c = ∂F/∂L̇ (:func:`~headneck.mechanics.elements.tension_rate_slope`: a dashpot's c, a
    muscle's damping and its Hill force-velocity slope) along g = ∂L̇/∂v (Eq. 5 with the point
    velocities of Eq. 4; a curved path the sum over its pieces); each contact in contact with
    Hunt & Crossley damping, F = K δ (1 + 3/2 α δ̇), adds c = 3/2 α K δ along g = −∂δ̇/∂v
    (facets.depth_rate), the direction of its elastic force (facets.facet_forces). Only the
    lower triangle of the rows of the free segments (rb .. n − 1) is formed, then copied to the
    upper one (damping.damping_symmetrize): :func:`damping_factor` reads the lower triangle,
    :func:`damping_solve` and :func:`damping_rates` whole rows of the free segments.

    D is built in the force walk (``rhs(..., I, rb)``: elements.element_forces and
    facets.facet_forces add each term where they compute the element's path and the contact's
    candidates); :func:`imex_step` takes it from its first stage's evaluation at y_n. This
    function is that walk on its own (Python, for tests and benchmarks: it allocates a scratch for
    the forces, which it discards; cs is recomputed from y, the options do not enter D)."""
    S = make_scratch(A, 1)
    rhs(y, np.zeros(N_INPUTS), Options(0.0, 0.0, False, True, 1, False), A, S, S.k[0], I, rb)


@njit(cache=True, error_model="numpy")
def damping_factor(n: int, f0: int, hg: float, A, I) -> None:
    """I.K = the Cholesky factor (lower) of M + hγ D_ff over the free rows f0 .. 3n − 1."""
    N = 3 * n
    K, D = I.K, I.D
    for j in range(f0, N):
        seg = j // 3
        s = (A.inertia[seg] if j % 3 == 2 else A.mass[seg]) + hg * D[j, j]
        for k in range(f0, j):
            s -= K[j, k] * K[j, k]
        d = math.sqrt(s)
        K[j, j] = d
        for i in range(j + 1, N):
            s = hg * D[i, j]
            for k in range(f0, j):
                s -= K[i, k] * K[j, k]
            K[i, j] = s / d


@njit(cache=True, error_model="numpy")
def damping_solve(y, n: int, f0: int, hg: float, A, I) -> None:
    """The implicit stage equation of the free velocities, in place in y: v = X + hγ f_I(v),
    X the stage's explicit part (y on entry), i.e. (M + hγ D_ff) v_f = M X_f − hγ D_fb v_b (f the
    free rows, b the prescribed base), solved for the correction Δ = v_f − X_f:
    (M + hγ D_ff) Δ = −hγ (D X)_f, with the factor of :func:`damping_factor` (D = 0: Δ = 0)."""
    N = 3 * n
    v0 = 3 * n
    K, D, r = I.K, I.D, I.r
    for i in range(f0, N):
        s = 0.0
        for j in range(N):                    # D symmetric on the free rows (damping_symmetrize)
            s += D[i, j] * y[v0 + j]
        r[i] = -hg * s
    for i in range(f0, N):                    # K z = r
        s = r[i]
        for k in range(f0, i):
            s -= K[i, k] * r[k]
        r[i] = s / K[i, i]
    for i in range(N - 1, f0 - 1, -1):        # Kᵀ Δ = z
        s = r[i]
        for k in range(i + 1, N):
            s -= K[k, i] * r[k]
        r[i] = s / K[i, i]
    for i in range(f0, N):
        y[v0 + i] += r[i]


@njit(cache=True, error_model="numpy")
def damping_rates(y, n: int, f0: int, A, I, out) -> None:
    """The implicit part f_I(y) = −M⁻¹ D v into out (length of y), in the velocity rows of the
    free segments (from 3n + f0; zero elsewhere: the base's accelerations are inputs)."""
    for j in range(out.shape[0]):
        out[j] = 0.0
    v0 = 3 * n
    D = I.D
    for i in range(f0, 3 * n):
        s = 0.0
        for j in range(3 * n):                # D symmetric on the free rows (damping_symmetrize)
            s += D[i, j] * y[v0 + j]
        seg = i // 3
        out[v0 + i] = -s / (A.inertia[seg] if i % 3 == 2 else A.mass[seg])


@njit(cache=True, error_model="numpy")
def imex_step(y, h: float, Ustep, O, A, tA, tAI, tb, S, I) -> None:
    """One additive Runge-Kutta step of size h in place (Kennedy & Carpenter 2003, Eq. 3 with
    both parts' weights b), with the splitting f = f_E + f_I fixed for the step at its start:
    f_I(y) = −M⁻¹ D v, D the damping matrix at the step's start (:func:`damping_matrix`), linear
    in the velocities, and f_E = rhs − f_I. Y_i = y + h Σ_{l<i} (A_il f_E(Y_l) + AI_il f_I(Y_l)) +
    h γ f_I(Y_i): one factorisation of M + hγ D per step (the ESDIRK's one γ), one solve per
    implicit stage; y += h Σ b_i (f_E + f_I)(Y_i). Without damping (D = 0) it is rk_step with
    the explicit tableau."""
    m = y.shape[0]
    s = tb.shape[0]
    n = A.mass.shape[0]
    f0 = 0 if O.base_free else 3 * O.rigid_base
    hg = 0.0
    for i in range(s):
        if tAI[i, i] != 0.0:
            hg = h * tAI[i, i]
    if tAI[0, 0] != 0.0:            # an implicit first stage needs D before its evaluation
        rhs(y, Ustep[0], O, A, S, S.k[0], I, f0 // 3)
        damping_factor(n, f0, hg, A, I)
    for i in range(s):
        for j in range(m):
            acc = y[j]
            for l in range(i):
                if tA[i, l] != 0.0 or tAI[i, l] != 0.0:
                    acc += h * tA[i, l] * S.k[l, j] + h * tAI[i, l] * I.kI[l, j]
            S.ytmp[j] = acc
        if i == 0 and tAI[0, 0] == 0.0:
            # The explicit first stage (the ESDIRKs here): Y_1 = y_n, and its evaluation builds D
            # at y_n in the same walk over the elements and contacts, then its factor.
            rhs(S.ytmp, Ustep[i], O, A, S, S.k[i], I, f0 // 3)
            damping_factor(n, f0, hg, A, I)
            damping_rates(S.ytmp, n, f0, A, I, I.kI[i])
        else:
            if tAI[i, i] != 0.0:
                damping_solve(S.ytmp, n, f0, hg, A, I)
            damping_rates(S.ytmp, n, f0, A, I, I.kI[i])
            rhs(S.ytmp, Ustep[i], O, A, S, S.k[i])
        for j in range(m):
            S.k[i, j] -= I.kI[i, j]
    for j in range(m):
        acc = 0.0
        for i in range(s):
            acc += tb[i] * (S.k[i, j] + I.kI[i, j])
        y[j] += h * acc


@njit(cache=True, error_model="numpy")
def imex_steps(y, h: float, nsteps: int, U, O, A, tA, tAI, tb, S, I, rec_every: int, Y):
    """:func:`rk_steps` with an additive pair (:func:`imex_step`); the same arguments and
    results, plus the implicit tableau tAI and the scratch I (:func:`make_imex_scratch`)."""
    n = A.mass.shape[0]
    row = 0
    if rec_every > 0:
        Y[0, :] = y
        row = 1
    y0 = np.empty_like(y)
    for step in range(nsteps):
        y0[:] = y
        imex_step(y, h, U[step], O, A, tA, tAI, tb, S, I)
        switch_correction(y0, y, h, n, O, A)
        bad = check_state(y, n)
        if bad >= 0:
            return step + 1, bad
        if rec_every > 0 and (step + 1) % rec_every == 0:
            Y[row, :] = y
            row += 1
    return nsteps, -1
