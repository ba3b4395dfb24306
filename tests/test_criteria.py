"""Tests of headneck.analysis.criteria against cases computed by hand or in closed form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from headneck.analysis import criteria
from headneck.analysis.criteria import (
    G0,
    H3_05F,
    H3_50M,
    head_criteria,
    hic,
    hic15,
    hic36,
    my_at_oc,
    neck_criteria,
    neck_peaks,
    nic,
    nic_series,
    nij,
    nij_series,
    nkm,
    whiplash_criteria,
)


def _time(duration: float, dt: float) -> np.ndarray:
    n = int(round(duration / dt)) + 1
    return np.arange(n) * dt


# ----------------------------------------------------------------------------- HIC


def _half_sine(a_peak_g: float, width: float, dt: float, pad: float = 0.01):
    """a(t) = A·sin(π(t − pad)/T) on [pad, pad + T], 0 elsewhere; returns t, a (m/s²)."""
    t = _time(width + 2 * pad, dt)
    tau = t - pad
    a = np.where((tau >= 0) & (tau <= width), a_peak_g * G0 * np.sin(np.pi * tau / width), 0.0)
    return t, np.maximum(a, 0.0)


def _hic_half_sine_closed_form(a_peak_g: float, width: float, window: float):
    """Exact optimum of the closed form for a half-sine.

    For a window of length Δ ≤ T centred on the peak (the optimum for a symmetric unimodal
    pulse), ∫a dt = (2AT/π)·sin(πΔ/(2T)), so HIC(Δ) = Δ·[(2AT/(πΔ))·sin(πΔ/(2T))]^2.5.
    Maximised numerically over 0 < Δ ≤ min(window, T).
    """

    def hic_of(delta: float) -> float:
        mean = 2 * a_peak_g * width / (np.pi * delta) * np.sin(np.pi * delta / (2 * width))
        return delta * mean**2.5

    upper = min(window, width)
    res = minimize_scalar(lambda d: -hic_of(d), bounds=(1e-6 * width, upper), method="bounded",
                          options={"xatol": 1e-12})
    return hic_of(res.x), res.x


@pytest.mark.parametrize("window", [0.015, 0.036])
def test_hic_half_sine_matches_closed_form(window):
    a_peak, width, dt, pad = 80.0, 0.030, 1e-5, 0.01
    t, a = _half_sine(a_peak, width, dt, pad)
    expected, delta = _hic_half_sine_closed_form(a_peak, width, window)
    value, t1, t2 = hic(t, a, window)
    assert value == pytest.approx(expected, rel=1e-5)
    # the optimal window is symmetric about the peak at pad + T/2 and of length delta
    assert t2 - t1 == pytest.approx(delta, abs=1.5 * dt)
    assert 0.5 * (t1 + t2) == pytest.approx(pad + width / 2, abs=1.5 * dt)
    assert t2 - t1 <= window + 1e-12


def test_hic_half_sine_optimum_window_obeys_stationarity():
    # Unconstrained optimum (window ≥ 0.672 T): with x = πΔ/(2T), d/dx[sin^2.5 x / x^1.5] = 0
    # gives tan x = (5/3) x.  HIC36 of a 30 ms half-sine is unconstrained.
    width = 0.030
    x = brentq(lambda x: math.tan(x) - 5.0 * x / 3.0, 0.5, 1.5)
    _, delta = _hic_half_sine_closed_form(80.0, width, 0.036)
    assert delta == pytest.approx(2 * width * x / math.pi, rel=1e-6)
    assert delta < 0.036
    # and HIC15 of the same pulse is constrained to the full 15 ms
    _, delta15 = _hic_half_sine_closed_form(80.0, width, 0.015)
    assert delta15 == pytest.approx(0.015, abs=1e-9)


def test_hic_rectangular_pulse_shorter_than_window():
    # a = A on a plateau of duration D < window, 0 elsewhere: HIC = D·A^2.5 exactly
    dt, a_g, d = 1e-5, 50.0, 0.010
    t = _time(0.05, dt)
    i0 = 1000
    i1 = i0 + int(round(d / dt))
    a = np.zeros_like(t)
    a[i0 : i1 + 1] = a_g * G0
    value, t1, t2 = hic15(t, a)
    assert value == pytest.approx(d * a_g**2.5, rel=1e-9)
    assert (t1, t2) == (pytest.approx(t[i0]), pytest.approx(t[i1]))
    value36, _, _ = hic36(t, a)
    assert value36 == pytest.approx(d * a_g**2.5, rel=1e-9)


def test_hic_rectangular_pulse_longer_than_window():
    # plateau longer than the window: any window inside it gives window·A^2.5
    dt, a_g = 1e-5, 40.0
    t = _time(0.06, dt)
    a = np.where((t >= 0.005) & (t <= 0.045), a_g * G0, 0.0)
    assert hic15(t, a)[0] == pytest.approx(0.015 * a_g**2.5, rel=1e-9)
    assert hic36(t, a)[0] == pytest.approx(0.036 * a_g**2.5, rel=1e-9)


def test_hic_exact_against_brute_force():
    rng = np.random.default_rng(1)
    dt = 1e-3
    t = _time(0.06, dt)
    a = np.abs(rng.normal(30.0, 20.0, t.size)) * G0
    window = 0.015
    best = 0.0
    for i in range(t.size):
        for j in range(i + 1, t.size):
            if t[j] - t[i] > window + 1e-12:
                break
            seg, ts = a[i : j + 1] / G0, t[i : j + 1]
            integral = float(np.sum(0.5 * (seg[1:] + seg[:-1]) * np.diff(ts)))  # trapezoid
            best = max(best, (t[j] - t[i]) * (integral / (t[j] - t[i])) ** 2.5)
    assert hic(t, a, window)[0] == pytest.approx(best, rel=1e-12)


def test_hic36_not_less_than_hic15():
    t, a = _half_sine(60.0, 0.050, 2e-5)
    assert hic36(t, a)[0] >= hic15(t, a)[0]
    rng = np.random.default_rng(7)
    t = _time(0.1, 1e-4)
    a = np.abs(rng.normal(20.0, 15.0, t.size)) * G0
    assert hic36(t, a)[0] >= hic15(t, a)[0] > 0.0


def test_hic_zero_signal():
    t = _time(0.05, 1e-4)
    assert hic15(t, np.zeros_like(t)) == (0.0, 0.0, 0.0)


# ----------------------------------------------------------------------------- Nij


def test_nij_pure_tension_ramp():
    t = _time(0.02, 1e-4)
    fz = np.linspace(0.0, 5000.0, t.size)
    my = np.zeros_like(t)
    series = nij_series(fz, my)
    np.testing.assert_allclose(series["Ntf"], fz / 6806.0, rtol=0, atol=1e-15)
    for mode in ("Nte", "Ncf", "Nce"):
        assert np.all(series[mode] == 0.0)
    out = nij(t, fz, my)
    assert out["Ntf"] == pytest.approx(5000.0 / 6806.0, rel=1e-14)
    assert out["Ntf_time"] == pytest.approx(t[-1])
    assert out["Nte"] == out["Ncf"] == out["Nce"] == 0.0
    assert out["Nij"] == out["Ntf"]


def test_nij_combined_case_by_hand():
    #              Fz (N)      My (N·m)     mode  value by hand
    samples = [(0.0, 0.0),                  # Ntf  0
               (3403.0, -67.5),             # Nte  3403/6806 + 67.5/135 = 0.5 + 0.5 = 1.0
               (-1540.0, 77.5),             # Ncf  1540/6160 + 77.5/310 = 0.25 + 0.25 = 0.5
               (1000.0, 31.0),              # Ntf  1000/6806 + 31/310 = 0.24693...
               (-1848.0, -54.0)]            # Nce  1848/6160 + 54/135 = 0.3 + 0.4 = 0.7
    fz, my = (np.array(c) for c in zip(*samples))
    t = np.arange(len(samples)) * 1e-3
    out = nij(t, fz, my)
    assert out["Nte"] == pytest.approx(1.0, rel=1e-14)
    assert out["Nte_time"] == pytest.approx(1e-3)
    assert out["Ncf"] == pytest.approx(0.5, rel=1e-14)
    assert out["Ncf_time"] == pytest.approx(2e-3)
    assert out["Ntf"] == pytest.approx(1000.0 / 6806.0 + 0.1, rel=1e-14)
    assert out["Ntf_time"] == pytest.approx(3e-3)
    assert out["Nce"] == pytest.approx(0.7, rel=1e-14)
    assert out["Nce_time"] == pytest.approx(4e-3)
    assert out["Nij"] == pytest.approx(1.0, rel=1e-14)
    assert out["Nij_time"] == pytest.approx(1e-3)


def test_nij_signs_flexion_goes_to_flexion_modes():
    t = np.array([0.0, 1e-3])
    # flexion moment with slight tension -> Ntf only
    out = nij(t, [1.0, 1.0], [100.0, 100.0])
    assert out["Ntf"] == pytest.approx(1 / 6806 + 100 / 310)
    assert out["Nte"] == out["Ncf"] == out["Nce"] == 0.0
    # flexion moment with slight compression -> Ncf only
    out = nij(t, [-1.0, -1.0], [100.0, 100.0])
    assert out["Ncf"] == pytest.approx(1 / 6160 + 100 / 310)
    assert out["Ntf"] == out["Nte"] == out["Nce"] == 0.0
    # extension moment (negative) -> extension intercept 135 N·m, Nte
    out = nij(t, [1.0, 1.0], [-100.0, -100.0])
    assert out["Nte"] == pytest.approx(1 / 6806 + 100 / 135)
    assert out["Ntf"] == out["Ncf"] == out["Nce"] == 0.0


def test_nij_fifth_female_intercepts():
    assert (H3_05F.tension, H3_05F.compression, H3_05F.flexion, H3_05F.extension) == (
        4287.0, 3880.0, 155.0, 67.0)
    assert (H3_50M.tension, H3_50M.compression, H3_50M.flexion, H3_50M.extension) == (
        6806.0, 6160.0, 310.0, 135.0)
    t = np.array([0.0, 1e-3])
    out = nij(t, [0.0, -1940.0], [0.0, -33.5], intercepts=H3_05F)
    assert out["Nce"] == pytest.approx(1.0, rel=1e-14)
    assert out["Nij_time"] == pytest.approx(1e-3)


def test_my_at_oc():
    # My_oc = My − 0.01778·Fx: 10 − 0.01778·100 = 8.222 N·m
    np.testing.assert_allclose(my_at_oc([10.0, 0.0], [100.0, -50.0]), [8.222, 0.889], rtol=1e-14)
    np.testing.assert_allclose(my_at_oc([10.0], [100.0], e=0.02), [8.0], rtol=1e-14)


# ----------------------------------------------------------------------------- NIC


def test_nic_constant_relative_acceleration():
    # a_rel = 30 − (−20) = 50 m/s²: NIC(t) = 0.2·50 + (50·t)²
    t = _time(0.1, 1e-4)
    a1 = np.full_like(t, 30.0)
    ah = np.full_like(t, -20.0)
    np.testing.assert_allclose(nic_series(t, a1, ah), 10.0 + (50.0 * t) ** 2, rtol=1e-12)
    value, when = nic(t, a1, ah)
    assert value == pytest.approx(10.0 + 25.0, rel=1e-12)
    assert when == pytest.approx(0.1)
    value, when = nic(t, a1, ah, t_end=0.05)
    assert value == pytest.approx(10.0 + 6.25, rel=1e-12)
    assert when == pytest.approx(0.05)


def test_nic_sign_is_t1_minus_head():
    # head accelerating more than T1: a_rel = −50 m/s², NIC = −10 + (50 t)² -> 15 at 0.1 s
    t = _time(0.1, 1e-4)
    value, _ = nic(t, np.zeros_like(t), np.full_like(t, 50.0))
    assert value == pytest.approx(-10.0 + 25.0, rel=1e-12)


def test_nic_linear_relative_acceleration():
    # a_rel = k·t: v_rel = k t²/2 (trapezoid exact), NIC = 0.2 k t + k² t⁴/4
    k, t = 4000.0, _time(0.08, 1e-4)
    value, when = nic(t, k * t, np.zeros_like(t))
    assert value == pytest.approx(0.2 * k * 0.08 + k**2 * 0.08**4 / 4, rel=1e-10)
    assert when == pytest.approx(0.08)


# ----------------------------------------------------------------------------- Nkm


def test_nkm_by_hand():
    #              Fx (N)     My (N·m)   combination  value by hand
    samples = [(422.5, 44.05),         # Nfa  422.5/845 + 44.05/88.1 = 0.5 + 0.5 = 1.0
               (-211.25, -23.75),      # Nep  0.25 + 23.75/47.5 = 0.75
               (169.0, -9.5),          # Nea  0.2 + 0.2 = 0.4
               (-84.5, 17.62)]         # Nfp  0.1 + 0.2 = 0.3
    fx, my = (np.array(c) for c in zip(*samples))
    t = np.arange(len(samples)) * 1e-3
    out = nkm(t, fx, my)
    assert out["Nfa"] == pytest.approx(1.0, rel=1e-14) and out["Nfa_time"] == 0.0
    assert out["Nep"] == pytest.approx(0.75, rel=1e-14)
    assert out["Nep_time"] == pytest.approx(1e-3)
    assert out["Nea"] == pytest.approx(0.4, rel=1e-14)
    assert out["Nea_time"] == pytest.approx(2e-3)
    assert out["Nfp"] == pytest.approx(0.3, rel=1e-14)
    assert out["Nfp_time"] == pytest.approx(3e-3)
    assert out["Nkm"] == pytest.approx(1.0, rel=1e-14) and out["Nkm_time"] == 0.0


def test_nkm_signs():
    t = np.array([0.0, 1e-3])
    out = nkm(t, [0.0, 0.0], [47.5, 47.5])  # flexion: 47.5/88.1
    assert out["Nfa"] == pytest.approx(47.5 / 88.1)
    assert out["Nea"] == out["Nfp"] == out["Nep"] == 0.0
    out = nkm(t, [169.0, 169.0], [0.0, 0.0])  # pure shear, My = 0 counts as flexion: 0.2
    assert out["Nfa"] == pytest.approx(0.2)
    assert out["Nea"] == out["Nfp"] == out["Nep"] == 0.0
    out = nkm(t, [-845.0, -845.0], [-47.5, -47.5])  # extension, negative shear: 1 + 1
    assert out["Nep"] == pytest.approx(2.0)
    assert out["Nfa"] == out["Nea"] == out["Nfp"] == 0.0


# ----------------------------------------------------------------------------- peaks


def test_neck_peaks_by_hand():
    t = np.arange(4) * 1e-3
    out = neck_peaks(t, fx=[0.0, -300.0, 200.0, 100.0], fz=[0.0, 1000.0, -2000.0, 500.0])
    assert out["Fz_tension_max"] == 1000.0 and out["Fz_tension_max_time"] == pytest.approx(1e-3)
    assert out["Fz_compression_max"] == 2000.0
    assert out["Fz_compression_max_time"] == pytest.approx(2e-3)
    assert out["Fx_shear_max"] == 300.0 and out["Fx_shear_max_time"] == pytest.approx(1e-3)
    assert out["Fx_positive_max"] == 200.0 and out["Fx_negative_max"] == 300.0


# ----------------------------------------------------------------------------- convenience


@pytest.fixture
def recording_filter(monkeypatch):
    """Replace cfc_filter in criteria by a stub that records (cfc, data) and doubles x."""
    calls: list[tuple[float, np.ndarray]] = []

    def stub(x, dt, cfc):
        calls.append((cfc, np.array(x, copy=True)))
        return 2.0 * np.asarray(x)

    monkeypatch.setattr(criteria, "cfc_filter", stub)
    return calls


def test_head_criteria_uses_cfc1000_and_filtered_data(recording_filter):
    t, a = _half_sine(80.0, 0.030, 1e-5)
    out = head_criteria(t, a)
    assert [c for c, _ in recording_filter] == [1000.0]
    # the stub doubles the signal, so HIC scales by 2^2.5
    assert out["HIC15"] == pytest.approx(2**2.5 * hic15(t, a)[0], rel=1e-12)
    assert out["HIC36"] == pytest.approx(2**2.5 * hic36(t, a)[0], rel=1e-12)
    assert out["a_res_max_g"] == pytest.approx(160.0, rel=1e-6)
    json.dumps(out)
    assert all(type(v) is float for v in out.values())


def test_head_criteria_components_filtered_before_resultant(recording_filter):
    t = _time(0.05, 1e-4)
    comps = np.column_stack([3.0 * G0 * np.ones_like(t), 4.0 * G0 * np.ones_like(t)])
    out = head_criteria(t, comps)
    assert [c for c, _ in recording_filter] == [1000.0, 1000.0]
    assert out["a_res_max_g"] == pytest.approx(10.0)  # 2·√(3² + 4²)
    assert out["HIC15"] == pytest.approx(0.015 * 10.0**2.5, rel=1e-9)


def test_neck_criteria_uses_cfc600(recording_filter):
    t = _time(0.02, 1e-4)
    fx = np.linspace(0.0, 200.0, t.size)
    fz = np.linspace(0.0, 3403.0, t.size)
    my = np.linspace(0.0, 77.5, t.size)
    out = neck_criteria(t, fx, fz, my)
    assert [c for c, _ in recording_filter] == [600.0, 600.0, 600.0]
    assert out["Ntf"] == pytest.approx(2 * (3403 / 6806 + 77.5 / 310), rel=1e-12)
    assert out["Nij"] == out["Ntf"]
    assert out["Nkm"] == pytest.approx(2 * (200 / 845 + 77.5 / 88.1), rel=1e-12)
    assert out["Fz_tension_max"] == pytest.approx(2 * 3403.0)
    for key in ("Nij", "Ntf", "Nte", "Ncf", "Nce", "Nkm", "Nfa", "Nea", "Nfp", "Nep",
                "Fz_tension_max", "Fz_compression_max", "Fx_shear_max"):
        assert key in out
    json.dumps(out)
    assert all(type(v) is float for v in out.values())


def test_whiplash_criteria_uses_cfc60_for_nic(recording_filter):
    t = _time(0.1, 1e-4)
    a1 = np.full_like(t, 30.0)
    ah = np.full_like(t, -20.0)
    fx = np.full_like(t, 84.5)
    my = np.full_like(t, -4.75)
    out = whiplash_criteria(t, a1, ah, fx, my, t_end=0.05)
    assert [c for c, _ in recording_filter] == [60.0, 60.0, 600.0, 600.0]
    np.testing.assert_array_equal(recording_filter[0][1], a1)
    np.testing.assert_array_equal(recording_filter[1][1], ah)
    # doubled a_rel = 100 m/s²: NIC(0.05) = 20 + (100·0.05)² = 45
    assert out["NIC"] == pytest.approx(45.0, rel=1e-12)
    assert out["NIC_time"] == pytest.approx(0.05)
    assert out["Nea"] == pytest.approx(2 * (0.1 + 0.1), rel=1e-12)
    json.dumps(out)


def test_convenience_with_real_filter_on_smooth_signal():
    # a 30 ms half-sine lies far below CFC 1000: filtering changes HIC very little
    t, a = _half_sine(80.0, 0.030, 1e-5)
    out = head_criteria(t, a)
    assert out["HIC15"] == pytest.approx(hic15(t, a)[0], rel=2e-3)
    assert head_criteria(t, a, apply_cfc=False)["HIC15"] == hic15(t, a)[0]


# ----------------------------------------------------------------------------- bad inputs


def test_bad_inputs_raise_value_error_naming_argument():
    t = _time(0.02, 1e-4)
    ok = np.zeros_like(t)
    with pytest.raises(ValueError, match=r"^a_res: length"):
        hic15(t, ok[:-1])
    t_back = t.copy()
    t_back[5] = t_back[3]
    with pytest.raises(ValueError, match=r"^t: not monotonically increasing"):
        hic15(t_back, ok)
    t_uneven = t.copy()
    t_uneven[5] += 0.3e-4
    with pytest.raises(ValueError, match=r"^t: not uniformly sampled"):
        nij(t_uneven, ok, ok)
    with pytest.raises(ValueError, match=r"^t: must be 1-D"):
        nij(np.zeros((3, 2)), ok, ok)
    bad = ok.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"^fz: non-finite"):
        nij(t, bad, ok)
    bad[3] = np.inf
    with pytest.raises(ValueError, match=r"^my_oc: non-finite"):
        nij(t, ok, bad)
    with pytest.raises(ValueError, match=r"^ax_head: length"):
        nic(t, ok, ok[:10])
    with pytest.raises(ValueError, match=r"^t_end:"):
        nic(t, ok, ok, t_end=-1.0)
    with pytest.raises(ValueError, match=r"^my: non-finite"):
        nkm(t, ok, bad)
    with pytest.raises(ValueError, match=r"^fx: length"):
        neck_peaks(t, ok[:3], ok)
    with pytest.raises(ValueError, match=r"^window:"):
        hic(t, ok, 0.0)
    with pytest.raises(ValueError, match=r"^window:"):
        hic(t, ok, 0.5e-4)  # shorter than the sample step
    with pytest.raises(ValueError, match=r"^fx: length"):
        neck_criteria(t, ok[:-2], ok, ok)
    with pytest.raises(ValueError, match=r"^ax_t1: non-finite"):
        whiplash_criteria(t, bad, ok, ok, ok)
    with pytest.raises(ValueError, match=r"^t: non-finite"):
        head_criteria(np.array([0.0, np.nan, 2.0]), [1.0, 2.0, 3.0])
