"""The active neck's laws and drives (docs/model.md section 11): Hill muscle, activation
dynamics and reflex, toe-and-linear ligament, gravity equilibrium, the ISO/TS 18571 rating, and
the NBDL targets as regression tests."""
import dataclasses
import math

import numpy as np
import pytest

from headneck import Simulator, compile_model, load_parameters, simulate
from headneck.mechanics.elements import (element_forces, element_tension, hill_force_velocity, hill_tension,
                                         toe_linear_force, toe_rate_factor)
from headneck.mechanics.kinematics import segment_trig
from headneck.mechanics.laws import (C_HILL_AF, C_HILL_FLEN, C_TAU_ACT, C_TAU_DEACT, C_DELAY, C_ONSET_FILTER, C_ONSET_ACCEL,
                                     C_FEEDBACK_RATE, C_TOE_GAIN, C_TOE_REF, LAW_TOE)

G = 9.80665


@pytest.fixture(scope="module")
def active():
    return compile_model(load_parameters("active"))


def test_hill_isometric_force_at_optimal_length_is_sigma_max_pcsa(active):
    A = active.arrays
    ps = active.params
    e = int(np.flatnonzero(A.el_drive >= 0)[0])
    fmax = ps.laws["hill"]["sigma_max"].value * A.el_area[e]
    assert A.el_k[e] == 0.0 and A.el_area[e] > 0.0      # a muscle has an area, no stiffness
    T = hill_tension(A.el_L0[e], 0.0, A.el_L0[e], A.el_p[e, 0], A.el_p[e, 1], 0.0, 1.0, A.consts)
    assert T == pytest.approx(fmax, rel=1e-12) and fmax > 1.0


def test_hill_force_velocity_shape(active):
    c = active.arrays.consts
    af, flen = c[C_HILL_AF], c[C_HILL_FLEN]
    f = lambda v: hill_force_velocity(v, af, flen)
    assert f(0.0) == 1.0 and f(-1.0) == 0.0 and f(-1.5) == 0.0
    assert 0.0 < f(-0.5) < f(-0.1) < 1.0                       # concentric drop
    assert 1.0 < f(0.1) < f(1.0) < f(100.0) < flen             # eccentric rise to the plateau
    assert f(1e6) == pytest.approx(flen, rel=1e-5)
    h = 1e-7                                                   # C¹ at zero velocity
    assert (f(h) - 1.0) / h == pytest.approx((1.0 - f(-h)) / h, rel=1e-4)


def test_toe_linear_law_is_c1_and_hits_the_failure_point():
    k, x0 = 117e3, 0.75e-3
    F = lambda x: toe_linear_force(x, k, x0)
    assert F(-1e-3) == 0.0 and F(0.0) == 0.0
    h = 1e-9
    assert F(2 * x0 - h) == pytest.approx(F(2 * x0 + h), abs=1e-3)
    assert (F(2 * x0) - F(2 * x0 - h)) / h == pytest.approx((F(2 * x0 + h) - F(2 * x0)) / h, rel=1e-4)
    assert F(3.8e-3) == pytest.approx(k * (3.8e-3 - x0))      # Mattucci ALL failure: 357 N
    assert 300.0 < F(3.8e-3) < 400.0


def test_toe_rate_factor_stiffens_loading_only():
    g, ref = 0.125, 0.5
    assert toe_rate_factor(50.0, 0.0, ref) == 1.0                    # gain 0: the rate-free law
    assert toe_rate_factor(-50.0, g, ref) == 1.0 and toe_rate_factor(0.0, g, ref) == 1.0
    assert toe_rate_factor(200.0, g, ref) == pytest.approx(1.0 + g * math.log(401.0), rel=1e-12)
    assert 1.5 < toe_rate_factor(200.0, g, ref) < 2.0                # Mattucci 2012: 1.5-2x at 150-250 /s


