"""Embedded Runge-Kutta pairs (BS3, DOPRI5): tableaux, order, the embedded error estimate, and
error-controlled stepping through simulate and Simulator.step."""
import dataclasses

import numpy as np
import pytest

from headneck import Simulator, compile_model, simulate
from headneck.mechanics.dynamics import N_INPUTS
from headneck.mechanics.integrators import BS3, DOPRI5, METHODS, RK4, rk_step, rk_steps
from headneck.mechanics.reference import solve_reference
from headneck.scenarios import get_scenario

PAIRS = (BS3, DOPRI5)


def _smooth_model(params):
    """Linear springs and dashpots only: a smooth right-hand side (no contact, no slack)."""
    return compile_model(dataclasses.replace(params, ligaments=(), muscles=(), facets=()))


def _order_conditions(A, b, c, p):
    """Residuals of the order conditions of weights b up to order p (p <= 5, trees of the
    usual list: Butcher 2008, Table 301(I))."""
    r = [b.sum() - 1]
    if p >= 2:
        r += [b @ c - 1 / 2]
    if p >= 3:
        r += [b @ c ** 2 - 1 / 3, b @ A @ c - 1 / 6]
    if p >= 4:
        r += [b @ c ** 3 - 1 / 4, b @ (c * (A @ c)) - 1 / 8, b @ A @ c ** 2 - 1 / 12,
              b @ A @ A @ c - 1 / 24]
    if p >= 5:
        r += [b @ c ** 4 - 1 / 5, b @ (c ** 2 * (A @ c)) - 1 / 10, b @ ((A @ c) ** 2) - 1 / 20,
              b @ (c * (A @ c ** 2)) - 1 / 15, b @ A @ c ** 3 - 1 / 20,
              b @ (c * (A @ A @ c)) - 1 / 30, b @ A @ (c * (A @ c)) - 1 / 40,
              b @ A @ A @ c ** 2 - 1 / 60, b @ A @ A @ A @ c - 1 / 120]
    return np.abs(np.array(r))


@pytest.mark.parametrize("T", PAIRS, ids=lambda T: T.name)
def test_pair_tableau_orders(T):
    """Row sums are c, b has order T.order, b̂ = b − e order T.order_embedded (and not one
    more), and first-same-as-last pairs have A[-1] = b."""
    assert T.name in METHODS and T.adaptive and not RK4.adaptive
    assert np.allclose(T.A.sum(axis=1), T.c)
    assert _order_conditions(T.A, T.b, T.c, T.order).max() < 1e-12
    bhat = T.b - T.e
    assert _order_conditions(T.A, bhat, T.c, T.order_embedded).max() < 1e-12
    assert _order_conditions(T.A, bhat, T.c, T.order_embedded + 1).max() > 1e-4
    if T.fsal:
        assert np.allclose(T.A[-1], T.b) and T.c[-1] == 1.0


@pytest.mark.parametrize("T", PAIRS, ids=lambda T: T.name)
def test_pair_fixed_step_order(params, T):
    """The propagated solution (weights b) converges at the method's order on the smooth model."""
    m = _smooth_model(params)
    rng = np.random.default_rng(5)
    V0 = rng.normal(0, 0.1, 3 * m.n_segments)
    sim = Simulator(m, base="free")
    s = len(T.b)
    from headneck.mechanics.dynamics import make_scratch
    S = make_scratch(m.arrays, s)

    def run(dt, T_end=0.02):
        y = sim.initial_state()
        y[3 * m.n_segments:6 * m.n_segments] = V0
        n = int(round(T_end / dt))
        rk_steps(y, dt, n, np.zeros((n, s, N_INPUTS)), sim.options, m.arrays, T.A, T.b, S, 0,
                 np.zeros((1, m.n_state)))
        return y

    ref = run(2e-6)
    steps = (1.6e-4, 8e-5, 4e-5) if T.order >= 5 else (8e-5, 4e-5, 2e-5)
    errs = np.array([np.abs(run(dt) - ref).max() for dt in steps])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders > T.order - 0.35) and np.all(orders < T.order + 0.6), (orders, errs)


