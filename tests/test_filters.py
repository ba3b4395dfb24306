"""Tests of headneck.analysis.filters: SAE J211-1 CFC filter, differentiate, integrate."""

from __future__ import annotations

import numpy as np
import pytest

from headneck.analysis import filters
from headneck.analysis.filters import cfc_filter, differentiate, integrate

CLASSES = (60, 180, 600, 1000)


def _sine_gain_db(cfc: float, freq: float, dt: float) -> float:
    """Steady-state gain (dB) of cfc_filter on a unit sine of freq Hz, away from the ends."""
    t = np.arange(0.0, max(0.2, 40.0 / freq), dt)
    y = cfc_filter(np.sin(2.0 * np.pi * freq * t), dt, cfc)
    mid = slice(len(t) // 4, 3 * len(t) // 4)
    amp = np.sqrt(2.0 * np.mean(y[mid] ** 2))  # RMS of a sine = amplitude/√2
    return 20.0 * np.log10(amp)


@pytest.mark.parametrize("cfc", CLASSES)
def test_constant_passes_unchanged(cfc: int) -> None:
    x = np.full(2000, 3.7)
    np.testing.assert_allclose(cfc_filter(x, 1e-5, cfc), x, rtol=1e-10, atol=0)


def test_ramp_passes_unchanged() -> None:
    t = np.arange(0.0, 0.1, 1e-4)
    x = 2.0 + 5.0 * t
    np.testing.assert_allclose(cfc_filter(x, 1e-4, 60), x, rtol=0, atol=1e-6)


@pytest.mark.parametrize("cfc", CLASSES)
def test_passband_within_j211_corridor(cfc: int) -> None:
    # J211-1 Figure 1: +0.5/-0.5 dB from 0.1 Hz to F_H = CFC (lower limit -1 dB at F_H)
    dt = 1e-5
    for ratio in (0.1, 0.3, 0.5, 0.8):
        g = _sine_gain_db(cfc, ratio * cfc, dt)
        assert -0.5 <= g <= 0.5, (cfc, ratio, g)
    g_fh = _sine_gain_db(cfc, cfc, dt)
    assert -1.0 <= g_fh <= 0.5, g_fh


@pytest.mark.parametrize("cfc", CLASSES)
def test_minus_3db_at_fn(cfc: int) -> None:
    # J211-1 Figure 1: F_N = 1.6667·CFC, nominal -3 dB (corridor +0.5/-4 dB); the Appendix C
    # design puts it at -3 dB, checked here to ±0.1 dB.
    g = _sine_gain_db(cfc, 5.0 / 3.0 * cfc, 1e-5)
    assert -4.0 <= g <= 0.5
    assert g == pytest.approx(-3.0103, abs=0.1)


def test_stopband_attenuates() -> None:
    g = _sine_gain_db(60, 600.0, 1e-4)  # a decade above CFC 60
    assert g < -30.0


def test_zero_phase_peak_does_not_move() -> None:
    dt = 1e-4
    t = np.arange(0.0, 0.3, dt)
    t_peak = 0.1234
    x = np.exp(-0.5 * ((t - t_peak) / 0.01) ** 2)  # Gaussian pulse, sigma 10 ms
    y = cfc_filter(x, dt, 60)
    assert abs(t[np.argmax(y)] - t_peak) <= dt
    # and the pulse is nearly preserved: its content lies far below 60 Hz
    np.testing.assert_allclose(y, x, atol=2e-3)


def test_one_sided_pulse_is_symmetric() -> None:
    # a phase-free filter maps a symmetric pulse to a symmetric one
    dt = 1e-4
    x = np.zeros(2001)
    x[995:1006] = 1.0  # 1 ms wide box centred on sample 1000
    y = cfc_filter(x, dt, 180)
    np.testing.assert_allclose(y[1000:1300], y[1000:700:-1], atol=1e-12)


def test_end_effects_small_for_sine_onset() -> None:
    # a slow sine starting at a non-zero slope: the reflected extension keeps the ends close
    dt = 5e-4
    t = np.arange(0.0, 0.3, dt)
    x = np.sin(2.0 * np.pi * 5.0 * t + 0.3)
    y = cfc_filter(x, dt, 60)
    np.testing.assert_allclose(y, x, atol=2e-3)


def test_2d_filters_columns_independently() -> None:
    dt = 1e-4
    t = np.arange(0.0, 0.1, dt)
    a = np.sin(2 * np.pi * 30 * t)
    b = np.cos(2 * np.pi * 90 * t)
    both = cfc_filter(np.column_stack([a, b]), dt, 60)
    np.testing.assert_allclose(both[:, 0], cfc_filter(a, dt, 60))
    np.testing.assert_allclose(both[:, 1], cfc_filter(b, dt, 60))


@pytest.mark.parametrize(
    "x, dt, cfc, match",
    [
        (np.ones(100), 0.0, 60, "dt"),
        (np.ones(100), -1e-4, 60, "dt"),
        (np.ones(100), float("nan"), 60, "dt"),
        (np.ones(100), 1e-4, 0, "cfc"),
        (np.ones(100), 1e-4, -60, "cfc"),
        (np.ones(100), 1e-4, "sixty", "cfc"),
        (np.ones(100), 1e-3, 1000, "sampling rate"),
        (np.array([1.0, np.nan, 2.0, 3.0]), 1e-4, 60, "finite"),
        (np.array([1.0, np.inf, 2.0, 3.0]), 1e-4, 60, "finite"),
        (np.ones(2), 1e-4, 60, "at least 3"),
        (np.ones((4, 4, 4)), 1e-4, 60, "1-D or 2-D"),
    ],
)
def test_cfc_filter_rejects_bad_input(x, dt, cfc, match) -> None:
    with pytest.raises(ValueError, match=match):
        cfc_filter(x, dt, cfc)


def test_differentiate_second_order_exact_on_quadratic() -> None:
    dt = 1e-3
    t = np.arange(0.0, 0.05, dt)
    x = 3.0 * t**2 - 2.0 * t + 1.0
    np.testing.assert_allclose(differentiate(x, dt), 6.0 * t - 2.0, atol=1e-9)


def test_differentiate_converges_at_second_order() -> None:
    errs = []
    for dt in (1e-3, 5e-4):
        t = np.arange(0.0, 0.2, dt)
        d = differentiate(np.sin(20.0 * t), dt)
        errs.append(np.max(np.abs(d - 20.0 * np.cos(20.0 * t))))
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.2)