@pytest.mark.parametrize("gain", [0.0, 0.125])
def test_rate_scaled_ligament_dissipates_over_a_cycle_and_only_then(gain):
    """A toe-and-linear element stretched and released sinusoidally (0 to 3 mm at 20 Hz): the net
    work of its tension over the cycle is zero for the rate-free law (to quadrature) and positive
    (energy taken from the motion) with the rate gain."""
    consts = np.zeros(32)
    consts[C_TOE_GAIN], consts[C_TOE_REF] = gain, 0.5
    L0, k, x0, f = 0.01, 117e3, 0.75e-3, 20.0
    t = np.linspace(0.0, 1.0 / f, 20001)
    x = 1.5e-3 * (1.0 - np.cos(2 * np.pi * f * t))
    xd = 1.5e-3 * 2 * np.pi * f * np.sin(2 * np.pi * f * t)
    F = np.array([element_tension(LAW_TOE, L0 + a, b, L0, 0.0, 0.0, 0.0, consts, k, x0, 0.0) for a, b in zip(x, xd)])
    work = np.trapezoid(F * xd, t) if hasattr(np, "trapezoid") else np.trapz(F * xd, t)
    peak_energy = k * ((3e-3 - x0) ** 2 - x0 ** 2) / 2 + 2 * k * x0 ** 2 / 3
    if gain == 0.0:
        assert abs(work) < 1e-6 * peak_energy
    else:
        assert 0.05 * peak_energy < work < peak_energy


def _level_moments(model, act, mid_levels=()):
    """Net muscle moment (N m, flexion +) about the C7-T1 and C0-C1 joint centres (landmarks
    c7_t1, occipital_condyle) of every segment above, at the unloaded posture, for drive
    activations ``act``; and for each (lower, upper) segment pair of ``mid_levels`` the same
    about the midpoint of their centres of mass (keyed "lower-upper")."""
    A, n = model.arrays, model.n_segments
    y = np.zeros(model.n_state)
    y[0:3 * n:3], y[1:3 * n:3] = A.p0[:, 0], A.p0[:, 1]
    y[6 * n:6 * n + len(act)] = act
    cs = np.zeros((n, 2))
    segment_trig(y, n, cs)
    Q, T, S = np.zeros(3 * n), np.zeros(len(A.el_law)), np.zeros(len(A.el_law))
    element_forces(y, n, A, cs, Q, T, S)
    names = list(model.segment_names)

    def about(P, lower):            # moment about P of the loads on every segment above `lower`
        return sum(Q[3 * i + 2] + (A.p0[i, 1] - P[1]) * Q[3 * i] - (A.p0[i, 0] - P[0]) * Q[3 * i + 1]
                   for i in range(names.index(lower) + 1, n))
    out = {}
    for lm, lower in (("c7_t1", "T1"), ("occipital_condyle", "C1")):
        p = next(m for m in model.params.landmarks if m.name == lm).point
        out[lm] = about(A.p0[names.index(p.segment)] + (p.x, p.z), lower)
    for lower, upper in mid_levels:
        out[f"{lower}-{upper}"] = about(0.5 * (A.p0[names.index(lower)] + A.p0[names.index(upper)]), lower)
    return out


def test_active_flexors_reach_the_upper_levels(active):
    """The hyoid muscles end on C3 (the vertebra at the hyoid's level), so the suprahyoid pull
    flexes C1-C2 and C2-C3 too: at full flexor activation more than 20 N m there (1-3 N m
    with their hyoid ends on C1, which left the co-contracted upper neck held in extension).
    At the occipital condyles the extensors stay the stronger (the suboccipital muscles and the
    semispinalis and splenius capitis); per-level strengths at C1-C3 are not published (with
    Mortensen et al.'s F0 the two are within 5 % of each other there)."""
    levels = (("C2", "C1"), ("C3", "C2"))
    flex = _level_moments(active, [1.0, 0.0], levels)
    ext = _level_moments(active, [0.0, 1.0], levels)
    for lo, up in levels:
        assert flex[f"{lo}-{up}"] > 20.0
    assert -ext["occipital_condyle"] > 1.2 * flex["occipital_condyle"]


