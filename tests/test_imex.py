"""Additive (IMEX) Runge-Kutta pairs (ARK3, ARK4): the tableaux' order conditions (explicit,
implicit and coupling), the implicit part equal to the model's damping, the observed orders,
stability far beyond RK4's limit on stiff dashpots, equality with the explicit tableau without
damping, and the Simulator paths (simulate, step, state round trip)."""
import dataclasses
import itertools

import numpy as np
import pytest

from headneck import Simulator, compile_model, load_parameters, simulate
from headneck.mechanics.dynamics import N_INPUTS, make_scratch, rhs
from headneck.mechanics.integrators import (ARK3, ARK4, METHODS, RK4, Tableau, damping_matrix,
                                            imex_steps, make_imex_scratch, rk_steps)
from headneck.mechanics.kinematics import segment_trig
from headneck.mechanics.laws import LAW_DAMPER

PAIRS = (ARK3, ARK4)

# Rooted trees up to order 4 as nested tuples of children: the elementary weight of a tree with
# its non-root nodes coloured (E: A, I: AI) must be 1/γ(t) for an additive method of that order
# (Kennedy & Carpenter 2003, section 2: the bicoloured-tree conditions with b^E = b^I).
_TREES = {1: [()], 2: [((),)], 3: [((), ()), (((),),)],
          4: [((), (), ()), ((), ((),)), (((), ()),), ((((),),),)]}


def _nodes(t):
    return 1 + sum(_nodes(c) for c in t)


def _gamma(t):
    return _nodes(t) * np.prod([_gamma(c) for c in t]) if t else 1


def _phi(t, mats, colours):
    """Stage vector of subtree t: Π over children of (A^{colour} φ(child)); colours consumed in
    depth-first order."""
    v = np.ones(mats["E"].shape[0])
    for c in t:
        col = next(colours)
        v = v * (mats[col] @ _phi(c, mats, colours))
    return v


def additive_residuals(T, p):
    """|b·φ(t) − 1/γ(t)| for every tree of order ≤ p and every E/I colouring of its edges."""
    mats = {"E": T.A, "I": T.AI}
    out = []
    for order in range(1, p + 1):
        for t in _TREES[order]:
            for cols in itertools.product("EI", repeat=_nodes(t) - 1):
                out.append(abs(T.b @ _phi(t, mats, iter(cols)) - 1.0 / _gamma(t)))
    return np.array(out)


def _stability(T, ze, zi):
    """R(z_E, z_I) of the pair on y' = λ_E y + λ_I y (z = h λ)."""
    s = len(T.b)
    M = np.eye(s) - ze * T.A - zi * T.AI
    return 1 + (ze + zi) * T.b @ np.linalg.solve(M, np.ones(s))


@pytest.mark.parametrize("T", PAIRS, ids=lambda T: T.name)
def test_imex_tableau_orders(T):
    """Both parts have the row sums c; the explicit part is strictly lower; the implicit part an
    ESDIRK (explicit first stage, one diagonal γ), stiffly accurate (last row b) and L-stable;
    every bicoloured order condition up to the method's order holds, and some of the next fails."""
    assert T.name in METHODS and T.imex and not T.adaptive and not RK4.imex
    assert np.allclose(T.A.sum(axis=1), T.c, atol=1e-15) and np.allclose(T.AI.sum(axis=1), T.c, atol=1e-15)
    assert np.all(np.triu(T.A) == 0) and np.all(np.triu(T.AI, 1) == 0)
    g = np.diag(T.AI)
    assert g[0] == 0 and np.allclose(g[1:], g[1])
    assert np.allclose(T.AI[-1], T.b, atol=1e-15)
    assert additive_residuals(T, T.order).max() < 1e-12
    if T.order < 4:
        assert additive_residuals(T, T.order + 1).max() > 1e-4
    assert abs(_stability(T, 0.0, -1e9)) < 1e-6                       # L-stable implicit part
    for x in np.logspace(-2, 8, 60):                                  # A-stable on the real axis
        assert abs(_stability(T, 0.0, -x)) <= 1 + 1e-12


