"""The generated report (``headneck validate``): runs every case and writes validation.md with
its figures."""
from __future__ import annotations

import math
import re
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .. import __version__, nbdl
from ..analysis import tissue
from ..mechanics.model import Model, compile_model
from ..mechanics.outputs import OUTPUT_PATTERNS, output_pattern
from ..mechanics.params import load_parameters
from ..scenarios import NBDL_PREFIX, get_scenario
from ..mechanics.dynamics import G0
from ..mechanics.simulator import Result, Simulator
from .targets import COMMAND, CONVERGENCE_CASES, CONVERGENCE_OUTPUTS, CONVERGENCE_STEPS, DEG, FIG_DIR, NOTES_FILE, PAPER_CASES, RECORD_DT, REFERENCE_DURATION
from . import replica
from .cases import Convergence, NBDLComparison, convergence_study, energy_balance, run_scenario
from .figures import fig_cord, fig_disks, fig_elements, fig_energy, fig_nbdl, fig_run1, fig_run2, fig_run3_kinematics



# ==========================================================================================
# report
# ==========================================================================================
def notes_path(out_dir: str | Path) -> Path | None:
    """The hand-written notes: <out>/validation_notes.md, else the repository's
    docs/validation_notes.md (for runs into another folder), else None."""
    for p in (Path(out_dir) / NOTES_FILE, Path(__file__).resolve().parent.parent / "docs" / NOTES_FILE):
        if p.is_file():
            return p
    return None


def _f(x: float, nd: int = 3) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:.{nd}g}"


def _pct(x: float) -> str:
    return f"{x * 100:+.0f} %"


def _verdict(ok: bool, err: float, lim: float, unit: str) -> str:
    if unit == "%":
        e, l, over = f"{err * 100:+.0f} %", f"±{lim * 100:.0f} %", (abs(err) - lim) * 100
        extra = f"{over:.0f} points beyond" if not ok else "within"
    else:
        e, l, over = f"{err * 1e3:+.0f} ms", f"±{lim * 1e3:.0f} ms", (abs(err) - lim) * 1e3
        extra = f"{over:.0f} ms beyond" if not ok else "within"
    return f"{'PASS' if ok else 'MISS'} ({e}; limit {l}: {extra})"