def test_active_strength_flexion_at_the_condyles_and_published_ratio(active):
    """At full activation in the unloaded posture: the flexors flex C0-C1 (the hyoid muscles;
    without them the sternocleidomastoid's mastoid insertion made it an extension), and at C7-T1
    flexion 30 +/- 6 and extension 51 +/- 11 N m (maximal isometric neck moments of 9 men, Ann
    Biomed Eng 2014, doi 10.1007/s10439-014-1046-0), within two SD; extensors stronger than
    flexors (1.7x in Spine 1999 24:1343)."""
    flex = _level_moments(active, [1.0, 0.0])
    ext = _level_moments(active, [0.0, 1.0])
    assert flex["occipital_condyle"] > 10.0
    assert 30 - 12 < flex["c7_t1"] < 30 + 12 and 51 - 22 < -ext["c7_t1"] < 51 + 22
    assert -ext["c7_t1"] > 1.2 * flex["c7_t1"]


def test_nuchal_ligament_is_the_per_level_curve_in_series(active):
    """The nuchal ligament (interspinous per-level values) over n levels: k / n, elongations x n."""
    ps = active.params
    per_level = next(l for l in ps.ligaments if l.name == "SSL.C4_C5")
    order = list(active.segment_names)
    for lig in (l for l in ps.ligaments if l.name.startswith("NUCH.")):
        n = abs(order.index(lig.a.segment) - order.index(lig.b.segment))
        assert n > 1
        assert lig.stiffness.value == pytest.approx(per_level.stiffness.value / n)
        assert lig.failure.value == pytest.approx(per_level.failure.value * n)
        assert lig.toe.value == pytest.approx(per_level.toe.value * n)


def _run(model, u_of_t, T=0.2, activation="reflex"):
    def inputs(t):
        t = np.atleast_1d(t)
        return np.array([u_of_t(x) for x in t]).reshape(t.size, -1)
    return simulate(model, inputs, T, dt=model.dt, record_dt=model.dt, activation=activation)


def test_activation_reaches_63_percent_of_a_step_in_tau_act(active):
    tau = active.arrays.consts[C_TAU_ACT]
    a0 = active.arrays.act_base[0]
    r = _run(active, lambda t: [0, 0, 0, 0, 0, 1.0, 1.0], T=2 * tau, activation="external")
    a = np.interp(tau, r.time, r["activation.flexors"])
    assert a == pytest.approx(1 - (1 - a0) * math.exp(-1), abs=1e-6)


def _without_hold(model):
    """The model with its postural-hold gains 0: the drives at their base tone before the
    reflex whatever the head does (the reflex's own timing, exactly)."""
    A = model.arrays
    return dataclasses.replace(model, arrays=A._replace(act_hold=np.zeros_like(A.act_hold)))


def test_reflex_fires_after_the_delay_from_a_synthetic_onset(active):
    active = _without_hold(active)
    c = active.arrays.consts
    t0, g = 0.020, 5.0 * G
    onset = t0 + c[C_ONSET_FILTER] * math.log(g / (g - c[C_ONSET_ACCEL]))   # filtered |a| = 1 g
    r = _run(active, lambda t: [-g if t >= t0 else 0.0, 0, 0, 0, 0], T=onset + c[C_DELAY] + 0.03)
    a = r["activation.extensors"]
    base = active.arrays.act_base[1]
    fire = onset + c[C_DELAY]
    assert np.all(np.abs(a[r.time < fire - 2e-4] - base) < 1e-12)
    assert a[np.searchsorted(r.time, fire + 0.01)] > base + 0.2


def _with_delay(model, delay):
    """The model with its reflex delay (s) replaced."""
    c = model.arrays.consts.copy()
    c[C_DELAY] = delay
    return dataclasses.replace(model, arrays=model.arrays._replace(consts=c))