@pytest.mark.parametrize("T", PAIRS, ids=lambda T: T.name)
def test_imex_damped_oscillator_order(T):
    """x'' + 2ζω x' + ω² x = 0 with the damping implicit, the spring explicit (the splitting of
    the kernel), against the analytic solution: global error of order T.order, and bounded at a
    damping rate 100× beyond RK4's real-axis limit."""
    def run(h, w, zeta, t_end):
        s = len(T.b)
        y = np.array([1.0, 0.0])
        for _ in range(int(round(t_end / h))):
            kE, kI = np.zeros((s, 2)), np.zeros((s, 2))
            for i in range(s):
                X = y + h * (T.A[i, :i] @ kE[:i] + T.AI[i, :i] @ kI[:i])
                v = X[1] / (1 + h * T.AI[i, i] * 2 * zeta * w)        # v = X_v − hγ 2ζω v
                Y = np.array([X[0], v])
                kE[i] = (Y[1], -w * w * Y[0])
                kI[i] = (0.0, -2 * zeta * w * Y[1])
            y = y + h * T.b @ (kE + kI)
        return y[0]

    w, zeta, t_end = 2 * np.pi * 5, 0.3, 0.5
    wd = w * np.sqrt(1 - zeta ** 2)
    exact = np.exp(-zeta * w * t_end) * (np.cos(wd * t_end) + zeta * w / wd * np.sin(wd * t_end))
    hs = np.array([1e-3, 5e-4, 2.5e-4, 1.25e-4])
    errs = np.array([abs(run(h, w, zeta, t_end) - exact) for h in hs])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders[1:] > T.order - 0.2) and np.all(orders < T.order + 0.5), (orders, errs)
    # overdamped, 2ζω h = 2 * 1000 * 31.4 * 1e-3 = 63 (RK4 diverges beyond 2.785)
    x = run(1e-3, w, 1000.0, 0.1)
    slow = np.exp(-w / 2000.0 * 0.1)                                  # the slow mode −ω/(2ζ)
    assert abs(x - slow) < 1e-3


def _smooth(params, c_damper):
    """Linear springs and dashpots only (no contact, no slack), dashpots set to c_damper N s/m."""
    m = compile_model(dataclasses.replace(params, ligaments=(), muscles=(), facets=()))
    A = m.arrays
    return m, A._replace(el_c=np.where(A.el_law == LAW_DAMPER, c_damper, A.el_c))


def _run(m, A, T, dt, t_end, V0):
    sim = Simulator(m, base="free")
    y = sim.initial_state()
    y[3 * m.n_segments:6 * m.n_segments] = V0
    n, s = int(round(t_end / dt)), len(T.b)
    S, U, Y = make_scratch(A, s), np.zeros((n, s, N_INPUTS)), np.zeros((1, m.n_state))
    if T.imex:
        done, bad = imex_steps(y, dt, n, U, sim.options, A, T.A, T.AI, T.b, S,
                               make_imex_scratch(A, s), 0, Y)
    else:
        done, bad = rk_steps(y, dt, n, U, sim.options, A, T.A, T.b, S, 0, Y)
    return y, bad


@pytest.mark.parametrize("T", PAIRS, ids=lambda T: T.name)
def test_imex_kernel_order(params, T):
    """The kernel (imex_steps) converges at the method's order on the smooth model with the
    `active` set's 1000 N s/m dashpots (base free, random initial velocities)."""
    m, A = _smooth(params, 1000.0)
    V0 = np.random.default_rng(5).normal(0, 0.1, 3 * m.n_segments)
    ref, _ = _run(m, A, RK4, 1e-6, 0.02, V0)
    errs = np.array([np.abs(_run(m, A, T, dt, 0.02, V0)[0] - ref).max()
                     for dt in (5e-5, 2.5e-5, 1.25e-5)])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders > T.order - 0.45), (orders, errs)


def test_imex_stiff_dashpots_stable(params):
    """Dashpots of 1e5 N s/m: RK4 at 1e-4 s runs away; ARK3 and ARK4 at 1e-4 s (h λ far beyond
    RK4's limit) stay bounded and agree with ARK4 at 1e-5 s (which agrees with RK4 at 2e-7 s to
    1e-6) to 3e-3 (ARK3) and 1e-4 (ARK4)."""
    m, A = _smooth(params, 1.0e5)
    V0 = np.random.default_rng(7).normal(0, 0.1, 3 * m.n_segments)
    _, bad = _run(m, A, RK4, 1e-4, 0.02, V0)
    assert bad >= 0
    fine, bad = _run(m, A, ARK4, 1e-5, 0.02, V0)
    assert bad == -1
    for T, tol in ((ARK3, 3e-3), (ARK4, 1e-4)):
        y, bad = _run(m, A, T, 1e-4, 0.02, V0)
        assert bad == -1 and np.all(np.isfinite(y))
        assert np.abs(y - fine).max() < tol


@pytest.mark.parametrize("T", PAIRS, ids=lambda T: T.name)
def test_imex_without_damping_is_its_explicit_tableau(params, T):
    """No dashpot damping and no contact damping: the implicit part is zero and imex_steps is
    bit-identical to rk_steps with the explicit tableau (A, b)."""
    m, A = _smooth(params, 0.0)
    V0 = np.random.default_rng(3).normal(0, 0.1, 3 * m.n_segments)
    y1, _ = _run(m, A, T, 1e-4, 0.01, V0)
    y2, _ = _run(m, A, Tableau(T.name + "-E", T.order, T.A, T.b, T.c), 1e-4, 0.01, V0)
    assert np.array_equal(y1, y2)


