"""Tissue loads of a recorded run (analysis layer): per-element stress histories against the
paper's 0.5 MPa damage limit, disk and neck section loads, facet contacts, spinal-cord strain and
intervertebral angles.

Everything here reads a :class:`~headneck.analysis.report.Result`; the per-element helpers need a run
with ``detail=True`` (outputs ``ligament.<name>.{force,stress,strain}`` and
``muscle.<name>.{force,stress,strain}``), the others work on any run. SI units in and out
(s, N, N·m, Pa, rad, strain 1).

- Element stress is the element tension over its area, T/A (for muscles the dashpot force is
  included, as in the paper's Fig. 17). Reber & Goldsmith (1979) take 0.5 MPa, the upper limit
  to which their rubber ligament replicas and excised muscles were tested, as the stress beyond
  which soft tissue "should not be loaded without serious potential for injury":
  :data:`DAMAGE_STRESS`.
- :func:`time_above` integrates the time a sampled signal spends above a limit, with the
  crossing instants interpolated linearly between samples (exact for a piecewise-linear signal).
- Spinal-cord strain is the strain of the posterior longitudinal ligament of the level
  (``cord.<level>.strain``, the paper's hypothesis); the model has no PLL between C1 and the
  head, where the tectorial membrane (``ligament.TM.C0_C2``, the cranial continuation of the PLL)
  is the nearest equivalent: :func:`cord_strains` reports it as ``C0_C2`` when present.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

#: The paper's soft-tissue damage limit, Pa (Reber & Goldsmith 1979, p. 220).
DAMAGE_STRESS: float = 0.5e6

#: Element kinds with per-element outputs (detail=True).
ELEMENT_KINDS: tuple[str, ...] = ("ligament", "muscle")

#: Ligament used as the spinal-cord proxy above C1 (no PLL there), reported as level "C0_C2".
CORD_PROXY_ABOVE_C1: str = "TM.C0_C2"


def time_above(t: Sequence[float], x: Sequence[float], limit: float) -> float:
    """Time (s) during which x(t) > limit, the crossings interpolated linearly between samples.

    t strictly increasing (s); x the same length. A sample exactly at the limit counts as not
    above it."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise ValueError(f"t and x must be 1-D of the same length, got {t.shape} and {x.shape}")
    if t.size < 2:
        return 0.0
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError("t must be strictly increasing")
    a, b = x[:-1] - limit, x[1:] - limit
    both = (a > 0) & (b > 0)
    cross = (a > 0) != (b > 0)
    total = float(np.sum(dt[both]))
    if np.any(cross):
        hi = np.maximum(a[cross], b[cross])            # the part above the limit
        frac = hi / np.abs(b[cross] - a[cross])
        total += float(np.sum(frac * dt[cross]))
    return total


def intervals_above(t: Sequence[float], x: Sequence[float], limit: float) -> list[tuple[float, float]]:
    """The [start, end] intervals (s) with x > limit, crossings interpolated linearly."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float) - limit
    out: list[tuple[float, float]] = []
    start = float(t[0]) if x[0] > 0 else None
    for i in range(len(t) - 1):
        a, b = x[i], x[i + 1]
        if (a > 0) == (b > 0):
            continue
        tc = float(t[i] + (t[i + 1] - t[i]) * (-a) / (b - a))
        if b > 0:
            start = tc
        else:
            out.append((start, tc))
            start = None
    if start is not None:
        out.append((start, float(t[-1])))
    return out


# ------------------------------------------------------------------------------------------
# per element (detail=True)
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ElementLoad:
    """Summary of one ligament or muscle element's history (SI)."""
    kind: str                 # "ligament" | "muscle"
    name: str                 # element name, e.g. "SSL.C6_C7"
    peak_stress: float        # Pa (T/A)
    t_peak_stress: float      # s
    strain_at_peak: float     # strain at the time of the peak stress
    peak_strain: float
    t_peak_strain: float      # s
    peak_force: float         # N
    time_above: float         # s above the limit
    first_above: float        # s, first crossing of the limit (nan if never)
    limit: float              # Pa, the limit used

    @property
    def output(self) -> str:
        """Output-name prefix, e.g. "ligament.SSL.C6_C7"."""
        return f"{self.kind}.{self.name}"

    @property
    def ratio(self) -> float:
        """Peak stress over the limit."""
        return self.peak_stress / self.limit


def element_names(result, kind: str) -> list[str]:
    """Names of the elements of a kind with per-element outputs in result (detail=True)."""
    pre, suf = f"{kind}.", ".stress"
    names = [n[len(pre):-len(suf)] for n in result.names if n.startswith(pre) and n.endswith(suf)]
    return names


def _require_detail(result, kinds: Sequence[str]) -> None:
    if not any(element_names(result, k) for k in kinds):
        raise ValueError("the result has no per-element outputs (ligament.<name>.stress ...): "
                         "run simulate(..., detail=True)")


def element_load(result, kind: str, name: str, limit: float = DAMAGE_STRESS) -> ElementLoad:
    """Summary of one element (kind "ligament" or "muscle", name as in the output names)."""
    t = result.time
    s = result[f"{kind}.{name}.stress"]
    e = result[f"{kind}.{name}.strain"]
    f = result[f"{kind}.{name}.force"]
    i = int(np.argmax(s))
    j = int(np.argmax(e))
    iv = intervals_above(t, s, limit)
    return ElementLoad(kind, name, float(s[i]), float(t[i]), float(e[i]), float(e[j]),
                       float(t[j]), float(np.max(f)), time_above(t, s, limit),
                       iv[0][0] if iv else float("nan"), float(limit))