@pytest.mark.parametrize("dt, delay_steps", [(None, None), (2.5e-4, None), (None, 0.5)])
def test_onset_and_reflex_are_located_inside_a_step(active, dt, delay_steps):
    """The latch starts at the filter's crossing and the activation follows its exact solution
    from the reflex time (dynamics.switch_correction; stage-sampled, both are first order: the
    onset up to a step late, the activation off by h × its rate jump): at the set's step, at a
    coarser one, and with a delay of half a step (onset and reflex in one step), the onset at
    0.61 of a step."""
    from scipy.optimize import brentq
    dt = active.dt if dt is None else dt
    active = _without_hold(active)
    model = active if delay_steps is None else _with_delay(active, delay_steps * dt)
    c = model.arrays.consts
    J, tau = 5000.0, c[C_ONSET_FILTER]                          # a torso ramp, 5000 m/s³
    m = lambda x: J * (x - tau * (1.0 - math.exp(-x / tau)))    # its filter, x after the start
    lag = brentq(lambda x: m(x) - c[C_ONSET_ACCEL], 1e-9, 1.0, xtol=1e-15)
    t0 = 0.020 + 0.61 * dt - lag % dt
    onset = t0 + lag
    fire = onset + c[C_DELAY]

    def inputs(t):
        t = np.atleast_1d(t)
        return np.array([[-J * max(x - t0, 0.0), 0, 0, 0, 0] for x in t])
    r = simulate(model, inputs, fire + 0.03, dt=dt, record_dt=dt)
    after = r.time > onset + dt
    assert np.max(np.abs(r.states[after, -1] - (r.time[after] - onset))) < 0.01 * dt
    lvl, base = model.arrays.act_level[1], model.arrays.act_base[1]
    rate = lvl / c[C_TAU_ACT] + (1.0 - lvl) / c[C_TAU_DEACT]      # a' = (u − a) rate
    exact = np.where(r.time <= fire, base, lvl + (base - lvl) * np.exp(-rate * (r.time - fire)))
    assert np.max(np.abs(r["activation.extensors"] - exact)) < 2e-5 * (dt / 1e-4) ** 2


@pytest.mark.parametrize("above", [1e-3, -1e-3])
def test_onset_that_peaks_inside_a_step_still_fires(active, above):
    """A torso acceleration that stops 0.6 of a step in, sized so that its filter peaks
    ``above`` (relative) over the onset threshold inside that step: the latch fires if and only
    if the peak is above (a latch that a stage fired is kept when m ends the step below)."""
    c = active.arrays.consts
    tau, thr, h = c[C_ONSET_FILTER], c[C_ONSET_ACCEL], active.dt
    t_stop = 0.0100 + 0.6 * h
    a = thr / (1.0 - math.exp(-t_stop / tau)) * (1.0 + above)   # the exact filter peaks here
    r = _run(active, lambda t: [-(a if t < t_stop else 0.0), 0, 0, 0, 0], T=0.05)
    assert (r.states[-1, -1] > 0.0) == (above > 0)
    assert (r["activation.extensors"][-1] > 0.1) == (above > 0)


def test_reflex_never_fires_on_a_quiet_input(active):
    """±0.5 g of noise: the onset latch stays 0, and the drives stay at the base tone (without
    the hold exactly; with it, at the hold's target of the head's small angle, far below the
    reflex levels)."""
    rng = np.random.default_rng(7)
    noise = rng.uniform(-0.5 * G, 0.5 * G, 4001)
    quiet = lambda t: [noise[int(t * 2e4) % 4001], noise[int(t * 3e4) % 4001], 0, 0, 0]
    r = _run(_without_hold(active), quiet, T=0.2)
    assert np.all(np.abs(r["activation.flexors"] - active.arrays.act_base[0]) < 1e-12)
    r = _run(active, quiet, T=0.2)
    assert np.all(r.states[:, -1] == 0.0)
    n, A = active.n_segments, active.arrays
    assert A.consts[C_FEEDBACK_RATE] == 0.0
    err = np.max(np.abs(r.states[:, 3 * (n - 1) + 2] - r.states[:, 2]))   # rad, head - torso
    th = r.states[:, 3 * (n - 1) + 2] - r.states[:, 2]
    for j, d in enumerate(active.drive_names):       # a first-order lag of u within its range
        a = r[f"activation.{d}"]
        assert np.all(np.abs(a - A.act_base[j]) <= abs(A.act_hold[j]) * err + 1e-9)
        assert np.all(a < 0.5 * A.act_level[j])
    # the hold acts: without gravity the extensors' larger tone extends the head, so the
    # extensors relax below their base and the flexors tense above theirs
    assert th[-1] < -math.radians(0.5)
    assert r["activation.extensors"][-1] < A.act_base[1] - 0.5 * abs(A.act_hold[1] * th[-1])
    assert r["activation.flexors"][-1] > A.act_base[0] + 0.5 * abs(A.act_hold[0] * th[-1])