def test_integrate_trapezoid() -> None:
    dt = 1e-3
    t = np.arange(0.0, 0.1 + dt / 2, dt)
    y = integrate(2.0 * t, dt, x0=5.0)  # trapezoid is exact on a linear integrand
    np.testing.assert_allclose(y, 5.0 + t**2, atol=1e-12)
    assert y[0] == 5.0


def test_integrate_inverts_differentiate() -> None:
    dt = 1e-4
    t = np.arange(0.0, 0.2, dt)
    x = np.sin(30.0 * t) + t
    np.testing.assert_allclose(integrate(differentiate(x, dt), dt, x0=x[0]), x, atol=1e-5)


@pytest.mark.parametrize("func", [differentiate, integrate])
def test_differentiate_integrate_reject_bad_input(func) -> None:
    with pytest.raises(ValueError, match="dt"):
        func(np.ones(10), 0.0)
    with pytest.raises(ValueError, match="finite"):
        func(np.array([0.0, np.nan, 1.0]), 1e-3)
    with pytest.raises(ValueError, match="at least 3"):
        func(np.ones(2), 1e-3)


def test_equals_scipy_lfilter_bit_for_bit() -> None:
    """The difference equation is scipy.signal.lfilter's direct form II transposed, with
    lfilter_zi's start: forward and backward passes equal scipy's exactly, 1-D and 2-D."""
    from scipy.signal import lfilter, lfilter_zi

    from headneck.analysis.filters import _extend_by_point_reflection, _extension_length, j211_coefficients

    rng = np.random.default_rng(7)
    for n, m, dt, cfc in ((3, 1, 1e-4, 60), (50, 2, 1e-4, 180), (2991, 3, 1e-4, 1000),
                          (4000, 1, 1e-5, 600), (777, 2, 5e-4, 60)):
        x = rng.normal(size=(n, m)) * 100.0
        b, a = j211_coefficients(dt, cfc)
        ext = _extend_by_point_reflection(x, _extension_length(n, dt, cfc))
        zi = lfilter_zi(b, a)[:, None]
        fwd = lfilter(b, a, ext, axis=0, zi=zi * ext[0])[0][::-1]
        ref = lfilter(b, a, fwd, axis=0, zi=zi * fwd[0])[0][::-1]
        k = _extension_length(n, dt, cfc)
        assert np.array_equal(cfc_filter(x, dt, cfc), ref[k:k + n]), (n, m, dt, cfc)
        assert np.array_equal(cfc_filter(x[:, 0], dt, cfc), ref[k:k + n, 0])


def test_energy_above_splits_two_tones() -> None:
    # equal-amplitude 5 Hz and 100 Hz tones: half the energy above 20 Hz, none of a tone alone
    dt = 1e-4
    t = np.arange(0.0, 1.0, dt)
    low, high = np.sin(2 * np.pi * 5 * t), np.sin(2 * np.pi * 100 * t)
    assert filters.energy_above(low, dt, 20.0) < 1e-3
    assert filters.energy_above(high, dt, 20.0) > 0.999
    assert filters.energy_above(low + high, dt, 20.0) == pytest.approx(0.5, abs=0.01)
    assert filters.energy_above(np.ones(50), dt, 20.0) == 0.0
    with pytest.raises(ValueError, match="f_hz"):
        filters.energy_above(low, dt, -1.0)
