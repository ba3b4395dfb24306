"""The NBDL 15 g volunteers against a parameter set: per subject the peaks and their times, the
ISO/TS 18571 ratings, the rebound through 300 ms and the per-level range of motion, each checked
against its target (docs/validation.md section 2). SI in, display units out."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..analysis import tissue
from ..mechanics.model import Model
from ..scenarios import NBDL_PREFIX, get_scenario
from ..mechanics.simulator import Result, SimulationError
from .cases import NBDLComparison, compare_nbdl, nbdl_traces, run_scenario
from .metrics import ISO18571Rating, iso18571
from .targets import (DEG, ISO_CHANNELS, ISO_REPORTED, NRMS_WINDOW, ROM, ROM_FACTOR, TARGET_ISO)

REBOUND_WINDOW = (0.150, 0.300)   # s: after the peak, to the end of the records
REBOUND_MARGIN = 5.0              # deg below the lowest subject's extension that still counts


def rom_ratios(result, prefix: str = "") -> dict[str, float]:
    """Per level: the largest |angle| over a run (from its start; output ``<prefix>angle.<level>``)
    over ROM_FACTOR x the level's published flexion-extension arc (targets.ROM); > 1 is outside."""
    out = {}
    for lv, (arc, _, _) in ROM.items():
        key = f"{prefix}angle.{lv}"
        if key in result.names:
            a = result[key] - result[key][0]
            out[lv] = float(np.max(np.abs(a)) * DEG / (ROM_FACTOR * arc))
    return out


@dataclass
class SubjectRun:
    """One subject run with one parameter set."""
    subject: str
    result: Result
    comparison: NBDLComparison
    iso: dict[str, ISO18571Rating] = field(default_factory=dict)
    error: str = ""

    def rom_excess(self) -> dict[str, float]:
        """Largest |angle| per level over the run divided by ROM_FACTOR x the published arc."""
        return rom_ratios(self.result)

    def rebound(self) -> tuple[float, float]:
        """Least head rotation relative to T1 (deg) in the rebound window: model, subject."""
        tr = nbdl_traces(self.result, self.comparison_subject)["rot"]
        tm, ym, ts, ys = tr
        wm = (tm >= REBOUND_WINDOW[0]) & (tm <= REBOUND_WINDOW[1])
        ws = (ts >= REBOUND_WINDOW[0]) & (ts <= REBOUND_WINDOW[1])
        return float(ym[wm].min() * DEG), float(ys[ws].min() * DEG)

    comparison_subject: object = None


def run_subjects(model: Model, subjects, data_dir=None, iso: bool = True,
                 **scenario_params) -> list[SubjectRun]:
    """Every subject with one model; a run that ends early keeps its part and its error."""
    out = []
    for sid in subjects:
        sc = get_scenario(f"{NBDL_PREFIX}{sid}", data_dir, **scenario_params)
        err = ""
        try:
            r = run_scenario(model, sc, detail=False)
        except SimulationError as e:
            if not hasattr(e, "partial"):
                raise
            r, err = e.partial, str(e)
        run = SubjectRun(sid, r, compare_nbdl(r, sc.reference), error=err,
                         comparison_subject=sc.reference)
        if iso and not err:
            tr = nbdl_traces(r, sc.reference)
            run.iso = {k: iso18571(*tr[k], window=NRMS_WINDOW) for k in ISO_CHANNELS + ISO_REPORTED}
        out.append(run)
    return out


def targets(run: SubjectRun, lowest_subject_extension: float) -> list[tuple[str, bool, str]]:
    """The issue's targets for one subject: (target, met, the numbers)."""
    rows = [(name, ok, f"{err * 100:+.0f} %" if unit == "%" else f"{err * 1e3:+.0f} ms")
            for name, ok, err, _, unit in run.comparison.targets()]
    for k in ISO_CHANNELS:
        if k in run.iso:
            r = run.iso[k]
            rows.append((f"ISO/TS 18571 {k} ≥ {TARGET_ISO}", r.overall >= TARGET_ISO, f"{r.overall:.2f} ({r.grade})"))
    m, s = run.rebound()
    rows.append(("rebound: no extension beyond the subjects' (150-300 ms)",
                 m >= lowest_subject_extension - REBOUND_MARGIN, f"{m:.0f}° (subject {s:.0f}°)"))
    ex = run.rom_excess()
    worst = max(ex, key=ex.get)
    rows.append((f"every level within {ROM_FACTOR:g} × its published range", ex[worst] <= 1.0,
                 f"worst {worst.replace('_', '-')} at {ex[worst]:.2f} of the bound"))
    return rows


def peak_row(run: SubjectRun) -> list[str]:
    """Subject, model / subject peaks of rotation (deg, ms) and acceleration (g), rebound."""
    q = run.comparison.quantities
    r, a = q["rot"], q["ares"]
    m, s = run.rebound()
    return [run.subject, f"{r.model_peak:.0f} / {r.subject_peak:.0f}",
            f"{r.model_time * 1e3:.0f} / {r.subject_time * 1e3:.0f}",
            f"{a.model_peak:.0f} / {a.subject_peak:.0f}", f"{m:.0f} / {s:.0f}",
            *(f"{run.iso[k].overall:.2f}" if k in run.iso else "—" for k in ISO_CHANNELS + ISO_REPORTED)]


def peak_header() -> list[str]:
    return (["subject", "rotation rel. T1 peak, model / subject (deg)", "its time (ms)",
             "head resultant acceleration peak (g)", "least rotation 150-300 ms (deg)"]
            + [f"ISO 18571 {k}" for k in ISO_CHANNELS + ISO_REPORTED])


def lowest_extension(runs: list[SubjectRun]) -> float:
    """The most extended any subject gets in the rebound window (deg)."""
    return min(r.rebound()[1] for r in runs)


def contacts_summary(run: SubjectRun) -> str:
    """The contact pairs that carried load in a run, largest first."""
    c = sorted(tissue.contacts(run.result, ("facet", "endplate", "posterior_stop", "chin_chest")),
               key=lambda x: -x.peak_force)
    return ", ".join(f"{x.name} {x.peak_force:.0f} N" for x in c[:4])
