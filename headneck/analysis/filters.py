"""SAE J211-1 / ISO 6487 channel frequency class (CFC) filter, and numerical derivative/integral.

All time steps are in seconds (s); filtered data keep the units of the input.

CFC filter (SAE J211-1, Appendix C): a 2-pole Butterworth low-pass, designed by the bilinear
transform, is run over the data forward and then backward. The two passes give a 4-pole,
zero-phase filter whose gain is 0 dB (+0.5/-1 dB corridor) up to CFC Hz and -3 dB at
F_N = 1.6667·CFC Hz (J211-1 Figure 1; CFC 60 -> 100 Hz, 180 -> 300 Hz, 600 -> 1000 Hz,
1000 -> 1650 Hz). The J211 constant 2.0775 places the 2-pole corner so that the squared
(two-pass) response is -3 dB at 1.6667·CFC: 1.6667 / (√2 - 1)^(1/4) = 2.0775.

J211-1 (not ISO 6487) coefficients are used: ISO 6487 writes wd = 2π·CFC·1.25·5/3 (= 2.0833·CFC),
which moves the corner by 0.3 %.

End handling: J211-1 asks for data beyond both ends of the interval of interest so that the
filter's start-up transient dies out before it. The record is therefore extended at each end
by point reflection (inversion about the end sample, x[-k] = 2·x[0] - x[k]), which continues the
value and the slope of the signal; the extension is max(10 ms, 10 filter time constants) long,
capped at the record length. The recursion starts in the steady state of the first sample
(:func:`steady_state`), the backward pass likewise, and the extension is cut off afterwards.
A constant therefore passes unchanged (to rounding, about 1e-12 relative); a linear ramp passes
with an error of the order e^-10 of its end slope times a time constant (the start-up residual).

The difference equation is run in direct form II transposed (:func:`difference_equation`, a
plain loop), the form and the order of operations of scipy.signal.lfilter, so the result equals
scipy's to the last bit without importing scipy (whose signal package alone takes seconds to
import) or compiling anything (a record of a few thousand samples filters in milliseconds).

`differentiate` uses second-order central differences inside and second-order one-sided
differences at the ends (numpy.gradient, edge_order=2); `integrate` is the cumulative trapezoid;
`energy_above` the share of a signal's energy above a frequency (Hann-windowed periodogram).
"""

from __future__ import annotations

import math

import numpy as np

#: The channel frequency classes SAE J211-1 names (Table 1); any positive class is accepted.
STANDARD_CFC: tuple[int, ...] = (60, 180, 600, 1000)

#: SAE J211-1 Appendix C: ratio of the 2-pole design corner to the channel frequency class.
J211_CORNER_RATIO: float = 2.0775

#: SAE J211-1 Figure 1: the 4-pole filter is -3 dB at F_N = 1.6667·CFC (F_N/CFC = 5/3).
J211_FN_RATIO: float = 5.0 / 3.0

#: Minimum length of the end extension (s); J211-1 asks for about 10 ms of data outside the event.
MIN_EXTENSION_S: float = 0.010