def test_postural_hold_sets_the_tone_before_the_reflex(active):
    """Before the reflex u_j = clip(base_j + k_j (θ + T θ̇), 0, 1) (the extensors' k > 0: a
    flexed head raises their tone, the flexors' lowers): a step of the head's angle relative to
    the torso, held, drives each activation to that target with a' = (u − a) r(u)."""
    A = active.arrays
    assert A.act_hold[1] > 0.0 > A.act_hold[0]
    sim = Simulator(active)
    n = active.n_segments
    y = sim.y.copy()
    theta = math.radians(2.0)                        # the head flexed 2°, at rest
    y[3 * (n - 1) + 2] += theta
    for j in range(len(active.drive_names)):
        u = min(1.0, max(0.0, A.act_base[j] + A.act_hold[j] * theta))
        ydot = np.zeros(active.n_state)
        from headneck.mechanics.dynamics import activation_rates
        activation_rates(y, np.zeros(7), n, sim.options, A, ydot)
        a = y[6 * n + j]
        c = A.consts
        assert ydot[6 * n + j] == pytest.approx((u - a) * (u / c[C_TAU_ACT] + (1 - u) / c[C_TAU_DEACT]),
                                                rel=1e-12)
        assert (u > a) == (j == 1)


def test_resting_activations_are_the_hold_targets(active):
    """dynamics.resting_activations (the settle's activations): a_j = clip(base_j + k_j θ, 0, 1)
    at the posture of y, θ the head's flexion relative to segment 0, for either sign of θ."""
    from headneck.mechanics.dynamics import resting_activations
    A, n = active.arrays, active.n_segments
    for theta in (math.radians(3.0), -math.radians(3.0), 0.5):
        y = np.zeros(active.n_state)
        y[2], y[3 * (n - 1) + 2] = 0.1, 0.1 + theta
        resting_activations(y, n, A)
        want = np.clip(A.act_base + A.act_hold * theta, 0.0, 1.0)
        assert np.allclose(y[6 * n:6 * n + len(A.act_base)], want, rtol=0, atol=1e-15)
        assert np.all(y[6 * n + len(A.act_base):] == 0.0)          # the onset states untouched


def test_reflex_switch_inside_a_step_takes_the_hold_target_before_it(active):
    """switch_correction with the head flexed: the activation across a reflex inside the step
    is the exact solution of a' = (u − a) r(u) with u the hold's target up to the delay and
    the reflex level after it (a still head, so exact)."""
    from headneck.mechanics.dynamics import switch_correction
    A, n = active.arrays, active.n_segments
    c = A.consts
    nd = len(active.drive_names)
    h, theta = 1e-4, math.radians(4.0)
    y0 = np.zeros(active.n_state)
    y0[3 * (n - 1) + 2] = theta
    y0[6 * n:6 * n + nd] = A.act_base                   # not yet at the hold's target
    y0[6 * n + nd], y0[6 * n + nd + 1] = 2 * c[C_ONSET_ACCEL], c[C_DELAY] - 0.3 * h
    y = y0.copy()
    y[6 * n + nd], y[6 * n + nd + 1] = 2 * c[C_ONSET_ACCEL], c[C_DELAY] + 0.7 * h
    O = Simulator(active).options
    assert switch_correction(y0, y, h, n, O, A)
    rate = lambda u: u / c[C_TAU_ACT] + (1 - u) / c[C_TAU_DEACT]
    for j in range(nd):
        ub = min(1.0, max(0.0, A.act_base[j] + A.act_hold[j] * theta))
        a = ub + (A.act_base[j] - ub) * math.exp(-rate(ub) * 0.3 * h)
        ut = A.act_level[j]
        a = ut + (a - ut) * math.exp(-rate(ut) * 0.7 * h)
        assert y[6 * n + j] == pytest.approx(a, rel=1e-13)
        assert ub != A.act_base[j]                                    # the hold is in it


