"""Injury criteria for head and upper-neck time histories (analysis layer).

Every function takes SI inputs (s, m/s², N, N·m) and returns plain Python floats, so the
dicts of the convenience functions are JSON-serialisable as they are.

Sign conventions (docs/architecture.md, SAE J211): upper-neck axial force Fz is positive in
tension, the moment My is positive in flexion (chin towards chest), both at the occipital
condyle (OC). Fx is the upper-neck shear force in the caller's J211 channel convention.

Low-level functions (`hic`, `nij`, `nic`, `nkm`, `neck_peaks`) evaluate signals exactly as given;
the convenience functions (`head_criteria`, `neck_criteria`, `whiplash_criteria`) first apply
the SAE J211 channel frequency class that each criterion prescribes, using
`headneck.analysis.filters.cfc_filter`:

=========================  ======  =================================================
criterion                  CFC     channels
=========================  ======  =================================================
HIC15, HIC36               1000    head-CG acceleration
Nij, Nkm, neck peak forces  600    upper-neck Fx, Fz, My
NIC                          60    T1 and head-CG x-accelerations
=========================  ======  =================================================

Every time vector must be strictly increasing and uniformly sampled (the filters need a
constant step); all signals must have the same length as the time vector and be finite.
A violation raises ``ValueError`` whose message starts with the offending argument's name.

Sources (see /work/shared/reference/literature.md, section 4):

- HIC: 49 CFR 571.208 (FMVSS 208) S6.2.
- Nij: Eppinger et al. 2000, NHTSA "Supplement: Development of improved injury criteria for
  the assessment of advanced automotive restraint systems – II"; 49 CFR 571.208 S6.6.
- OC moment transfer: Eppinger et al. 2000 / SAE J1727 (e = 0.01778 m for the Hybrid III
  upper-neck load cell).
- NIC: Boström et al. 1996, IRCOBI, "A new neck injury criterion candidate based on injury
  findings in the cervical spine ganglia after experimental neck extension trauma".
- Nkm: Schmitt, Muser, Walz, Niederer 2002, Traffic Injury Prevention 3:117–126, "Nkm – a
  proposal for a neck protection criterion for low-speed rear-end impacts".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .filters import cfc_filter

__all__ = [
    "G0",
    "NijIntercepts",
    "NkmIntercepts",
    "H3_50M",
    "H3_05F",
    "NKM_SCHMITT2002",
    "HIC15_LIMIT",
    "HIC36_LIMIT",
    "NIJ_LIMIT",
    "NIC_LIMIT",
    "NKM_LIMIT",
    "E_OC_H3",
    "CFC_HIC",
    "CFC_NECK",
    "CFC_NIC",
    "hic",
    "hic15",
    "hic36",
    "my_at_oc",
    "nij_series",
    "nij",
    "nic_series",
    "nic",
    "nkm_series",
    "nkm",
    "neck_peaks",
    "head_criteria",
    "neck_criteria",
    "whiplash_criteria",
]

# ----------------------------------------------------------------------------- constants

G0: float = 9.80665  # standard gravity, m/s² (CGPM 1901; HIC is defined with a in g)

HIC15_LIMIT: float = 700.0  # 49 CFR 571.208 S6.2(b): HIC15 ≤ 700 (50th male)
HIC36_LIMIT: float = 1000.0  # 49 CFR 571.208 (36 ms window, pre-2000 rule): HIC36 ≤ 1000
NIJ_LIMIT: float = 1.0  # 49 CFR 571.208 S6.6(a): each Nij mode ≤ 1.0 at all times
NIC_LIMIT: float = 15.0  # Boström et al. 1996: NICmax tolerance 15 m²/s²
NKM_LIMIT: float = 1.0  # Schmitt et al. 2002: Nkm threshold 1.0

E_OC_H3: float = 0.01778  # m, HIII upper load cell to OC distance (Eppinger et al. 2000)

CFC_HIC: float = 1000.0  # SAE J211-1 / 49 CFR 572: head accelerations CFC 1000
CFC_NECK: float = 600.0  # 49 CFR 571.208 S6.6 / Eppinger 2000: neck Fx, Fz, My CFC 600
CFC_NIC: float = 60.0  # Boström et al. 1996 / UNECE & Euro NCAP whiplash: NIC inputs CFC 60


@dataclass(frozen=True)
class NijIntercepts:
    """Critical intercepts of the Nij criterion (all positive magnitudes).

    Attributes:
        tension: Fzc in tension, N.
        compression: Fzc in compression, N.
        flexion: Myc in flexion, N·m.
        extension: Myc in extension, N·m.
        name: label of the dummy / occupant size.
    """

    tension: float
    compression: float
    flexion: float
    extension: float
    name: str = ""

    def __post_init__(self) -> None:
        for field in ("tension", "compression", "flexion", "extension"):
            v = getattr(self, field)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"intercepts.{field}: must be finite and > 0, got {v!r}")


# Eppinger et al. 2000 (49 CFR 571.208 S6.6, in-position): Fzc 6806/6160 N, Myc 310/135 N·m
H3_50M = NijIntercepts(6806.0, 6160.0, 310.0, 135.0, "Hybrid III 50th male, in position")
# Eppinger et al. 2000 (HIII 5th female, in position): Fzc 4287/3880 N, Myc 155/67 N·m
H3_05F = NijIntercepts(4287.0, 3880.0, 155.0, 67.0, "Hybrid III 5th female, in position")


@dataclass(frozen=True)
class NkmIntercepts:
    """Critical intercepts of the Nkm criterion (all positive magnitudes).

    Attributes:
        shear_anterior: Fint for Fx ≥ 0 ("anterior" shear in Schmitt's labels), N.
        shear_posterior: Fint for Fx < 0 ("posterior" shear), N.
        flexion: Mint in flexion, N·m.
        extension: Mint in extension, N·m.
    """

    shear_anterior: float
    shear_posterior: float
    flexion: float
    extension: float

    def __post_init__(self) -> None:
        for field in ("shear_anterior", "shear_posterior", "flexion", "extension"):
            v = getattr(self, field)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"intercepts.{field}: must be finite and > 0, got {v!r}")


# Schmitt et al. 2002: Fint = 845 N (both shear directions), Mint = 88.1 N·m flex, 47.5 N·m ext
NKM_SCHMITT2002 = NkmIntercepts(845.0, 845.0, 88.1, 47.5)


# ----------------------------------------------------------------------------- validation

_UNIFORM_RTOL = 1e-6  # allowed relative spread of the time step


def _time(t: ArrayLike, name: str = "t") -> np.ndarray:
    """Return `t` as a float64 1-D array after checking it is finite, increasing, uniform."""
    try:
        arr = np.asarray(t, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be converted to a float array ({exc})") from None
    if arr.ndim != 1:
        raise ValueError(f"{name}: must be 1-D, got shape {arr.shape}")
    if arr.size < 2:
        raise ValueError(f"{name}: needs at least 2 samples, got {arr.size}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name}: non-finite value {arr[bad[0]]!r} at index {bad[0]}")
    d = np.diff(arr)
    bad = np.flatnonzero(d <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{name}: not monotonically increasing at index {i + 1} "
            f"({name}[{i}]={arr[i]!r}, {name}[{i + 1}]={arr[i + 1]!r})"
        )
    dt = (arr[-1] - arr[0]) / (arr.size - 1)
    spread = float(np.max(np.abs(d - dt)))
    if spread > _UNIFORM_RTOL * dt:
        raise ValueError(
            f"{name}: not uniformly sampled (step varies from {d.min()!r} to {d.max()!r} s; "
            f"mean {dt!r} s)"
        )
    return arr


def _signal(x: ArrayLike, name: str, n: int, ndim: int = 1) -> np.ndarray:
    """Return `x` as a float64 array of length `n` (first axis) after checking it is finite."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be converted to a float array ({exc})") from None
    if arr.ndim == 0 or arr.ndim > ndim:
        allowed = "1-D" if ndim == 1 else f"1-D to {ndim}-D"
        raise ValueError(f"{name}: must be {allowed}, got shape {arr.shape}")
    if arr.shape[0] != n:
        raise ValueError(f"{name}: length {arr.shape[0]} differs from t ({n} samples)")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        idx = tuple(int(i) for i in bad[0])
        where = idx[0] if len(idx) == 1 else idx
        raise ValueError(f"{name}: non-finite value {arr[idx]!r} at index {where}")
    return arr