def j211_coefficients(dt: float, cfc: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (b, a) of the 2-pole J211 Butterworth for a time step dt (s) and class cfc (Hz).

    The difference equation (J211-1 Eq. C1) is
    y[i] = a0·x[i] + a1·x[i-1] + a2·x[i-2] + b1·y[i-1] + b2·y[i-2];
    the returned arrays are in the lfilter convention (scipy.signal.lfilter): b = [a0, a1, a2], a = [1, -b1, -b2].
    """
    _check_dt(dt)
    _check_cfc(cfc, dt)
    wd = 2.0 * math.pi * cfc * J211_CORNER_RATIO  # J211-1 App. C: wd = 2π·CFC·2.0775 (rad/s)
    wa = math.tan(wd * dt / 2.0)  # J211-1 App. C: wa = sin(wd·T/2)/cos(wd·T/2) (pre-warping)
    den = 1.0 + math.sqrt(2.0) * wa + wa * wa  # J211-1 App. C: common denominator 1 + √2·wa + wa²
    a0 = wa * wa / den  # J211-1 App. C: a0 = wa²/(1 + √2·wa + wa²)
    a1 = 2.0 * a0  # J211-1 App. C: a1 = 2·a0
    a2 = a0  # J211-1 App. C: a2 = a0
    b1 = -2.0 * (wa * wa - 1.0) / den  # J211-1 App. C: b1 = -2(wa² - 1)/(1 + √2·wa + wa²)
    b2 = (-1.0 + math.sqrt(2.0) * wa - wa * wa) / den  # J211-1 App. C: b2 = (-1 + √2·wa - wa²)/(...)
    return np.array([a0, a1, a2]), np.array([1.0, -b1, -b2])


def cfc_filter(x: np.ndarray, dt: float, cfc: float) -> np.ndarray:
    """Filter x with the SAE J211-1 4-pole phaseless Butterworth of class cfc.

    Parameters
    ----------
    x : array, shape (n,) or (n, m)
        Samples at a constant time step; time runs along axis 0 (columns are filtered apart).
        Any unit; the output has the same unit.
    dt : float
        Sampling interval, s (> 0).
    cfc : float
        Channel frequency class, Hz (60, 180, 600, 1000 or any positive number whose 2-pole
        corner 2.0775·CFC lies below the Nyquist frequency 1/(2·dt)).

    Returns
    -------
    array of the shape of x, float64.

    Raises
    ------
    ValueError
        dt not positive and finite, cfc not positive, corner above Nyquist, x empty,
        non-finite, of more than two dimensions, or shorter than 3 samples.
    """
    data = _as_signal(x)
    b, a = j211_coefficients(dt, cfc)
    n_ext = _extension_length(data.shape[0], dt, cfc)
    ext = _extend_by_point_reflection(data, n_ext)
    zi = steady_state(b, a)[:, None]  # steady state of the section for a unit constant input
    fwd = difference_equation(b, a, ext, zi * ext[0])  # J211-1 App. C: forward 2-pole pass
    rev = fwd[::-1]
    back = difference_equation(b, a, rev, zi * rev[0])[::-1]  # J211-1 App. C: backward pass
    out = back[n_ext : n_ext + data.shape[0]]
    return out.reshape(np.shape(x)) if np.ndim(x) == 1 else out


def steady_state(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Delay-line state (2,) of the 2-pole section (b, a) after a unit constant input forever.

    Solves z = A z + B for the transposed companion matrix A of ``a`` and B = b[1:] - a[1:]·b[0]
    (the construction of scipy.signal.lfilter_zi; a[0] must be 1). Unitless: multiply by the
    first sample to start in that sample's steady state."""
    a1, a2 = float(a[1]), float(a[2])
    i_minus_a = np.array([[1.0 + a1, -1.0], [a2, 1.0]])  # I - companion(a).T
    return np.linalg.solve(i_minus_a, b[1:] - a[1:] * b[0])


def difference_equation(b: np.ndarray, a: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Run the 2-pole section (b, a) over the columns of x (n, m) from delay state z (2, m).

    Direct form II transposed, per sample: y = z0 + b0·x, z0 = z1 + b1·x - a1·y, z1 = b2·x - a2·y
    (J211-1 Eq. C1 with a = [1, -b1, -b2] of :func:`j211_coefficients`). Returns y (n, m), in
    the units of x. A plain loop over Python floats: about 0.4 µs a sample, no compilation."""
    b0, b1, b2 = (float(v) for v in b)
    a1, a2 = float(a[1]), float(a[2])
    y = np.empty_like(x, dtype=np.float64)
    for j in range(x.shape[1]):
        z0, z1 = float(z[0, j]), float(z[1, j])
        col = []
        for xn in x[:, j].tolist():
            yn = z0 + b0 * xn
            z0 = z1 + xn * b1 - yn * a1
            z1 = xn * b2 - yn * a2
            col.append(yn)
        y[:, j] = col
    return y


def differentiate(x: np.ndarray, dt: float) -> np.ndarray:
    """Time derivative of x sampled at step dt (s), unit of x per second.

    Second-order central differences (x[i+1] - x[i-1])/(2·dt) inside and second-order one-sided
    differences at both ends (numpy.gradient, edge_order=2). Time runs along axis 0.

    Raises ValueError for bad dt, non-finite x or fewer than 3 samples.
    """
    data = _as_signal(x)
    _check_dt(dt)
    d = np.gradient(data, dt, axis=0, edge_order=2)  # central difference, O(dt²) error
    return d.reshape(np.shape(x)) if np.ndim(x) == 1 else d


def integrate(x: np.ndarray, dt: float, x0: float = 0.0) -> np.ndarray:
    """Cumulative time integral of x sampled at step dt (s), unit of x times seconds.

    Trapezoidal rule, y[0] = x0, y[i] = y[i-1] + dt·(x[i-1] + x[i])/2. Time runs along axis 0.

    Raises ValueError for bad dt, non-finite x or x0, or fewer than 3 samples.
    """
    data = _as_signal(x)
    _check_dt(dt)
    if not math.isfinite(float(x0)):
        raise ValueError(f"integrate: x0 must be finite, got {x0!r}")
    inc = 0.5 * dt * (data[1:] + data[:-1])  # trapezoidal rule: ∫ ≈ dt·(x[i-1] + x[i])/2
    y = np.empty_like(data)
    y[0] = x0
    y[1:] = x0 + np.cumsum(inc, axis=0)
    return y.reshape(np.shape(x)) if np.ndim(x) == 1 else y


def energy_above(x: np.ndarray, dt: float, f_hz: float) -> float:
    """Fraction (0-1) of the energy of the 1-D signal x (step dt, s) at frequencies above f_hz
    (Hz): its periodogram after the mean is taken out and a Hann window applied."""
    data = _as_signal(x)[:, 0]
    _check_dt(dt)
    if not (math.isfinite(f_hz) and f_hz >= 0.0):
        raise ValueError(f"energy_above: f_hz must be a non-negative frequency (Hz), got {f_hz!r}")
    p = np.abs(np.fft.rfft((data - data.mean()) * np.hanning(data.size))) ** 2  # periodogram
    total = float(p.sum())
    return float(p[np.fft.rfftfreq(data.size, dt) > f_hz].sum()) / total if total > 0.0 else 0.0


def _as_signal(x: np.ndarray) -> np.ndarray:
    """Return x as a float64 (n, m) array with time along axis 0, or raise ValueError."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"signal must be numeric: {exc}") from None
    if arr.ndim not in (1, 2):
        raise ValueError(f"signal must be 1-D or 2-D (time along axis 0), got {arr.ndim}-D")
    if arr.shape[0] < 3:
        raise ValueError(f"signal needs at least 3 samples, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.isfinite(arr.reshape(arr.shape[0], -1)).any(axis=1))[0])
        raise ValueError(f"signal must be finite; first non-finite sample at index {bad}")
    return arr.reshape(arr.shape[0], -1)


def _check_dt(dt: float) -> None:
    """Raise ValueError unless dt is a positive finite number of seconds."""
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating, np.integer)):
        raise ValueError(f"dt must be a number of seconds, got {dt!r}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be positive and finite (s), got {dt!r}")


def _check_cfc(cfc: float, dt: float) -> None:
    """Raise ValueError unless cfc is positive and its 2-pole corner lies below Nyquist."""
    if isinstance(cfc, bool) or not isinstance(cfc, (int, float, np.floating, np.integer)):
        raise ValueError(f"cfc must be a number (Hz), e.g. one of {STANDARD_CFC}, got {cfc!r}")
    if not (math.isfinite(cfc) and cfc > 0.0):
        raise ValueError(f"cfc must be positive and finite (Hz), e.g. one of {STANDARD_CFC}, got {cfc!r}")
    nyquist = 0.5 / dt  # Nyquist frequency, Hz
    if J211_CORNER_RATIO * cfc >= nyquist:  # bilinear design needs wd·T/2 < π/2
        raise ValueError(
            f"CFC {cfc:g} needs a sampling rate above {2 * J211_CORNER_RATIO * cfc:.0f} Hz, "
            f"got {1 / dt:.0f} Hz (dt = {dt:g} s)"
        )


def _extension_length(n: int, dt: float, cfc: float) -> int:
    """Samples added at each end: max(10 ms, 10 time constants of the 2-pole section), ≤ n-1."""
    wd = 2.0 * math.pi * cfc * J211_CORNER_RATIO  # 2-pole corner, rad/s
    tau = 1.0 / (wd / math.sqrt(2.0))  # Butterworth pole real part ζ·wd = wd/√2 -> time constant
    n_ext = math.ceil(max(MIN_EXTENSION_S, 10.0 * tau) / dt)
    return min(n_ext, n - 1)


def _extend_by_point_reflection(data: np.ndarray, n_ext: int) -> np.ndarray:
    """Extend (n, m) data by n_ext samples at each end, inverted about the end samples."""
    head = 2.0 * data[0] - data[n_ext:0:-1]  # x[-k] = 2·x[0] - x[k], k = n_ext..1
    tail = 2.0 * data[-1] - data[-2 : -n_ext - 2 : -1]  # x[n-1+k] = 2·x[n-1] - x[n-1-k]
    return np.concatenate([head, data, tail], axis=0)