@pytest.mark.slow
@pytest.mark.parametrize("base", [0.0, 0.05])
def test_postural_hold_settles_the_head_near_the_posture_at_any_resting_tone(base):
    """The extensors' base tone at either end of the resting 0-0.05: with the hold the head
    settles under gravity within 2° of the file's posture, without it more than 10° away (the
    soft neutral zone's knife edge); the settled activations are the hold's targets there."""
    from headneck.mechanics.params import Value
    ps = load_parameters("active")
    act = dict(ps.activation)
    act["drives"] = {**act["drives"], "extensors": {**act["drives"]["extensors"], "base": Value(base, "test")}}
    m = compile_model(dataclasses.replace(ps, activation=act))
    n = m.n_segments
    held = Simulator(m, gravity=True, rigid_base="T1")
    free = Simulator(_without_hold(m), gravity=True, rigid_base="T1")
    rel = lambda y: math.degrees(y[3 * (n - 1) + 2] - y[3 * 2 + 2])       # head - T1
    assert abs(rel(held.y)) < 2.0
    assert abs(rel(free.y)) > 10.0
    A = m.arrays
    err = held.y[3 * (n - 1) + 2] - held.y[2]
    for j in range(len(m.drive_names)):
        assert held.y[6 * n + j] == pytest.approx(min(1.0, max(0.0, A.act_base[j] + A.act_hold[j] * err)), abs=1e-12)
    y0 = held.y.copy()
    held.step(0.05, np.zeros(7))
    assert np.max(np.abs(held.y[:3 * n] - y0[:3 * n])) < 1e-5        # no motion before a pulse


@pytest.mark.slow
def test_gravity_start_is_in_equilibrium(active):
    """NBDL boundary conditions (T1 rigid base, gravity): no motion before the pulse."""
    sim = Simulator(active, gravity=True, rigid_base="T1")
    y0 = sim.y.copy()
    sim.step(0.05, np.zeros(7))
    n = active.n_segments
    assert np.max(np.abs(sim.y[:3 * n] - y0[:3 * n])) < 1e-5      # m, rad over 50 ms
    head = 3 * (n - 1) + 2
    assert abs(y0[head]) < math.radians(2)    # settled at the posture (the postural hold)


@pytest.mark.slow
def test_gravity_start_with_external_activation_is_the_reflex_rest(active):
    """activation="external" with gravity: the start is the reflex mode's rest, the activations
    at the postural hold's targets (the settling used to drop the tone and found no
    equilibrium); with the excitations held at those activations, nothing moves."""
    sim = Simulator(active, gravity=True, rigid_base="T1", activation="external")
    ref = Simulator(active, gravity=True, rigid_base="T1")
    n = active.n_segments
    assert np.allclose(sim.y[:6 * n], ref.y[:6 * n], atol=1e-9)
    y0 = sim.y.copy()
    u = np.zeros(7)
    u[5:7] = sim.y[6 * n:6 * n + 2]
    assert np.allclose(u[5:7], active.arrays.act_base[:2], atol=2e-3)
    sim.step(0.05, u)
    assert np.max(np.abs(sim.y[:3 * n] - y0[:3 * n])) < 1e-5


@pytest.mark.slow
def test_gravity_start_where_the_relaxation_does_not_converge_is_a_static_solve():
    """Base tone 0.02 on both drives: the dynamic relaxation does not settle within its 5 s;
    the static solve (Q = 0 at rest) finds the equilibrium, and from it nothing moves."""
    import dataclasses
    from headneck.mechanics.params import Value
    ps = load_parameters("active")
    act = dict(ps.activation)
    act["drives"] = {k: {**v, "base": Value(0.02, "test"), "hold": Value(0.0, "test")}
                     for k, v in act["drives"].items()}
    m = compile_model(dataclasses.replace(ps, activation=act))
    sim = Simulator(m, gravity=True, rigid_base="T1")
    n = m.n_segments
    y0 = sim.y.copy()
    sim.step(0.05, np.zeros(7))
    assert np.max(np.abs(sim.y[:3 * n] - y0[:3 * n])) < 1e-6


@pytest.mark.slow
def test_iso18571_worked_cases():
    """Known values (TU Graz implementation, 1 kHz, T = 60 sin²(πt/0.3)): a 0.9 scale and a
    6-sample delay; identical curves rate 1."""
    from headneck.validation.metrics import iso18571
    t = np.arange(0.0, 0.3, 1e-3)
    ref = 60 * np.sin(np.pi * t / 0.3) ** 2
    w = (0.0, 0.299)
    same = iso18571(t, ref, t, ref, w, rate=1000.0)
    assert same.overall == pytest.approx(1.0)
    r = iso18571(t, 0.9 * ref, t, ref, w, rate=1000.0)
    assert (r.corridor, r.phase, r.magnitude, r.slope, r.overall) == pytest.approx(
        (0.9324, 1.0, 0.9516, 0.9500, 0.9533), abs=6e-5)
    d = iso18571(t, np.r_[np.zeros(6), ref[:-6]], t, ref, w, rate=1000.0)
    assert d.phase == pytest.approx(0.9, abs=1e-4) and d.grade == "excellent"