@pytest.mark.parametrize("T", PAIRS, ids=lambda T: T.name)
def test_embedded_estimate_scales_as_local_error(params, T):
    """The estimate h Σ e_i k_i of one step from a moving state scales as h^(q+1) (q the
    embedded order) and is within a factor of a few of the true local error of b̂."""
    m = _smooth_model(params)
    rng = np.random.default_rng(11)
    sim = Simulator(m, base="free")
    y0 = sim.initial_state()
    y0[3 * m.n_segments:6 * m.n_segments] = rng.normal(0, 0.3, 3 * m.n_segments)
    from headneck.mechanics.dynamics import make_scratch
    S = make_scratch(m.arrays, len(T.b))
    U = np.zeros((len(T.b), N_INPUTS))

    def estimate(h):
        y = y0.copy()
        rk_step(y, h, U, sim.options, m.arrays, T.A, T.b, S)
        return np.abs(h * (T.e @ S.k)).max()

    e1, e2 = estimate(2e-4), estimate(1e-4)
    assert 2 ** (T.order_embedded + 1) * 0.7 < e1 / e2 < 2 ** (T.order_embedded + 1) * 1.4, e1 / e2
    # true local error of the embedded solution against 1000 fine RK4 steps
    h = 1e-4
    y = y0.copy()
    rk_step(y, h, U, sim.options, m.arrays, T.A, T.b - T.e, S)
    yf = y0.copy()
    S4 = make_scratch(m.arrays, 4)
    rk_steps(yf, h / 1000, 1000, np.zeros((1000, 4, N_INPUTS)), sim.options, m.arrays, RK4.A, RK4.b,
             S4, 0, np.zeros((1, m.n_state)))
    true = np.abs(y - yf).max()
    assert 0.3 < e2 / true < 3.0, (e2, true)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["BS3", "DOPRI5"])
def test_adaptive_error_follows_tolerance(damped_model, name):
    """Against the adaptive reference on Run 3 (0.06 s): the error falls as the tolerance does,
    the step is controlled (rejections happen and are counted), and every record lands on the
    record grid."""
    model = damped_model
    sc = get_scenario("ewing-thomas-1972")
    T_end = 0.06
    r_ref = simulate(model, sc.inputs, T_end, record_dt=2e-3)
    Y = solve_reference(model, sc.inputs, T_end, r_ref.time, rtol=1e-10, atol=1e-12)
    n = model.n_segments
    errs = []
    for rtol in (1e-3, 1e-7):
        r = simulate(model, sc.inputs, T_end, record_dt=2e-3, method=name, rtol=rtol, atol=rtol * 1e-2)
        assert np.allclose(r.time, r_ref.time)
        assert r.stats["accepted"] > 0 and r.stats["method"] == name
        errs.append(np.abs(r.states[:, :3 * n] - Y[:, :3 * n]).max())
    assert errs[1] < errs[0] / 5, errs
    assert errs[1] < 1e-5, errs


def test_adaptive_step_is_a_function_of_the_state(model):
    """Simulator.step with an embedded pair: every call starts from the trial step dt, so a
    state round trip reproduces the continuation bit for bit; and it agrees with RK4."""
    sc = get_scenario("ewing-thomas-1972")
    a = Simulator(model, method="DOPRI5", rtol=1e-7, atol=1e-9)
    k = Simulator(model)
    for j in range(10):
        u = sc.inputs(np.array([j * 1e-3]))[0]
        a.step(1e-3, u)
        k.step(1e-3, u)
    saved = a.get_state()
    u = sc.inputs(np.array([0.01]))[0]
    a.step(1e-3, u)
    y1 = a.y.copy()
    b = Simulator(model, method="DOPRI5", rtol=1e-7, atol=1e-9)
    b.set_state(saved)
    b.step(1e-3, u)
    assert np.array_equal(b.y, y1)
    k.step(1e-3, u)
    n = model.n_segments
    assert np.abs(k.y[:3 * n] - y1[:3 * n]).max() < 1e-6
