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

from .dynamics import Scratch, make_scratch, rhs  # noqa: F401  (Scratch re-exported)


class Tableau(NamedTuple):
    """Butcher tableau of an explicit method: A (s, s) strictly lower, b (s,), c (s,).

    An embedded pair also has ``e`` (s,) = b − b̂, the weights of the local error estimate
    (b̂ of order ``order_embedded``), and ``fsal`` (the last stage is the first of the next step:
    A[s-1] = b, c[s-1] = 1). ``e`` None: a fixed-step method."""
    name: str
    order: int
    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    e: np.ndarray | None = None
    order_embedded: int = 0
    fsal: bool = False

    @property
    def adaptive(self) -> bool:
        """True for an embedded pair (error-controlled stepping)."""
        return self.e is not None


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
METHODS = {t.name: t for t in (RK4, HEUN, EULER, BS3, DOPRI5)}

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
    for step in range(nsteps):
        rk_step(y, h, U[step], O, A, tA, tb, S)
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
    and a fraction zeta of every segment velocity removed after each step (the activation
    states are held). Returns the bad segment (>= 0) if the state left the bounds, else -1."""
    n = A.mass.shape[0]
    hold = y[6 * n:].copy()
    for _ in range(nsteps):
        rk_step(y, h, U, O, A, tA, tb, S)
        for j in range(3 * n, 6 * n):
            y[j] *= 1.0 - zeta
        y[6 * n:] = hold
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
                have_k0 = fsal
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