def test_a_muscles_share_scales_its_active_force_only(active):
    """el_p[:, P_HILL_SHARE] multiplies a Hill muscle's activation: with every share at 0.4 and
    the drives at 1, each muscle's tension above its passive (activation 0) tension is 0.4 of
    the full-share one (at rest: no damping term, which the no-push clip would cut); the passive
    tension is unchanged. Shares default to 1."""
    from headneck.mechanics.laws import P_HILL_SHARE
    A, n = active.arrays, active.n_segments
    mus = A.el_drive >= 0
    assert np.all(A.el_p[mus, P_HILL_SHARE] == 1.0)
    y = np.zeros(active.n_state)
    y[0:3 * n:3], y[1:3 * n:3] = A.p0[:, 0], A.p0[:, 1]
    cs = np.zeros((n, 2))
    segment_trig(y, n, cs)

    def tensions(p, act):
        y[6 * n:6 * n + len(A.act_base)] = act
        Q, T, S = np.zeros(3 * n), np.zeros(len(A.el_law)), np.zeros(len(A.el_law))
        element_forces(y, n, A._replace(el_p=p), cs, Q, T, S)
        return T[mus]
    half = A.el_p.copy()
    half[mus, P_HILL_SHARE] = 0.4
    passive, full, part = tensions(A.el_p, 0.0), tensions(A.el_p, 1.0), tensions(half, 1.0)
    assert np.any(full - passive > 1.0)
    np.testing.assert_allclose(tensions(half, 0.0), passive, rtol=0, atol=1e-12)
    np.testing.assert_allclose(part - passive, 0.4 * (full - passive), rtol=1e-9, atol=1e-9)


def test_a_muscles_fibre_fraction_puts_a_rigid_tendon_in_series(active):
    """A Hill muscle with ``fibre`` r: optimal fibre length r L0 behind a rigid tendon of
    (1 − r) L0 (Zajac 1989). At rest it gives F_max at full activation; lengthened by ΔL its
    passive tension is the whole-fibre muscle's at ΔL / r, and at a rate L̇ its active tension
    the whole-fibre muscle's at L̇ / r (the fibre takes all of the length change)."""
    from headneck.mechanics.laws import P_HILL_LOPT
    ps = load_parameters("active")
    i = next(k for k, m in enumerate(ps.muscles) if m.law == "hill")
    mus = list(ps.muscles)
    mus[i] = dataclasses.replace(mus[i], fibre=dataclasses.replace(mus[i].area, value=0.4))
    short = compile_model(dataclasses.replace(ps, muscles=tuple(mus)))
    A, B = active.arrays, short.arrays
    e = next(k for k in range(len(A.el_law)) if A.el_drive[k] >= 0 and A.el_L0[k] == B.el_L0[k]
             and B.el_p[k, P_HILL_LOPT] != A.el_p[k, P_HILL_LOPT])
    L0, fmax = A.el_L0[e], A.el_p[e, 0]
    assert B.el_p[e, P_HILL_LOPT] == pytest.approx(0.4 * L0, rel=1e-15)

    def T(arr, L, Ld, act):
        return hill_tension(L, Ld, L0, arr.el_p[e, 0], arr.el_p[e, P_HILL_LOPT], 0.0, act, arr.consts)
    assert T(B, L0, 0.0, 1.0) == pytest.approx(fmax, rel=1e-12)
    dL = 0.05 * L0
    assert T(B, L0 + dL, 0.0, 0.0) == pytest.approx(T(A, L0 + dL / 0.4, 0.0, 0.0), rel=1e-12)
    assert T(B, L0 + dL, 0.0, 0.0) > 3 * T(A, L0 + dL, 0.0, 0.0) > 0.0
    for Ld in (-0.2, -0.05, 0.05, 0.2):          # m/s, shortening and lengthening
        assert T(B, L0, Ld, 1.0) == pytest.approx(T(A, L0, Ld / 0.4, 1.0), rel=1e-12)
    # the damping the implicit step takes (tension_rate_slope) is ∂T/∂L̇ of the fibre's law,
    # away from the rest length too (where f_L' ≠ 0 and the old L / L_opt would differ)
    from headneck.mechanics.elements import tension_rate_slope
    for x, Ld in ((0.03, 0.02), (-0.04, -0.05), (0.08, 0.1)):
        L, dv = L0 * (1 + x), 1e-6
        fd = (T(B, L, Ld + dv, 1.0) - T(B, L, Ld - dv, 1.0)) / (2 * dv)
        slope = tension_rate_slope(B.el_law[e], L, Ld, L0, B.el_k[e], B.el_area[e], 0.0, B.consts,
                                   B.el_p[e, 0], B.el_p[e, P_HILL_LOPT], 1.0)
        assert slope == pytest.approx(fd, rel=1e-6) and slope > 0.0
    # its stored passive energy (energy.spring_parts) is the integral of that passive tension
    from headneck.mechanics.energy import spring_parts
    L = B.el_L0.copy()
    h = 1e-6
    for x in (0.02, 0.05, 0.1):
        Lp, Lm = L.copy(), L.copy()
        Lp[e], Lm[e] = L0 * (1 + x) + h, L0 * (1 + x) - h
        dE = (spring_parts(short, Lp)[0][e] - spring_parts(short, Lm)[0][e]) / (2 * h)
        assert dE == pytest.approx(T(B, L0 * (1 + x), 0.0, 0.0), rel=1e-5)