@dataclass
class _Report:
    out: Path
    figs: Path
    lines: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)

    def w(self, *lines: str) -> None:
        self.lines.extend(lines)

    def table(self, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
        self.w("| " + " | ".join(header) + " |", "|" + "---|" * len(header))
        for r in rows:
            self.w("| " + " | ".join(str(c) for c in r) + " |")
        self.w("")

    def fig(self, path: Path, alt: str) -> None:
        self.files.append(path)
        self.w(f"![{alt}]({self.figs.name}/{path.name})", "")


def _paper_rows(model: Model, r1: Result | None, r2: Result | None) -> list[list[str]]:
    """Runs 1 and 2: every number (or statement) the paper reports beside the model's (Run 3:
    :func:`headneck.validation.replica.number_rows`)."""
    rows: list[list[str]] = []
    if r1 is not None:
        v, t = tissue.peak(r1.time, r1["c1.x"] - r1["c1.x"][0], "abs")
        a, ta = tissue.peak(r1.time, r1["head.a_res"], "max")
        rows += [["1", "C1 displacement (Fig. 8): model 'quite faithfully reproduces' Landkof's data",
                  "figure only, no number in the text",
                  f"peak C1 x {v * 1e3:.2f} mm at {t * 1e3:.1f} ms", "—"],
                 ["1", "head accelerations (Fig. 7)", "figure only (no test data)",
                  f"peak resultant {a / G0:.1f} g at {ta * 1e3:.1f} ms", "—"]]
    if r2 is not None:
        ax = r2["head.ax"]
        after = r2.time > 0.005 + 1e-9
        amin, tmin = tissue.peak(r2.time[after], ax[after], "min")
        vx, tv = tissue.peak(r2.time, r2["head.vx"], "max")
        rows += [["2", "acceleration reversal after the end of the impact (5 ms), Fig. 11",
                  "reversal predicted", f"head ax {'reverses' if amin < 0 else 'does not reverse'}: "
                  f"min {amin / G0:.0f} g at {tmin * 1e3:.1f} ms", "—"],
                 ["2", "head x velocity/displacement 'in much better agreement' with Huston's data",
                  "figure only", f"peak head vx {vx:.2f} m/s at {tv * 1e3:.1f} ms", "—"]]
    return rows


def _run3_tables(R: "_Report", runs: list) -> None:
    """Run 3 number by number for the element sets, then the targets for every variant tried."""
    sets = runs[:len(replica.SETS)]
    R.w("### Run 3: Ewing & Thomas (1972), 7.4 g sled deceleration, number by number", "",
        "`reber1979` uses the paper's element set only (docs/model.md section 6). Its optional "
        "groups are switched on one at a time beside it: without the chin-chest contact the head "
        "passes into the torso (row 3), which no element of the paper prevents. Ratios are "
        "model / paper. The cord-segment angle is the rotation of the C6-C7 posterior longitudinal "
        "ligament (the paper's cord) relative to C7, the other reading of the paper's "
        "'angular dislocation'.", "")
    for r in sets:
        if r.error:
            R.w(f"- {r.variant.label}: the run ended early: {r.error}", "")
    R.table(["quantity", "paper"] + [r.variant.label for r in sets], replica.number_rows(sets))
    R.w("#### Targets, and the variants tried", "",
        "The five targets of the replica (each within the stated tolerance of the paper's number); "
        "✓ met, ✗ missed, with the model's numbers. The variants change one thing each: the "
        "optional groups, the ligament areas (the paper says its replica's areas made the strains "
        "'too high by at least a factor of 2'), the other reading of the pulse's end time, and the "
        "previous reading of the dashpot unit.", "")
    rows = []
    for r in runs:
        tg = replica.targets(r)
        rows.append([r.variant.label + (" (ended early)" if r.error else "")]
                    + [("✓ " if ok else "✗ ") + txt for _, ok, txt in tg])
    R.table(["variant"] + [name for name, _, _ in replica.targets(runs[0])], rows)


def _section_nbdl(R: "_Report", figs: Path, model: Model, sets: Sequence[str], subjects,
                  data_dir, calibration: bool, notes, out: Path, log) -> list:
    """Section 2: every subject with every set; targets, ISO ratings, ROM, LOSO, T1 z choice.
    Returns the runs of the first set."""
    from . import volunteers as vol
    R.w("## 2. NBDL 15 g frontal", "",
        "Each subject of the data folder is run as `nbdl-15g-<subject>`: the subject's T1 motion "
        "drives the model's T1 (T2 and T3 ride rigidly with it), gravity is on and the run starts "
        "from the static equilibrium under it (docs/model.md section 11). Compared, 0-250 ms "
        "(headneck.validation.nbdl_traces): head rotation relative to T1 (`head_t1.theta` from its "
        "start against head_rot − t1_rot), head CG resultant acceleration, and head CG x and z "
        "displacement relative to T1 in the sled axes (the subject files' head_x and head_z as "
        "recorded: they are relative to T1 already, headneck.nbdl). ISO/TS 18571 ratings "
        "(objective-rating-metrics, both curves at 10 kHz on 0-250 ms; ≥ 0.80 is 'good'). The "
        "head-T1 x distance of the subject files keeps growing after about 200 ms while the "
        "head turns back (an integral of accelerations drifting), so its rating is reported, "
        "not targeted.", "")
    runs: dict[str, list] = {}
    models = {}
    for name in sets:
        log(f"validate: NBDL with {name}")
        models[name] = compile_model(load_parameters(name))
        runs[name] = vol.run_subjects(models[name], subjects, data_dir)
    low = vol.lowest_extension(runs[sets[0]])
    for name in sets:
        _nbdl_targets(R, name, runs[name], low)
    if calibration and "active" in sets:
        _nbdl_calibration(R, subjects, data_dir, log)
    _nbdl_overlays(R, figs, sets, subjects, data_dir, runs, models)
    _nbdl_t1_inputs(R, sets[0], subjects, data_dir, runs[sets[0]], models[sets[0]])
    _nbdl_notes(R, notes, out)
    return runs[sets[0]]


def _nbdl_targets(R: _Report, name: str, runs: list, low) -> None:
    """One parameter set's peaks against the subjects and its targets, subject by subject."""
    from . import volunteers as vol
    R.w(f"### Parameter set `{name}`", "")
    for r in runs:
        if r.error:
            R.w(f"- subject {r.subject}: the run ended early: {r.error}", "")
    R.table(vol.peak_header(), [vol.peak_row(r) for r in runs])
    tg = {r.subject: vol.targets(r, low) for r in runs}
    names = [t for t, _, _ in next(iter(tg.values()))]
    R.table(["target"] + [f"subject {s}" for s in tg],
            [[n] + [("✓ " if tg[s][i][1] else "✗ ") + tg[s][i][2] for s in tg]
             for i, n in enumerate(names)])
    met = sum(ok for rows in tg.values() for _, ok, _ in rows)
    R.w(f"Targets met with `{name}`: {met} of {sum(len(v) for v in tg.values())}.", "")


#: How each criterion of headneck.validation.calibration.CRITERIA chooses, in the report's words.
_CRITERION_TEXT = {"objective": "the least mean objective",
                   "targets": "the targets it meets first (all eight per subject), then the objective"}


def _nbdl_calibration(R: _Report, subjects, data_dir, log) -> None:
    """The calibration grid of `active` and its leave-one-subject-out table."""
    log("validate: calibration grid and leave-one-subject-out")
    from . import calibration as cal
    study, comparison = cal.study(load_parameters("active"), subjects, data_dir)
    R.w("### Calibration of `active`, and leave-one-subject-out", "",
        "A grid over what the literature leaves open, each axis inside its published range "
        f"({cal.describe_grid()}); the objective per subject is the sum of squared normalised "
        "errors of the rotation peak (/15 %), its time (/15 ms), the acceleration peak (/25 %), "
        "the least rotation over 150-300 ms (/15°) and, per ISO/TS 18571 target channel "
        "(rotation, z, resultant acceleration), its shortfall below 0.80 (/0.1). A point is "
        f"chosen by {_CRITERION_TEXT[cal.CRITERION]} over the subjects it is fitted on, among the "
        "points where the set's own step is converged (head rotation within "
        f"{cal.STEP_TOL:g} rad of a run at a {cal.STEP_REFINE}× finer step, every subject). One "
        "set for all subjects; then fitted on three and predicting the fourth:", "")
    R.table(["fitted on", "best grid point", "predicted subject", "its targets met, objective",
             "with the all-subject set"], study)
    R.w("Two criteria on the same grid: the objective, and the targets met first (all eight per "
        "subject, summed over the subjects fitted on; the objective among the points that meet as "
        "many). The criterion is chosen by what it predicts for a subject it was not fitted on, "
        "since other volunteers will judge the set:", "")
    R.table(["criterion", "all subjects: targets met, mean objective",
             "left-out subjects: targets met, mean objective"], comparison)


def _nbdl_overlays(R: _Report, figs: Path, sets: Sequence[str], subjects, data_dir,
                   runs: dict[str, list], models: dict[str, Model]) -> None:
    """Each subject's overlay of every set, and the first subject's deformed spine."""
    from ..analysis import plotting
    R.w("### Overlays", "")
    for i, sid in enumerate(subjects):
        sc = get_scenario(f"{NBDL_PREFIX}{sid}", data_dir)
        R.fig(fig_nbdl({n: runs[n][i].result for n in sets}, sc.reference, figs / f"nbdl_{sid}.png"),
              f"NBDL {sid}")
    r0 = runs[sets[0]][0]
    R.fig(plotting.plot_spine(r0.result, models[sets[0]], figs / f"nbdl_{r0.subject}_spine.png",
                              title=f"NBDL {r0.subject}, {sets[0]}: deformed spine (torso frame)"),
          f"NBDL {r0.subject} spine")


def _nbdl_t1_inputs(R: _Report, set_name: str, subjects, data_dir, runs: list, model: Model) -> None:
    """How the T1 x and z channels are filtered (the mount's jolt), and the model's response to
    each choice."""
    from . import volunteers as vol
    R.w("### The T1 inputs: channels and filters", "",
        "Near 100 ms the T1 z channels of the subject files jump: the accelerometer swings "
        "±40-100 g within 10 ms, and the displacement channel, whose double integral it is (they "
        "agree to the millimetre over 0-300 ms), rises 10-18 mm in 12 ms (1635, 1637, 1644). The "
        "subjects' head accelerometers show nothing of it (head z acceleration stays within "
        "-15 … +6 g and smooth), and a 4.5 kg head on a 10 cm column cannot stay still while its "
        "base jolts that far that fast: the jolt is the T1 mount's, not the spine's. The default "
        f"drive therefore takes T1 z from the displacement channel with its own filter, CFC "
        f"{nbdl.DEFAULT_Z_CFC:g} (`z_cfc`), differentiated twice.", "",
        "The T1 x accelerometer rings through the same event: its content above CFC "
        f"{nbdl.DEFAULT_Z_CFC:g} (the raw channel minus its filtered copy) is largest at the "
        "z jolt's sample or within a few ms of it, and it is a fifth of the channel's energy, "
        "where the head's accelerometers carry a few per cent above the same frequency. The "
        "files alone cannot tell the mount's ringing from the spine's (the sled-relative x "
        "displacement channel is the same accelerometer, integrated: the accelerometer minus "
        "the second derivative of that channel is a smooth 14-15 g sled pulse); the choice "
        "rests on the coincidence with the z jolt, which makes it one event of the mount in "
        "both axes. The default "
        "therefore filters T1 x at the z "
        f"channel's class too, CFC {nbdl.DEFAULT_CFC:g} (`cfc`; SAE J211-1 would give a sled "
        "channel CFC 60). The filter is phaseless, so the pulse's velocity change is kept; it "
        "takes 4-6 g off the first T1 x trough at 82-88 ms (1635, 1637, 1644; 1.3 g in 1639), "
        "where the ringing starts. "
        f"The rotation keeps CFC {nbdl.DEFAULT_ROT_CFC:g}.", "")
    rows = []
    for sid in subjects:
        subj = nbdl.load_subject(sid, data_dir)
        jolt, share = nbdl.mount_jolt(subj), nbdl.energy_shares(subj)
        rows.append([sid] + [f"{jolt[c][1] / G0:+.0f} at {jolt[c][0] * 1e3:.1f}" for c in ("t1_az", "t1_ax")]
                    + [f"{100 * share[c]:.0f}" for c in ("t1_az", "t1_ax", "head_ax", "head_az")])
    lo, hi = nbdl.JOLT_WINDOW
    R.table(["subject", f"T1 z above CFC {nbdl.DEFAULT_Z_CFC:g}: largest (g at ms)",
             f"T1 x above CFC {nbdl.DEFAULT_Z_CFC:g}: largest (g at ms)",
             f"% of the energy above {nbdl.DEFAULT_Z_CFC:g} Hz, {lo * 1e3:.0f}-{hi * 1e3:.0f} ms: T1 z",
             "T1 x", "head x", "head z"], rows)
    R.w(f"The model's response to each choice, with `{set_name}`:", "")
    sae = 60.0                                    # SAE J211-1's class for sled acceleration
    choices = ((f"x CFC {nbdl.DEFAULT_CFC:g}; z displacement, CFC {nbdl.DEFAULT_Z_CFC:g} (default)", None),
               (f"x CFC {sae:g}; z displacement, CFC {nbdl.DEFAULT_Z_CFC:g}", dict(cfc=sae)),
               (f"x CFC {nbdl.DEFAULT_CFC:g}; z displacement, CFC {sae:g}", dict(z_cfc=sae)),
               (f"x CFC {sae:g}; z accelerometer, CFC {sae:g}", dict(cfc=sae, t1_z="acceleration", z_cfc=sae)))
    alts = [runs if kw is None else
            vol.run_subjects(model, subjects, data_dir, iso=True, **kw) for _, kw in choices]
    rows = []
    for i, sid in enumerate(subjects):
        for (label, _), alt in zip(choices, alts):
            q = alt[i].comparison.quantities
            iso = alt[i].iso.get("ares")
            rows.append([sid, label, f"{q['rot'].model_peak:.0f} / {q['rot'].subject_peak:.0f}",
                         f"{q['ares'].model_peak:.0f} / {q['ares'].subject_peak:.0f}",
                         f"{iso.overall:.2f}" if iso is not None else "—",
                         f"{alt[i].rebound()[0]:.0f}"])
    R.table(["subject", "T1 from", "rotation peak, model / subject (deg)",
             "acceleration peak, model / subject (g)", "ISO/TS 18571 acceleration",
             "least rotation 150-300 ms (deg)"], rows)


def _nbdl_notes(R: _Report, notes, out: Path) -> None:
    """The hand-written "Why the model misses", included verbatim."""
    R.w("### Why the model misses", "",
        f"*This section is hand-written: it is `{NOTES_FILE}`, included verbatim.*", "")
    npath = Path(notes) if notes is not None else notes_path(out)
    if npath is not None and npath.is_file():
        R.w(npath.read_text(encoding="utf-8").rstrip("\n"), "")
    else:
        R.w(f"(`{NOTES_FILE}` not found.)", "")


def generate_report(out_dir: str | Path = "docs", model: Model | None = None,
                    paper_cases: Sequence[str] = PAPER_CASES, subjects: Sequence[str] | None = None,
                    data_dir: str | Path | None = None, verification: bool = True,
                    convergence_cases: Sequence[str] = CONVERGENCE_CASES,
                    notes: str | Path | None = None, command: str = COMMAND,
                    log: Callable[[str], None] | None = None,
                    sets: Sequence[str] = ("active", "reber1979"), calibration: bool = True) -> Path:
    """Run every validation case and write <out_dir>/validation.md with its figures in
    <out_dir>/validation/. Returns the Markdown path.

    paper_cases: the paper's scenarios to run (default all three); subjects: NBDL subject ids
    (default every subject of the data folder); verification: run the convergence study (for
    convergence_cases) and the energy balance of Run 3. notes: the hand-written notes file
    (default :func:`notes_path`). sets: the parameter sets compared with the NBDL subjects (the
    first is the one whose targets are tabled first); calibration: the leave-one-subject-out
    study of the active set (tools/calibrate_active.py's grid)."""
    from ..nbdl import list_subjects

    log = log or (lambda s: print(s, file=sys.stderr))
    out = Path(out_dir)
    figs = out / FIG_DIR
    figs.mkdir(parents=True, exist_ok=True)
    model = model if model is not None else compile_model(load_parameters())
    R = _Report(out, figs)
    t_start = _time.perf_counter()
    subjects = list(list_subjects(data_dir) if subjects is None else subjects)

    _header(R, model, command)
    summary_at = len(R.lines)
    paper = _section_paper(R, model, paper_cases, log)
    cmps: list[NBDLComparison] = []
    if subjects:
        nbdl_runs = _section_nbdl(R, figs, model, sets, subjects, data_dir, calibration, notes,
                                  out, log)
        paper.results.update({f"{NBDL_PREFIX}{c.subject}": c.result for c in nbdl_runs})
        cmps = [c.comparison for c in nbdl_runs]
    eb, convs = None, []
    if verification:
        eb, convs = _section_verification(R, model, paper, convergence_cases, data_dir, log)
    _section_outputs(R, model)
    R.lines[summary_at:summary_at] = _summary(cmps, paper, convs, eb, t_start) + [""]

    md = out / "validation.md"
    md.write_text("\n".join(R.lines).rstrip("\n") + "\n", encoding="utf-8")
    log(f"validate: wrote {md} and {len(R.files)} figures in {figs}")
    return md


def _header(R: _Report, model: Model, command: str) -> None:
    """The generated-file banner, how it was made, and the contents line."""
    ps_name = model.params.meta.get("name", "?") if hasattr(model.params, "meta") else "?"
    R.w("<!-- GENERATED FILE: do not edit by hand. -->",
        "# Validation of the headneck model", "",
        f"> **Generated** by `{command}` (headneck {__version__}, parameter set `{ps_name}`, "
        f"RK4 dt = {model.dt:g} s, outputs recorded every {RECORD_DT:g} s). Do not edit this "
        f"file or the figures in `{FIG_DIR}/`: change `headneck/validation.py` (or, for the "
        f"section \"Why the model misses\", the hand-written `{NOTES_FILE}`) and re-run the command.",
        "")
    R.w("Contents: [1. The paper's runs](#1-the-papers-runs) · [2. NBDL 15 g frontal](#2-nbdl-15-g-frontal)"
        " · [3. Verification](#3-verification) · [4. Outputs and tissue loads](#4-outputs-and-tissue-loads)", "")


@dataclass
class _Paper:
    """The paper's runs of section 1: results by scenario, the Run 3 variants (the first is the
    default element set, run with ``model3``)."""
    results: dict[str, Result]
    runs3: list
    model3: Model | None = None

    def get(self, name: str) -> Result | None:
        return self.results.get(name)


# ---------------------------------------------------------------- 1. paper runs
def _section_paper(R: _Report, model: Model, paper_cases: Sequence[str], log) -> _Paper:
    """Section 1: the paper's runs, their numbers beside the model's, and their figures."""
    paper = _run_paper_cases(model, paper_cases, log)
    r1, r2, r3 = (paper.get(n) for n in PAPER_CASES)
    R.w("## 1. The paper's runs", "",
        "Reber & Goldsmith (1979) compare three runs with published data (model-notes.md section 5). "
        "The scenarios are `landkof-1976`, `huston-1976` and `ewing-thomas-1972` with their default "
        "parameters (docs/model.md section 8). The paper's figures are scanned without readable "
        "curves, so the model's curves are shown alone; every number the paper's text reports is in "
        "the table below, beside the model's.", "")
    if r1 is not None or r2 is not None:
        R.w("### Runs 1 and 2: numbers the paper reports, beside the model's", "")
        R.table(["run", "quantity", "paper", "model", "model / paper"], _paper_rows(model, r1, r2))
    if paper.runs3:
        _run3_tables(R, paper.runs3)
    if r1 is not None:
        R.w("### Run 1: Landkof et al. (1976), head impact on a rigid base", "",
            "C1 displacement from its initial position (Fig. 8) and the head accelerations (Fig. 7). "
            "The paper reports no number for either, only the figures.", "")
        R.fig(fig_run1(r1, R.figs / "run1.png"), "Run 1")
    if r2 is not None:
        R.w("### Run 2: Huston et al. (1976), pendulum impact", "",
            "Head CG x displacement, velocity and acceleration for the paper's revised input "
            "(linear rise to 8 kN in 5 ms, then zero; Fig. 11). **The original input (Fig. 9, "
            "\"the reported pulse\") is not run**: its shape and magnitude exist only in the scanned "
            "figure, which is unreadable, and the scenarios cannot express an unknown pulse (the "
            "text says only that it lasted 5 ms and carried less impulse than the ramp).", "")
        R.fig(fig_run2(r2, R.figs / "run2.png"), "Run 2")
    if r3 is not None:
        _run3_figures(R, r3, paper.model3)
        _run3_exceeding(R, r3)
    return paper


def _run_paper_cases(model: Model, paper_cases: Sequence[str], log) -> _Paper:
    """Run 1 and 2 with the model; Run 3 in every replica variant (the first is the result)."""
    results: dict[str, Result] = {}
    for name in paper_cases:
        if name == "ewing-thomas-1972":
            continue
        log(f"validate: {name}")
        results[name] = run_scenario(model, get_scenario(name))
    paper = _Paper(results, [])
    if "ewing-thomas-1972" in paper_cases:
        for v in replica.VARIANTS:
            log(f"validate: ewing-thomas-1972, {v.label}")
            paper.runs3.append(replica.run3(v, str(model.params.path)))
        results["ewing-thomas-1972"] = paper.runs3[0].result
        paper.model3 = paper.runs3[0].model
    return paper


def _run3_figures(R: _Report, r3: Result, model3: Model) -> None:
    """Run 3's kinematics, deformed spine, most loaded elements, disks and cord (Figs. 12-20)."""
    from ..analysis import plotting
    figs = R.figs
    R.w("### Run 3 figures (the paper's element set)", "",
        "Head accelerations, velocities and displacements relative to T3 (Figs. 12-14), "
        "0-250 ms. The torso does not rotate in this run, so the relative velocities and "
        "accelerations are the head's minus the torso's, in the global axes.", "")
    R.fig(fig_run3_kinematics(r3, figs / "run3_kinematics.png"), "Run 3 kinematics")
    th, tth = tissue.peak(r3.time, r3["head_rel.theta"], "max")
    idx = sorted({0, int(np.argmin(np.abs(r3.time - 0.100))), int(np.argmin(np.abs(r3.time - 0.140))),
                  int(np.argmin(np.abs(r3.time - tth)))})
    R.w(f"The deformed spine (Fig. 15 is at 140 ms) at 0, 100 and 140 ms and at the model's "
        f"largest head rotation relative to T3 ({th * DEG:.0f}° at {tth * 1e3:.0f} ms), torso frame:", "")
    R.fig(plotting.plot_spine(r3, model3, figs / "run3_spine.png", indices=idx,
                              title="Run 3: deformed spine (torso frame)"), "Run 3 spine")
    ligs = tissue.most_loaded(r3, "ligament", 2)
    muss = tissue.most_loaded(r3, "muscle", 2)
    R.w("Stress histories of the two most loaded ligaments and muscles (largest peak stress; "
        "Figs. 16-17; the stress axis is linear below 0.1 MPa and logarithmic above):", "")
    R.fig(fig_elements(r3, ligs, figs / "run3_ligaments.png",
                       "Run 3: the two most loaded ligaments  [Fig. 16]"), "Run 3 ligaments")
    R.fig(fig_elements(r3, muss, figs / "run3_muscles.png",
                       "Run 3: the two most loaded muscles  [Fig. 17]"), "Run 3 muscles")
    R.w("Disk axial and shear forces at T2-T3, C7-T1 and C4-C5 (Figs. 18-20):", "")
    R.fig(fig_disks(r3, [lv for lv in ("T2_T3", "C7_T1", "C4_C5") if lv in tissue.disk_loads(r3)],
                    figs / "run3_disks.png"), "Run 3 disks")
    R.w("Spinal-cord strain (PLL strain; above C1 the tectorial membrane, C0-C2) and "
        "intervertebral angles at C6-C7, C2-C3 and head-C1:", "")
    R.fig(fig_cord(r3, figs / "run3_cord.png"), "Run 3 cord")


def _run3_exceeding(R: _Report, r3: Result) -> None:
    """The table of Run 3's elements above the paper's 0.5 MPa damage limit."""
    exc = tissue.exceeding(r3)
    nel = len(tissue.element_loads(r3))
    R.w(f"#### Elements above the 0.5 MPa damage limit in Run 3: {len(exc)} of {nel}", "",
        "Longest time above the limit first (headneck.analysis.tissue.exceeding).", "")
    R.table(["element", "peak stress (MPa)", "× limit", "at (ms)", "strain at peak",
             "time above (ms)", "first above (ms)"],
            [[e.output, _f(e.peak_stress / 1e6), f"{e.ratio:.1f}", f"{e.t_peak_stress * 1e3:.0f}",
              f"{e.strain_at_peak:.2f}", f"{e.time_above * 1e3:.1f}", f"{e.first_above * 1e3:.0f}"]
             for e in exc])


# ---------------------------------------------------------------- 3. verification
def _section_verification(R: _Report, model: Model, paper: _Paper,
                          convergence_cases: Sequence[str], data_dir, log):
    """Section 3: RK4's step convergence, then the energy balances; returns (Run 3's energy
    balance or None, the convergence studies)."""
    R.w("## 3. Verification", "", "### Step convergence of RK4", "",
        f"Classical RK4 at the parameter set's step {model.dt:g} s and at "
        + ", ".join(f"{model.dt * f:g}" for f in CONVERGENCE_STEPS[1:]) + " s, against the adaptive "
        f"reference (headneck.mechanics.reference.solve_reference: scipy DOP853, rtol 1e-9, atol 1e-11) "
        f"over the first {REFERENCE_DURATION:g} s, and against the finest RK4 step over the "
        f"whole run. Maximum absolute errors (relative to the largest magnitude of the "
        f"quantity over the same span in brackets).", "")
    convs = _convergence(R, model, convergence_cases, data_dir, log)
    eb = None
    r3 = paper.get("ewing-thomas-1972")
    if r3 is not None or "ewing-thomas-1972" in PAPER_CASES:
        log("validate: energy balance")
        sc = get_scenario("ewing-thomas-1972")
        r = r3 if r3 is not None else run_scenario(model, sc)
        eb = energy_balance(model, r, sc.impact_point, inputs=sc.inputs)
        _energy_run3(R, model, sc, r, eb)
        _energy_impact_runs(R, model, paper.results)
    return eb, convs


def _convergence(R: _Report, model: Model, convergence_cases: Sequence[str], data_dir,
                 log) -> list[Convergence]:
    """The convergence studies of the cases and their table and wall times."""
    convs: list[Convergence] = []
    for name in convergence_cases:
        log(f"validate: convergence {name}")
        try:
            sc = get_scenario(name, data_dir)
        except Exception as exc:   # e.g. the NBDL subject is not in this data folder
            R.w(f"{name}: not run ({exc}).", "")
            continue
        convs.append(convergence_study(model, sc))
    rows = []
    for cv in convs:
        for h in cv.steps:
            row = [cv.scenario, f"{h:g}"]
            for k, unit, f in cv.outputs:
                e = cv.err_ref[h][k]
                row.append(f"{e * f:.2g} {unit} ({e / cv.peak_ref[k]:.1e})")
            for k, unit, f in cv.outputs:
                e = cv.err_fine[h][k]
                row.append("—" if h == cv.steps[-1] else f"{e * f:.2g} {unit} ({e / cv.peak_run[k]:.1e})")
            rows.append(row)
    if rows:
        hdr = ["scenario", "dt (s)"] + [f"{k} vs reference, 0-{REFERENCE_DURATION:g} s" for k, _, _ in CONVERGENCE_OUTPUTS] \
            + [f"{k} vs dt {model.dt * CONVERGENCE_STEPS[-1]:g}, whole run" for k, _, _ in CONVERGENCE_OUTPUTS]
        R.table(hdr, rows)
        R.w("Wall times: " + "; ".join(
            f"{cv.scenario}: " + ", ".join(f"dt {h:g} {cv.wall[h]:.2f} s" for h in cv.steps)
            + f", reference {cv.wall_ref:.1f} s" for cv in convs) + ".", "")
    return convs


def _energy_run3(R: _Report, model: Model, sc, r: Result, eb) -> None:
    """Run 3's energy balance: its terms, the table over time, the residual and its figure."""
    R.w("### Energy balance of Run 3", "",
        "In the global (inertial) frame: **W_in = ΔT + E_el + E_c + D**, with every term "
        "computed independently from the recorded states (every RK4 step) and inputs "
        "(headneck.validation.energy_balance):", "",
        "- **W_in**, the work of the inputs: the base (T3 + torso) is driven kinematically, "
        "so the input work is that of the actuator prescribing its motion, "
        "∫ (m₀a₀ − Q₀)·V₀ dt, where Q₀ is the force and torque the elements and contacts "
        "exert on the base and a₀ the prescribed acceleration. It is the base's own kinetic "
        "energy change plus the work the base delivers to the rest of the body through the "
        "elements attached to it (shown separately). No impact force and no gravity in this run.",
        "- **ΔT**: kinetic energy change of all eleven segments, base included, with inertial velocities.",
        "- **E_el**: elastic energy of the springs, ligaments and muscle springs "
        "(headneck.mechanics.energy.elastic_energy: closed-form integrals of the Table 1 laws).",
        "- **E_c**: facet (and endplate) contact energy Σ K_eff δ²/4 (F = K_eff δ/2, δ the "
        "end-point distance, so ∫F dδ = K_eff δ²/4).",
        "- **D**: dissipated energy ∫ [Σ dashpots C L̇² + Σ muscles (T − Aσ(ε)) L̇] dt, the "
        "muscle tension above its spring part (its dashpot, and the clipping of a muscle "
        "that would push).",
        "", "Power integrals: Simpson's rule on each 0.1 ms record interval, the midpoint state "
        "from the cubic Hermite interpolant of the recorded states and their derivatives, the "
        "inputs sampled at the midpoint as RK4 samples them.", "")
    idx = [int(np.argmin(np.abs(eb.time - tt))) for tt in (0.05, 0.1, 0.15, 0.2, eb.time[-1])]
    R.table(["t (ms)", "W_in (J)", "of which ΔT base (J)", "transmitted to the neck (J)",
             "ΔT (J)", "E_el (J)", "E_c (J)", "D (J)", "sum (J)", "residual (J)"],
            [[f"{eb.time[i] * 1e3:.0f}", f"{eb.work_in[i]:.3f}",
              f"{eb.kinetic_base[i] - eb.kinetic_base[0]:.3f}", f"{eb.work_transmitted[i]:.3f}",
              f"{eb.kinetic[i] - eb.kinetic[0]:.3f}", f"{eb.elastic[i]:.3f}", f"{eb.contact[i]:.4f}",
              f"{eb.dissipated[i]:.3f}", f"{eb.accounted[i]:.3f}", f"{eb.residual[i]:.2e}"] for i in idx])
    R.w(f"Largest |residual| over the run: **{eb.max_residual:.2e} J = {eb.relative:.1e} of the "
        f"input work** ({eb.relative_internal:.1e} of the largest deformation energy "
        f"E_el + E_c + D, which the bulk translation does not dominate).", "")
    _residual_staircase(R, model, sc, r, eb)
    R.fig(fig_energy(eb, R.figs / "run3_energy.png", "Run 3: energy balance (inertial frame)"),
          "Run 3 energy")


def _residual_staircase(R: _Report, model: Model, sc, r: Result, eb) -> None:
    """Where the residual grows: its steps against the contact-force changes per step, and
    its size at the smaller steps of the convergence study."""
    dres = np.abs(np.diff(eb.residual))
    big = dres > 0.1 * eb.max_residual
    cf = np.column_stack([r[k] for k in r.names if k.endswith(".force")
                          and k.split(".")[0] in ("facet", "endplate")])
    dF = np.abs(np.diff(cf, axis=0)).max(axis=1)
    others = []
    for h in (model.dt * CONVERGENCE_STEPS[1], model.dt * CONVERGENCE_STEPS[-1]):
        rr = run_scenario(model, sc, dt=h, record_dt=h, detail=False)
        others.append((h, energy_balance(model, rr, sc.impact_point, inputs=sc.inputs)))
    R.w(f"The residual is a staircase: {int(big.sum())} record steps carry "
        f"{float(dres[big].sum() / max(dres.sum(), 1e-300)):.0%} of its total variation; in those "
        f"steps the largest contact-force change per step has a median of {np.median(dF[big]):.0f} N, "
        f"against {np.median(dF[dF > 0]):.0f} N over all steps with contact, so the steps fall on "
        f"fast contact transients. The residual does not shrink steadily with the step (largest "
        + ", ".join(f"{e.max_residual * 1e3:.2f} mJ at dt {h:g} s"
                    for h, e in [(model.dt, eb)] + others)
        + "), as expected of the low-order error of stepping across the kinks of the contact "
        f"forces, whose size depends on where the steps fall. At every step it stays below "
        f"{max(e.relative for _, e in [(model.dt, eb)] + others):.0e} of the input work.", "")


def _energy_impact_runs(R: _Report, model: Model, results: dict[str, Result]) -> None:
    """The energy bookkeeping of Runs 1 and 2 at their ends (when they were run)."""
    rows = []
    for name in ("landkof-1976", "huston-1976"):
        if name not in results:
            continue
        sc = get_scenario(name)
        e = energy_balance(model, results[name], sc.impact_point, inputs=sc.inputs)
        i = len(e.time) - 1
        rows.append([name, f"{e.work_impact[i]:.4g}", f"{e.kinetic[i] - e.kinetic[0]:.4g}",
                     f"{e.elastic[i] + e.contact[i]:.4g}", f"{e.dissipated[i]:.4g}",
                     f"{e.max_residual:.1e} J = {e.relative:.1e}"])
    if rows:
        R.w("The same bookkeeping for the impact runs (rigid base: the input work is the "
            "impact force's, ∫ F·v dt at its point), at the end of each run:", "")
        R.table(["run", "W_in (J)", "ΔT (J)", "E_el + E_c (J)", "D (J)",
                 "largest abs. residual (fraction of W_in)"], rows)


# ---------------------------------------------------------------- 4. outputs
def _section_outputs(R: _Report, model: Model) -> None:
    """Section 4: every output pattern with its unit, meaning and instances; the tissue loads."""
    R.w("## 4. Outputs and tissue loads", "",
        "Every output of `Simulator.output_names` / `simulate(...).names` (`detail=True` adds the "
        "per-element rows), SI units. `<level>` is a joint level `upper_lower` (C0 = head), "
        "`<name>` an element name. Conventions (docs/model.md section 1): global frame x anterior, "
        "z superior; rotations flexion +; section loads are the loads of the part below a cut on "
        "the part above, in SAE J211 axes of the stated frame.", "")
    R.table(["output", "unit", "meaning", "instances in the default model"], _output_rows(model))
    R.w("Derived tissue loads (headneck.analysis.tissue, from a `detail=True` run): per element the peak "
        "stress and its time, the strain at that peak, the peak strain and force, the **time above "
        "the paper's 0.5 MPa damage limit** (`time_above`, crossings interpolated linearly) and the "
        "list of elements that exceed it (`exceeding`); per level the disk loads (`disk_loads`), "
        "contacts (`contacts`: peak force, time in contact, first contact), spinal-cord strain "
        "(`cord_strains`: PLL; tectorial membrane above C1) and intervertebral angles (`angles`); "
        "the neck section loads (`neck_loads`).", "")


def _output_rows(model: Model) -> list[list[str]]:
    """One row per output pattern of the model (the first instances named), then any output
    that no pattern documents."""
    sim = Simulator(model, detail=True)
    inst: dict[str, list[str]] = {}
    undoc = []
    for n, u in zip(sim.output_names, sim.output_units):
        p = output_pattern(n)
        if p is None:
            undoc.append((n, u))
        else:
            inst.setdefault(p, []).append(n)
    rows = []
    for p, u, meaning in OUTPUT_PATTERNS:
        got = inst.get(p, [])
        if not got:
            continue
        if "<" in p:
            parts = re.split(r"(<level>|<name>)", p)
            pre, suf = parts[0], parts[-1]
            vals = [g[len(pre):len(g) - len(suf) if suf else None] for g in got]
            ex = f"{len(got)}: " + ", ".join(vals[:12]) + (" …" if len(vals) > 12 else "")
        else:
            ex = ""
        rows.append([f"`{p}`", u, meaning, ex])
    for n, u in undoc:
        rows.append([f"`{n}`", u, "(not in headneck.mechanics.outputs.OUTPUT_PATTERNS)", ""])
    return rows


# ---------------------------------------------------------------- summary (top)
def _summary(cmps: list[NBDLComparison], paper: _Paper, convs: list[Convergence], eb,
             t_start: float) -> list[str]:
    """The summary lines at the top: NBDL targets, Run 3 replica and tissue numbers, the
    convergence, the energy balance and the time the report took."""
    summ = ["## Summary", ""]
    if cmps:
        npass = sum(ok for c in cmps for _, ok, *_ in c.targets())
        summ.append(f"- NBDL 15 g: {npass} of {3 * len(cmps)} per-subject targets met; model peak head "
                    f"rotation relative to T1 " + ", ".join(f"{c.quantities['rot'].model_peak:.0f}°" for c in cmps)
                    + " against " + ", ".join(f"{c.quantities['rot'].subject_peak:.0f}°" for c in cmps)
                    + "; peak head resultant acceleration " + ", ".join(f"{c.quantities['ares'].model_peak:.0f}"
                                                                      for c in cmps)
                    + " g against " + ", ".join(f"{c.quantities['ares'].subject_peak:.0f}" for c in cmps) + " g.")
    runs3 = paper.runs3
    if runs3:
        met = [sum(ok for _, ok, _ in replica.targets(r)) for r in runs3]
        summ.append("- Run 3 replica targets met (of 5): " + ", ".join(
            f"{r.variant.label} {m}" for r, m in zip(runs3[:len(replica.SETS)], met)) + "; best variant "
            f"{max(met)} ({runs3[int(np.argmax(met))].variant.label}).")
    r3 = paper.get("ewing-thomas-1972")
    if r3 is not None:
        lig = tissue.most_loaded(r3, "ligament", 1)[0]
        mus = tissue.most_loaded(r3, "muscle", 1)[0]
        th, tth = tissue.peak(r3.time, r3["head_rel.theta"], "max")
        summ.append(f"- Run 3: peak head rotation relative to T3 {th * DEG:.0f}° at {tth * 1e3:.0f} ms; "
                    f"largest ligament stress {lig.peak_stress / 1e6:.1f} MPa (paper 10), largest muscle "
                    f"stress {mus.peak_stress / 1e6:.0f} MPa (paper 4); {len(tissue.exceeding(r3))} elements "
                    f"above 0.5 MPa.")
    for cv in convs:
        k = "head.a_res"
        summ.append(f"- RK4 dt {cv.steps[0]:g} s, {cv.scenario}: head.a_res within "
                    f"{cv.err_ref[cv.steps[0]][k] / cv.peak_ref[k]:.1e} (of its peak) of the adaptive "
                    f"reference over 0-{cv.ref_duration:g} s, within "
                    f"{cv.err_fine[cv.steps[0]][k] / cv.peak_run[k]:.1e} of dt {cv.steps[-1]:g} s over the run.")
    if eb is not None:
        summ.append(f"- Energy balance of Run 3: residual {eb.relative:.1e} of the input work "
                    f"({eb.work_in[-1]:.0f} J at {eb.time[-1] * 1e3:.0f} ms).")
    summ.append(f"- Generated in {_time.perf_counter() - t_start:.0f} s.")
    return summ