def test_implicit_part_is_the_models_damping():
    """The damping matrix D of the implicit part is the whole velocity dependence of the model's
    generalised forces: M ∂v̇/∂v = −D on the free rows (central differences of rhs; active set,
    nbdl-15g-1635 at 50 ms and at 104 ms, where the C1-C2 contacts and the reflex-driven muscles
    are loaded: dashpots, Hunt-Crossley contact damping, Hill force-velocity slopes)."""
    from headneck.mechanics.simulator import pad_inputs
    from headneck.scenarios import get_scenario
    sc = get_scenario("nbdl-15g-1635")
    m = compile_model(load_parameters("active"))
    A, n = m.arrays, m.n_segments
    kw = dict(impact_point=sc.impact_point, gravity=True, rigid_base=sc.rigid_base)
    sim = Simulator(m, method="ARK4", **kw)
    S, I, O = sim._scratch, sim._iscratch, sim.options
    r = simulate(m, sc.inputs, 0.105, dt=5e-5, record_dt=1e-3, **kw)
    mass = np.repeat(A.mass, 3)
    mass[2::3] = A.inertia
    f0 = 3 * O.rigid_base
    for i in (50, 104):
        y = np.ascontiguousarray(r.states[i])
        u = np.ascontiguousarray(pad_inputs(sc.inputs(np.array([r.time[i]])))[0])
        def jac(eps):
            J = np.zeros((3 * n, 3 * n))
            for j in range(3 * n):
                yp, ym, fp, fm = y.copy(), y.copy(), np.zeros_like(y), np.zeros_like(y)
                yp[3 * n + j] += eps
                ym[3 * n + j] -= eps
                rhs(yp, u, O, A, S, fp)
                rhs(ym, u, O, A, S, fm)
                J[:, j] = (fp - fm)[3 * n:6 * n] / (2 * eps)
            return -(mass[:, None] * J)[f0:]
        segment_trig(y, n, S.cs)
        damping_matrix(y, n, O.rigid_base, A, S.cs, I)
        D = np.tril(I.D) + np.tril(I.D, -1).T          # its lower triangle is formed
        assert np.abs(D).max() > 1e3
        tol = 1e-8 * np.abs(D).max()
        # a velocity within the differencing step of a switch of the laws (a loading-only rate
        # factor at zero strain rate, a contact opening) makes the central difference straddle
        # it; such a column is told by the two steps' disagreement and is left out (at most
        # the 6 velocity columns of the two segments one element joins)
        Ja, Jb = jac(1e-6), jac(2.5e-7)
        smooth = np.abs(Ja - Jb).max(axis=0) < tol
        assert smooth.sum() >= 3 * n - 6, f"{3 * n - smooth.sum()} columns straddle a switch"
        assert np.abs(Jb - D[f0:])[:, smooth].max() < tol
        # the step builds D in its first stage's evaluation: the same D, and the same rates as
        # rhs alone, to the bit (the walk that builds D does not touch the forces' arithmetic)
        f1, f2 = np.zeros_like(y), np.zeros_like(y)
        I.D[:] = np.nan
        rhs(y, u, O, A, S, f1, I, O.rigid_base)
        assert np.array_equal(np.tril(I.D), np.tril(D))
        rhs(y, u, O, A, S, f2)
        assert np.array_equal(f1, f2)


def test_imex_simulator_paths():
    """ARK4 through simulate and Simulator.step (held inputs, substeps) on the active set: the
    step loop equals simulate with held inputs, a state round trip continues bit-identically,
    and the run stays within 1e-3 rad of RK4 at 5e-5 s over the first 60 ms of nbdl-15g-1635."""
    from headneck.scenarios import get_scenario
    sc = get_scenario("nbdl-15g-1635")
    m = compile_model(load_parameters("active"))
    kw = dict(impact_point=sc.impact_point, gravity=True, rigid_base=sc.rigid_base)
    a = simulate(m, sc.inputs, 0.06, dt=2e-4, record_dt=2e-3, method="ARK4", **kw)
    b = simulate(m, sc.inputs, 0.06, dt=5e-5, record_dt=2e-3, **kw)
    i = a.names.index("head.theta")
    assert np.abs(a.values[:, i] - b.values[:, i]).max() < 1e-3
    u = np.zeros(N_INPUTS)
    u[0] = -50.0
    s1 = Simulator(m, dt=2e-4, method="ARK4", **kw)
    s2 = Simulator(m, dt=2e-4, method="ARK4", **kw)
    for _ in range(5):
        s1.step(1e-3, u)
    state = s1.get_state()
    for _ in range(5):
        s1.step(1e-3, u)
    s2.set_state(state)
    for _ in range(5):
        s2.step(1e-3, u)
    assert np.array_equal(s1.y, s2.y)
    held = simulate(m, lambda t: np.tile(u[:5], (np.size(t), 1)), 0.01, dt=2e-4, record_dt=1e-3,
                    method="ARK4", **kw)
    assert np.array_equal(held.states[-1], s1.y)