def _dt(t: np.ndarray) -> float:
    """Uniform time step of a validated time vector, s."""
    return float((t[-1] - t[0]) / (t.size - 1))


def _cumtrapz(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Cumulative trapezoidal integral of x over t, starting at 0 at t[0]."""
    out = np.empty_like(x)
    out[0] = 0.0
    np.cumsum(0.5 * (x[1:] + x[:-1]) * np.diff(t), out=out[1:])
    return out


def _peak(t: np.ndarray, series: np.ndarray) -> tuple[float, float]:
    """(max value, time of its first occurrence) of a series."""
    i = int(np.argmax(series))
    return float(series[i]), float(t[i])


# ----------------------------------------------------------------------------- HIC


def hic(t: ArrayLike, a_res: ArrayLike, window: float) -> tuple[float, float, float]:
    """Head Injury Criterion over all windows of length ≤ `window`.

    HIC = max over t1 < t2, t2 − t1 ≤ window, of (t2 − t1)·[∫_{t1}^{t2} a dt / (t2 − t1)]^2.5,
    with a in g and t in s. The maximisation is exact over all pairs of samples: the integral
    is the cumulative trapezoidal integral of the sampled signal, so between two samples the
    signal is taken as linear. Cost O(n·w) with w = window/dt, vectorised over n.

    The signal is used as given: filter it (CFC 1000) beforehand, or call `head_criteria`.
    Windows whose integral is ≤ 0 (possible only if a_res has negative samples) are skipped.

    Args:
        t: time, s, strictly increasing and uniform.
        a_res: head-CG resultant acceleration, m/s² (converted to g with G0 = 9.80665 m/s²).
        window: largest window t2 − t1, s (0.015 for HIC15, 0.036 for HIC36).

    Returns:
        (HIC, t1, t2): HIC (dimensionless by convention, g^2.5·s) and the window ends, s.
        A record with no positive integral gives (0.0, t[0], t[0]).
    """
    tt = _time(t)
    a = _signal(a_res, "a_res", tt.size)
    window = float(window)
    if not (math.isfinite(window) and window > 0.0):
        raise ValueError(f"window: must be finite and > 0 s, got {window!r}")
    dt = _dt(tt)
    kmax = int(math.floor(window / dt + 1e-6))  # samples per window; 1e-6 absorbs round-off
    if kmax < 1:
        raise ValueError(f"window: {window!r} s is shorter than the sample step {dt!r} s")
    kmax = min(kmax, tt.size - 1)

    integral = _cumtrapz(tt, a / G0)  # ∫ a dt in g·s
    best, i1, i2 = 0.0, 0, 0
    for k in range(1, kmax + 1):
        dint = integral[k:] - integral[:-k]
        span = tt[k:] - tt[:-k]
        # 49 CFR 571.208 S6.2: HIC = (t2 − t1)·[1/(t2 − t1)·∫a dt]^2.5
        val = span * (np.maximum(dint, 0.0) / span) ** 2.5
        j = int(np.argmax(val))
        if val[j] > best:
            best, i1, i2 = float(val[j]), j, j + k
    return best, float(tt[i1]), float(tt[i2])


def hic15(t: ArrayLike, a_res: ArrayLike) -> tuple[float, float, float]:
    """HIC with windows ≤ 15 ms (49 CFR 571.208 S6.2); see `hic`. Returns (HIC15, t1, t2)."""
    return hic(t, a_res, 0.015)


def hic36(t: ArrayLike, a_res: ArrayLike) -> tuple[float, float, float]:
    """HIC with windows ≤ 36 ms (49 CFR 571.208, 36 ms rule); see `hic`. Returns (HIC36, t1, t2)."""
    return hic(t, a_res, 0.036)


# ----------------------------------------------------------------------------- Nij


def my_at_oc(my: ArrayLike, fx: ArrayLike, e: float = E_OC_H3) -> np.ndarray:
    """Transfer a load-cell moment to the occipital condyle: My_oc = My − e·Fx.

    For Hybrid III-style upper-neck load cells, whose measuring point lies e below the OC.
    The headneck model reports its upper-neck moment directly at the occipital condyle, so
    its outputs need no correction; this helper is for load-cell (test) data only.

    Args:
        my: load-cell moment about y, N·m (flexion positive).
        fx: load-cell shear force, N (SAE J211 sign convention).
        e: distance from the load cell's sensing axis to the OC axis, m (0.01778 m for the
            Hybrid III 50th male and 5th female upper-neck load cells).

    Returns:
        My at the occipital condyle, N·m (float64 array).
    """
    m = _signal(my, "my", np.size(my))
    f = _signal(fx, "fx", m.size)
    e = float(e)
    if not math.isfinite(e):
        raise ValueError(f"e: must be finite, got {e!r}")
    # Eppinger et al. 2000 (NHTSA Nij supplement), SAE J1727: My_oc = My − D·Fx, D = 0.01778 m
    return m - e * f


def nij_series(
    fz: ArrayLike, my_oc: ArrayLike, intercepts: NijIntercepts = H3_50M
) -> dict[str, np.ndarray]:
    """Time series of the four Nij modes.

    At each sample exactly one mode is active (tension for Fz ≥ 0, flexion for My ≥ 0) and
    holds |Fz|/Fzc + |My|/Myc with the intercepts of that quadrant; the other three are 0.

    Args:
        fz: upper-neck axial force at the OC, N, tension positive.
        my_oc: moment about y at the OC, N·m, flexion positive.
        intercepts: critical values (default Hybrid III 50th male in position).

    Returns:
        dict with float64 arrays "Ntf", "Nte", "Ncf", "Nce" (dimensionless).
    """
    f = _signal(fz, "fz", np.size(fz))
    m = _signal(my_oc, "my_oc", f.size)
    if not isinstance(intercepts, NijIntercepts):
        raise ValueError("intercepts: must be a NijIntercepts instance")
    tension = f >= 0.0
    flexion = m >= 0.0
    # Eppinger et al. 2000: Nij = Fz/Fzc + My/Myc, Fzc and Myc chosen by the signs of Fz, My
    n_all = np.where(tension, f / intercepts.tension, -f / intercepts.compression) + np.where(
        flexion, m / intercepts.flexion, -m / intercepts.extension
    )
    zero = np.zeros_like(n_all)
    return {
        "Ntf": np.where(tension & flexion, n_all, zero),
        "Nte": np.where(tension & ~flexion, n_all, zero),
        "Ncf": np.where(~tension & flexion, n_all, zero),
        "Nce": np.where(~tension & ~flexion, n_all, zero),
    }


def nij(
    t: ArrayLike, fz: ArrayLike, my_oc: ArrayLike, intercepts: NijIntercepts = H3_50M
) -> dict[str, float]:
    """Neck injury predictor Nij (Eppinger et al. 2000; 49 CFR 571.208 S6.6).

    Args:
        t: time, s, strictly increasing and uniform.
        fz: upper-neck axial force at the OC, N, tension positive (filter CFC 600 first).
        my_oc: moment at the occipital condyle, N·m, flexion positive (CFC 600). For load-cell
            data convert with `my_at_oc` first; headneck model outputs are already at the OC.
        intercepts: `H3_50M` (default: 6806 N, 6160 N, 310 N·m, 135 N·m) or `H3_05F`.

    Returns:
        {"Ntf", "Ntf_time", "Nte", "Nte_time", "Ncf", "Ncf_time", "Nce", "Nce_time",
        "Nij", "Nij_time"}: the maximum over time of each mode and the overall maximum,
        dimensionless, with the time (s) of the first occurrence. A mode that never occurs has
        the value 0.0 (its series is identically zero) and time t[0].
    """
    tt = _time(t)
    f = _signal(fz, "fz", tt.size)
    m = _signal(my_oc, "my_oc", tt.size)
    series = nij_series(f, m, intercepts)
    out: dict[str, float] = {}
    for key, s in series.items():
        out[key], out[key + "_time"] = _peak(tt, s)
    total = series["Ntf"] + series["Nte"] + series["Ncf"] + series["Nce"]  # one nonzero each
    out["Nij"], out["Nij_time"] = _peak(tt, total)
    return out


# ----------------------------------------------------------------------------- NIC


def nic_series(t: ArrayLike, ax_t1: ArrayLike, ax_head: ArrayLike) -> np.ndarray:
    """Time series of NIC = 0.2 m·a_rel + v_rel², m²/s² (Boström et al. 1996).

    a_rel = a_x,T1 − a_x,head, v_rel = ∫ a_rel dt from t[0] (trapezoidal, v_rel(t[0]) = 0).

    Args:
        t: time, s, strictly increasing and uniform.
        ax_t1: T1 x-acceleration (anterior positive), m/s².
        ax_head: head-CG x-acceleration in the same direction, m/s².
    """
    tt = _time(t)
    a1 = _signal(ax_t1, "ax_t1", tt.size)
    ah = _signal(ax_head, "ax_head", tt.size)
    a_rel = a1 - ah  # Boström et al. 1996: a_rel = a_x^T1 − a_x^head
    v_rel = _cumtrapz(tt, a_rel)  # Boström et al. 1996: v_rel = ∫ a_rel dt
    return 0.2 * a_rel + v_rel**2  # Boström et al. 1996: NIC = 0.2·a_rel + v_rel² (0.2 in m)


def nic(
    t: ArrayLike, ax_t1: ArrayLike, ax_head: ArrayLike, t_end: float | None = None
) -> tuple[float, float]:
    """Neck Injury Criterion NICmax (Boström et al. 1996), threshold 15 m²/s².

    Args:
        t: time, s, strictly increasing and uniform.
        ax_t1: T1 x-acceleration, m/s² (filter CFC 60 first, or use `whiplash_criteria`).
        ax_head: head-CG x-acceleration, m/s² (CFC 60).
        t_end: end of head-restraint contact, s; the maximum is taken over t ≤ t_end. None
            (default) takes the whole record; a t_end after the record also does.

    Returns:
        (NICmax in m²/s², time of the maximum in s).
    """
    tt = _time(t)
    series = nic_series(tt, ax_t1, ax_head)
    if t_end is not None:
        te = float(t_end)
        if not math.isfinite(te):
            raise ValueError(f"t_end: must be finite or None, got {t_end!r}")
        if te < tt[0]:
            raise ValueError(f"t_end: {te!r} s is before the first sample t[0] = {tt[0]!r} s")
        n_use = int(np.searchsorted(tt, te + 1e-9 * _dt(tt), side="right"))
        tt, series = tt[:n_use], series[:n_use]
    return _peak(tt, series)


# ----------------------------------------------------------------------------- Nkm


def nkm_series(
    fx: ArrayLike, my: ArrayLike, intercepts: NkmIntercepts = NKM_SCHMITT2002
) -> dict[str, np.ndarray]:
    """Time series of the four Nkm combinations (Schmitt et al. 2002).

    Nkm = |Fx|/Fint + |My|/Mint with the intercepts of the active quadrant; at each sample
    exactly one combination is active, the others are 0. Labels: f/e = flexion (My ≥ 0) /
    extension (My < 0); a/p = "anterior" (Fx ≥ 0) / "posterior" (Fx < 0) shear, i.e. the
    label follows the sign of Fx in the caller's SAE J211 channel convention. With the default
    intercepts both shear directions use 845 N, so only the labels depend on this mapping.

    Args:
        fx: upper-neck shear force at the OC, N.
        my: moment at the OC, N·m, flexion positive.
        intercepts: default `NKM_SCHMITT2002` (845 N, 845 N, 88.1 N·m, 47.5 N·m).

    Returns:
        dict with float64 arrays "Nfa", "Nea", "Nfp", "Nep" (dimensionless).
    """
    f = _signal(fx, "fx", np.size(fx))
    m = _signal(my, "my", f.size)
    if not isinstance(intercepts, NkmIntercepts):
        raise ValueError("intercepts: must be a NkmIntercepts instance")
    anterior = f >= 0.0
    flexion = m >= 0.0
    # Schmitt et al. 2002: Nkm = Fx/Fint + My/Mint, intercepts chosen by the signs of Fx, My
    n_all = np.where(
        anterior, f / intercepts.shear_anterior, -f / intercepts.shear_posterior
    ) + np.where(flexion, m / intercepts.flexion, -m / intercepts.extension)
    zero = np.zeros_like(n_all)
    return {
        "Nfa": np.where(flexion & anterior, n_all, zero),
        "Nea": np.where(~flexion & anterior, n_all, zero),
        "Nfp": np.where(flexion & ~anterior, n_all, zero),
        "Nep": np.where(~flexion & ~anterior, n_all, zero),
    }


def nkm(
    t: ArrayLike, fx: ArrayLike, my: ArrayLike, intercepts: NkmIntercepts = NKM_SCHMITT2002
) -> dict[str, float]:
    """Neck criterion Nkm (Schmitt et al. 2002), threshold 1.0.

    Args:
        t: time, s, strictly increasing and uniform.
        fx: upper-neck shear force at the OC, N (filter CFC 600 first); Fx ≥ 0 is labelled
            "anterior" (see `nkm_series`).
        my: moment at the OC, N·m, flexion positive (CFC 600).
        intercepts: default Fint 845 N, Mint 88.1 N·m (flexion), 47.5 N·m (extension).

    Returns:
        {"Nfa", "Nfa_time", "Nea", "Nea_time", "Nfp", "Nfp_time", "Nep", "Nep_time",
        "Nkm", "Nkm_time"}: the maximum of each combination and the overall maximum,
        dimensionless, with the time (s) of the first occurrence; a combination that never
        occurs has value 0.0 at time t[0].
    """
    tt = _time(t)
    f = _signal(fx, "fx", tt.size)
    m = _signal(my, "my", tt.size)
    series = nkm_series(f, m, intercepts)
    out: dict[str, float] = {}
    for key, s in series.items():
        out[key], out[key + "_time"] = _peak(tt, s)
    total = series["Nfa"] + series["Nea"] + series["Nfp"] + series["Nep"]
    out["Nkm"], out["Nkm_time"] = _peak(tt, total)
    return out


# ----------------------------------------------------------------------------- peaks


def neck_peaks(t: ArrayLike, fx: ArrayLike, fz: ArrayLike) -> dict[str, float]:
    """Peak upper-neck tension, compression and shear (49 CFR 571.208 S6.6(b) peak forces).

    Args:
        t: time, s, strictly increasing and uniform.
        fx: upper-neck shear force, N (filter CFC 600 first).
        fz: upper-neck axial force, N, tension positive (CFC 600).

    Returns:
        All magnitudes ≥ 0 in N, with the time (s) of the first occurrence:
        "Fz_tension_max" (max of Fz, 0 if never in tension), "Fz_compression_max" (max of −Fz),
        "Fx_shear_max" (max |Fx|), "Fx_positive_max" (max of Fx), "Fx_negative_max"
        (max of −Fx), each with a "<key>_time" entry; a load never present gives 0.0 at t[0].
    """
    tt = _time(t)
    x = _signal(fx, "fx", tt.size)
    z = _signal(fz, "fz", tt.size)
    out: dict[str, float] = {}
    for key, s in (
        ("Fz_tension_max", np.maximum(z, 0.0)),
        ("Fz_compression_max", np.maximum(-z, 0.0)),
        ("Fx_shear_max", np.abs(x)),
        ("Fx_positive_max", np.maximum(x, 0.0)),
        ("Fx_negative_max", np.maximum(-x, 0.0)),
    ):
        out[key], out[key + "_time"] = _peak(tt, s)
    return out


# ----------------------------------------------------------------------------- convenience


def _filtered(x: np.ndarray, dt: float, cfc: float, apply_cfc: bool) -> np.ndarray:
    """x filtered with SAE J211 CFC `cfc` (column-wise for 2-D x), or x itself."""
    if not apply_cfc:
        return x
    if x.ndim == 1:
        return np.asarray(cfc_filter(x, dt, cfc), dtype=np.float64)
    return np.column_stack(
        [np.asarray(cfc_filter(x[:, j], dt, cfc), dtype=np.float64) for j in range(x.shape[1])]
    )


def head_criteria(t: ArrayLike, a_res: ArrayLike, *, apply_cfc: bool = True) -> dict[str, float]:
    """HIC15, HIC36 and peak resultant acceleration of the head CG, after CFC 1000.

    Args:
        t: time, s, strictly increasing and uniform.
        a_res: head-CG acceleration, m/s². Either the resultant (1-D, filtered as it is) or the
            components as a 2-D array of shape (n, k) with one column per axis: then each
            component is filtered and the resultant formed afterwards, the order SAE J211 and
            49 CFR 571.208 prescribe (preferred).
        apply_cfc: False skips the CFC 1000 filter (e.g. for already filtered data).

    Returns:
        {"HIC15", "HIC15_t1", "HIC15_t2", "HIC36", "HIC36_t1", "HIC36_t2",
        "a_res_max" (m/s²), "a_res_max_g" (g), "a_res_max_time" (s)}.
    """
    tt = _time(t)
    a = _signal(a_res, "a_res", tt.size, ndim=2)
    a = _filtered(a, _dt(tt), CFC_HIC, apply_cfc)
    if a.ndim == 2:
        a = np.sqrt(np.sum(a * a, axis=1))
    out: dict[str, float] = {}
    for name, window in (("HIC15", 0.015), ("HIC36", 0.036)):
        value, t1, t2 = hic(tt, a, window)
        out[name], out[name + "_t1"], out[name + "_t2"] = value, t1, t2
    peak, t_peak = _peak(tt, a)
    out["a_res_max"] = peak
    out["a_res_max_g"] = peak / G0
    out["a_res_max_time"] = t_peak
    return out


def neck_criteria(
    t: ArrayLike,
    fx: ArrayLike,
    fz: ArrayLike,
    my: ArrayLike,
    *,
    intercepts: NijIntercepts = H3_50M,
    nkm_intercepts: NkmIntercepts = NKM_SCHMITT2002,
    apply_cfc: bool = True,
) -> dict[str, float]:
    """Nij, Nkm and peak upper-neck forces from OC loads, after CFC 600 on Fx, Fz and My.

    Args:
        t: time, s, strictly increasing and uniform.
        fx: upper-neck shear force at the OC, N.
        fz: upper-neck axial force at the OC, N, tension positive.
        my: moment at the OC, N·m, flexion positive (headneck outputs are already at the OC;
            for load-cell data pass `my_at_oc(my, fx)`).
        intercepts: Nij intercepts (default `H3_50M`).
        nkm_intercepts: Nkm intercepts (default `NKM_SCHMITT2002`).
        apply_cfc: False skips the CFC 600 filter.

    Returns:
        The union of `nij` keys ("Nij", "Nij_time", "Ntf", "Ntf_time", "Nte", ..., "Nce_time"),
        `nkm` keys ("Nkm", "Nkm_time", "Nfa", ..., "Nep_time") and `neck_peaks` keys
        ("Fz_tension_max", "Fz_compression_max", "Fx_shear_max", "Fx_positive_max",
        "Fx_negative_max" and their "_time"s).
    """
    tt = _time(t)
    dt = _dt(tt)
    x = _filtered(_signal(fx, "fx", tt.size), dt, CFC_NECK, apply_cfc)
    z = _filtered(_signal(fz, "fz", tt.size), dt, CFC_NECK, apply_cfc)
    m = _filtered(_signal(my, "my", tt.size), dt, CFC_NECK, apply_cfc)
    out: dict[str, float] = {}
    out.update(nij(tt, z, m, intercepts))
    out.update(nkm(tt, x, m, nkm_intercepts))
    out.update(neck_peaks(tt, x, z))
    return out


def whiplash_criteria(
    t: ArrayLike,
    ax_t1: ArrayLike,
    ax_head: ArrayLike,
    fx: ArrayLike,
    my: ArrayLike,
    *,
    t_end: float | None = None,
    nkm_intercepts: NkmIntercepts = NKM_SCHMITT2002,
    apply_cfc: bool = True,
) -> dict[str, float]:
    """Rear-impact criteria: NIC (CFC 60 on both accelerations) and Nkm (CFC 600 on Fx, My).

    Args:
        t: time, s, strictly increasing and uniform.
        ax_t1: T1 x-acceleration, m/s².
        ax_head: head-CG x-acceleration, m/s².
        fx: upper-neck shear force at the OC, N.
        my: moment at the OC, N·m, flexion positive.
        t_end: end of head-restraint contact, s, limiting the NIC maximum (None: whole record).
            Nkm is evaluated over the whole record.
        nkm_intercepts: Nkm intercepts (default `NKM_SCHMITT2002`).
        apply_cfc: False skips all filtering.

    Returns:
        {"NIC" (m²/s²), "NIC_time" (s)} plus the `nkm` keys ("Nkm", "Nkm_time", "Nfa", ...).
    """
    tt = _time(t)
    dt = _dt(tt)
    a1 = _filtered(_signal(ax_t1, "ax_t1", tt.size), dt, CFC_NIC, apply_cfc)
    ah = _filtered(_signal(ax_head, "ax_head", tt.size), dt, CFC_NIC, apply_cfc)
    x = _filtered(_signal(fx, "fx", tt.size), dt, CFC_NECK, apply_cfc)
    m = _filtered(_signal(my, "my", tt.size), dt, CFC_NECK, apply_cfc)
    value, t_max = nic(tt, a1, ah, t_end)
    out: dict[str, float] = {"NIC": value, "NIC_time": t_max}
    out.update(nkm(tt, x, m, nkm_intercepts))
    return out