def element_loads(result, limit: float = DAMAGE_STRESS,
                  kinds: Sequence[str] = ELEMENT_KINDS) -> list[ElementLoad]:
    """Every ligament and muscle element of a detail=True result, largest peak stress first."""
    _require_detail(result, kinds)
    out = [element_load(result, k, nm, limit) for k in kinds for nm in element_names(result, k)]
    return sorted(out, key=lambda r: -r.peak_stress)


def exceeding(result, limit: float = DAMAGE_STRESS,
              kinds: Sequence[str] = ELEMENT_KINDS) -> list[ElementLoad]:
    """The elements whose stress exceeds the limit at some time, longest time above first."""
    return sorted((r for r in element_loads(result, limit, kinds) if r.peak_stress > limit),
                  key=lambda r: (-r.time_above, -r.peak_stress))


def most_loaded(result, kind: str, n: int = 2, limit: float = DAMAGE_STRESS) -> list[ElementLoad]:
    """The n elements of a kind with the largest peak stress."""
    return element_loads(result, limit, (kind,))[:n]


# ------------------------------------------------------------------------------------------
# per level
# ------------------------------------------------------------------------------------------
def level_series(result, prefix: str, field: str | None = None) -> dict[str, np.ndarray]:
    """{level: history} of the outputs ``<prefix>.<level>.<field>`` (or ``<prefix>.<level>``
    when field is None), in output order. E.g. ("disk", "axial"), ("cord", "strain"),
    ("facet", "force"), ("angle", None)."""
    out = {}
    pre = prefix + "."
    for n in result.names:
        if not n.startswith(pre):
            continue
        rest = n[len(pre):]
        if field is None:
            if "." not in rest:
                out[rest] = result[n]
        elif rest.endswith("." + field) and rest.count(".") == 1:
            out[rest[:-len(field) - 1]] = result[n]
    return out


def disk_loads(result) -> dict[str, dict[str, np.ndarray]]:
    """{level: {"axial", "shear", "moment"}} disk-frame section loads (N, N, N·m; axial tension +,
    moment flexion +; see headneck.mechanics.outputs)."""
    out: dict[str, dict[str, np.ndarray]] = {}
    for fld in ("axial", "shear", "moment"):
        for lv, v in level_series(result, "disk", fld).items():
            out.setdefault(lv, {})[fld] = v
    return out


def neck_loads(result) -> dict[str, dict[str, np.ndarray]]:
    """{"upper": {"Fx", "Fz", "My"}, "lower": {...}} SAE J211 section loads (N, N·m)."""
    return {cut: {k: result[f"neck.{cut}.{k}"] for k in ("Fx", "Fz", "My")
                  if f"neck.{cut}.{k}" in result.names}
            for cut in ("upper", "lower")}


@dataclass(frozen=True)
class ContactSummary:
    """One contact pair (facet or endplate) over a run."""
    name: str             # output prefix, e.g. "facet.C4_C5"
    peak_force: float     # N
    t_peak: float         # s
    contact_time: float   # s in contact
    first_contact: float  # s (nan if never)


def contacts(result, prefixes: Sequence[str] = ("facet", "endplate")) -> list[ContactSummary]:
    """Every contact pair (``<prefix>.<level>.force`` / ``.contact`` outputs)."""
    t = result.time
    out = []
    for pre in prefixes:
        forces = level_series(result, pre, "force")
        flags = level_series(result, pre, "contact")
        for lv, f in forces.items():
            c = flags.get(lv, (f > 0).astype(float))
            i = int(np.argmax(f))
            on = np.flatnonzero(c > 0.5)
            out.append(ContactSummary(f"{pre}.{lv}", float(f[i]), float(t[i]),
                                      float(np.sum(np.diff(t)[c[:-1] > 0.5])) if t.size > 1 else 0.0,
                                      float(t[on[0]]) if on.size else float("nan")))
    return out


def cord_strains(result) -> dict[str, np.ndarray]:
    """{level: spinal-cord strain} = PLL strain per level (``cord.<level>.strain``); above C1,
    where the model has no PLL, the tectorial membrane's strain as level "C0_C2" if the result
    has per-element outputs."""
    out = level_series(result, "cord", "strain")
    proxy = f"ligament.{CORD_PROXY_ABOVE_C1}.strain"
    if proxy in result.names:
        out["C0_C2"] = result[proxy]
    return out


def angles(result) -> dict[str, np.ndarray]:
    """{level: intervertebral angle} (rad, upper minus lower segment rotation, flexion +)."""
    return level_series(result, "angle")


def peak(t: Sequence[float], x: Sequence[float], mode: str = "max") -> tuple[float, float]:
    """(value, time) of the maximum ("max"), minimum ("min") or largest magnitude ("abs")."""
    x = np.asarray(x, dtype=float)
    i = {"max": np.argmax, "min": np.argmin}.get(mode, lambda v: np.argmax(np.abs(v)))(x)
    return float(x[i]), float(np.asarray(t)[i])


def value_at(t: Sequence[float], x: Sequence[float], time: float) -> float:
    """x at a time (linear interpolation)."""
    return float(np.interp(time, np.asarray(t, dtype=float), np.asarray(x, dtype=float)))