def test_a_bimodular_spring_is_stiff_compressed_and_soft_stretched():
    """A spring with ``tension`` k_t (the disc's axial springs in tension): F = k x compressed,
    k_t x stretched (x = L − L0), continuous at rest; its stored energy is the integral of that
    force on both sides; without ``tension`` it is the paper's linear spring, k both ways."""
    from headneck.mechanics.energy import spring_parts
    from headneck.mechanics.laws import LAW_SPRING, P_SPRING_KT
    ps = load_parameters("reber1979")
    i = next(k for k, s in enumerate(ps.springs) if s.structure == "disk")
    sp = list(ps.springs)
    kc = sp[i].stiffness.value
    sp[i] = dataclasses.replace(sp[i], tension=dataclasses.replace(sp[i].stiffness, value=0.2 * kc))
    model, plain = compile_model(dataclasses.replace(ps, springs=tuple(sp))), compile_model(ps)
    A = model.arrays
    e = next(k for k in range(len(A.el_law)) if A.el_law[k] == LAW_SPRING and A.el_p[k, P_SPRING_KT] != A.el_k[k])
    assert A.el_k[e] == kc and A.el_p[e, P_SPRING_KT] == pytest.approx(0.2 * kc, rel=1e-15)
    assert np.array_equal(plain.arrays.el_p[plain.arrays.el_law == LAW_SPRING, P_SPRING_KT],
                          plain.arrays.el_k[plain.arrays.el_law == LAW_SPRING])
    L0 = A.el_L0[e]

    def T(x):
        return element_tension(LAW_SPRING, L0 + x, 0.3, L0, A.el_k[e], 0.0, 0.0, A.consts,
                               A.el_p[e, 0], A.el_p[e, 1], 0.0)
    for x in (1e-4, 5e-4):
        assert T(-x) == pytest.approx(-kc * x, rel=1e-14)
        assert T(x) == pytest.approx(0.2 * kc * x, rel=1e-14)
    assert T(0.0) == 0.0 and abs(T(1e-12)) < 1e-3 and abs(T(-1e-12)) < 1e-3
    L, h = A.el_L0.copy(), 1e-7
    for x in (-4e-4, -1e-4, 1e-4, 4e-4):
        Lp, Lm = L.copy(), L.copy()
        Lp[e], Lm[e] = L0 + x + h, L0 + x - h
        dE = (spring_parts(model, Lp)[0][e] - spring_parts(model, Lm)[0][e]) / (2 * h)
        assert dE == pytest.approx(T(x), rel=1e-6)
