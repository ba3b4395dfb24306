"""Calibration of the ``active`` set on the NBDL subjects (one set for all) and the
leave-one-subject-out check: a grid over what the literature leaves open, each axis inside its
published range (tools/make_active.py CALIBRATED). SI in; the objective is dimensionless.

Objective per subject: the sum of squared normalised errors of the peak head rotation relative to
T1 (/ 15 % of the subject's peak), its time (/ 15 ms), the peak head resultant acceleration
(/ 25 %), the least rotation over 150-300 ms, the rebound (/ 15°), and for each ISO/TS 18571 target channel (rotation,
z, resultant acceleration) its shortfall below the target rating 0.80 (/ 0.1; nothing above
it); a set's objective is the mean over the subjects. Two criteria choose a grid point
(CRITERIA): the least mean objective over the subjects it is fitted on, or the issue's targets
met first (headneck.validation.volunteers.targets, all eight per subject) and the objective among
the points that meet as many; CRITERION is the one that chooses the shipped point, the other is
kept for comparison. The choice between the two is made out of sample, fitted on three subjects
and predicting the fourth (:func:`compare`, on every report), and follows that comparison: when
first compared (session 14, docs/validation_notes.md) the objective predicted 15 of 32 targets and
the count 12 (a count is a step function that can overfit three subjects); on the set with the
postural hold (session 15) the count predicts 18 of 32 (mean objective 4.0 on the left-out
subject) and the objective 17 (5.0), so the count chooses. Only a point where the set's own step
is converged is taken (:func:`step_check`): ranked best first, the first that passes."""
from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from ..mechanics.model import compile_model
from ..mechanics.params import ParameterSet, Value
from ..scenarios import NBDL_PREFIX, get_scenario
from ..mechanics.simulator import SimulationError
from .cases import nbdl_traces, run_scenario
from .metrics import iso18571
from .targets import DEG, ISO_CHANNELS, NRMS_WINDOW, TARGET_ISO

#: Scale of an ISO/TS 18571 rating's shortfall below TARGET_ISO in the objective.
ISO_SCALE: float = 0.1
#: The objective of a run that ended early (or of non-finite numbers): worse than any finished run.
FAILED: float = 1e6
#: A grid point is taken only where the set's own step is converged there: the head rotation
#: relative to T1 at the set's dt within STEP_TOL (rad) of a run at dt / STEP_REFINE, every
#: subject, over the scenario (the lighter neck's upper modes can outrun the step at some points).
STEP_TOL: float = 1e-4
STEP_REFINE: int = 4

#: The grid: reflex delay (s, range 25-100 ms), flexor and extensor levels (0-1), activation
#: time constant (s, range 10-20 ms), the Hill muscles' maximum shortening velocity (optimal
#: lengths per s, range 6-12: tools/make_active.py CALIBRATED).
GRID: dict[str, tuple[float, ...]] = {
    "delay": (0.025, 0.035),
    "level.flexors": (0.8, 1.0),
    "level.extensors": (0.7, 0.8, 0.9, 1.0),
    "tau_act": (0.010, 0.015),
    "v_max": (6.0, 8.0, 10.0),
}


def describe_grid() -> str:
    return "; ".join(f"{k} {', '.join(f'{v:g}' for v in vals)}" for k, vals in GRID.items())


def variant(ps: ParameterSet, delay: float, flex: float, ext: float,
            tau_act: float | None = None, v_max: float | None = None) -> ParameterSet:
    """The set with the reflex delay (s), the two activation levels and (if given) the
    activation time constant (s) and the Hill maximum shortening velocity (optimal lengths per
    s) replaced."""
    if v_max is not None:
        laws = {k: dict(v) for k, v in ps.laws.items()}
        laws["hill"]["v_max"] = Value(v_max, "calibration grid")
        ps = dataclasses.replace(ps, laws=laws)
    act = dict(ps.activation)
    act["delay"] = Value(delay, "calibration grid")
    if tau_act is not None:
        act["tau_act"] = Value(tau_act, "calibration grid")
    drives = {k: dict(v) for k, v in act["drives"].items()}
    drives["flexors"]["level"] = Value(flex, "calibration grid")
    drives["extensors"]["level"] = Value(ext, "calibration grid")
    act["drives"] = drives
    return dataclasses.replace(ps, activation=act)


def errors(model, sid: str, data_dir=None) -> dict[str, float]:
    """Model and subject numbers of one run: rotation peak (deg) and time (ms), acceleration
    peak (g), least rotation over 150-300 ms (deg); ISO/TS 18571 ratings ``iso.<channel>`` (-)."""
    sc = get_scenario(f"{NBDL_PREFIX}{sid}", data_dir)
    try:
        r = run_scenario(model, sc, detail=False)
    except SimulationError:
        return {}
    return numbers(r, sc.reference)


def numbers(r, reference) -> dict[str, float]:
    """:func:`errors`'s numbers of a finished run ``r`` against the subject ``reference``."""
    tr = nbdl_traces(r, reference)
    out = {}
    for key, f in (("rot", DEG), ("ares", 1 / 9.80665)):
        tm, ym, ts, ys = tr[key]
        wm, ws = tm <= 0.25, ts <= 0.25
        i, j = np.argmax(np.where(wm, ym, -np.inf)), np.argmax(np.where(ws, ys, -np.inf))
        out[key], out[f"s{key}"] = ym[i] * f, ys[j] * f
        if key == "rot":
            out["t"], out["st"] = tm[i] * 1e3, ts[j] * 1e3
            wm, ws = (tm >= 0.15) & (tm <= 0.3), (ts >= 0.15) & (ts <= 0.3)
            out["reb"], out["sreb"] = ym[wm].min() * f, ys[ws].min() * f
    for k in ISO_CHANNELS:
        out[f"iso.{k}"] = iso18571(*tr[k], window=NRMS_WINDOW).overall
    return out


def cost(m: dict[str, float]) -> float:
    if not m:
        return FAILED
    return float(((m["rot"] - m["srot"]) / (0.15 * m["srot"])) ** 2 + ((m["t"] - m["st"]) / 15.0) ** 2
                 + ((m["ares"] - m["sares"]) / (0.25 * m["sares"])) ** 2 + ((m["reb"] - m["sreb"]) / 15.0) ** 2
                 + sum((max(0.0, TARGET_ISO - m[f"iso.{k}"]) / ISO_SCALE) ** 2
                       for k in ISO_CHANNELS if f"iso.{k}" in m))


def scores(model, subjects, data_dir=None) -> dict[str, tuple[float, int]]:
    """{subject: (objective, targets met of volunteers.targets' eight)}: one run per subject; a
    run that ends early scores the objective FAILED and no target."""
    from .volunteers import lowest_extension, run_subjects, targets
    runs = run_subjects(model, subjects, data_dir)
    low = lowest_extension(runs)            # the subjects' own data: the same for every model
    return {r.subject: ((FAILED, 0) if r.error else
                        (cost(numbers(r.result, r.comparison_subject)),
                         sum(bool(ok) for _, ok, _ in targets(r, low)))) for r in runs}


def grid(ps: ParameterSet, subjects, data_dir=None) -> dict[tuple, dict[str, tuple[float, int]]]:
    """{grid point: {subject: (objective, targets met)}} over GRID."""
    return {point: scores(compile_model(variant(ps, *point)), subjects, data_dir)
            for point in itertools.product(*GRID.values())}


#: Criteria of :func:`best`, and the one that chooses the shipped point (see the module's text).
CRITERIA: tuple[str, ...] = ("objective", "targets")
CRITERION: str = "targets"


def ranking(table: dict[tuple, dict[str, tuple[float, int]]], fit, by: str = CRITERION) -> list:
    """The grid points best first: by the least mean objective on the subjects ``fit`` (by
    "objective"), or by the fewest failed runs, then the most targets met on them, then the least
    mean objective (by "targets"). A run that ended early, or a non-finite objective, scores
    FAILED."""
    if by not in CRITERIA:
        raise ValueError(f"calibration criterion must be one of {CRITERIA}, got {by!r}")
    if not fit:
        raise ValueError("calibration: no subject to fit on")

    def objective(k, s) -> float:          # a failed or non-finite run scores FAILED
        o = table[k][s][0]
        return o if math.isfinite(o) and o < FAILED else FAILED

    def mean_objective(k) -> float:
        return float(np.mean([objective(k, s) for s in fit]))

    if by == "objective":
        return sorted(table, key=mean_objective)
    return sorted(table, key=lambda k: (sum(objective(k, s) == FAILED for s in fit),
                                        -sum(table[k][s][1] for s in fit), mean_objective(k)))


def best(table: dict[tuple, dict[str, tuple[float, int]]], fit, by: str = CRITERION,
         accept=None) -> tuple:
    """The first point of :func:`ranking` that ``accept(point)`` takes (every point if None)."""
    ranked = ranking(table, fit, by)
    for k in ranked:
        if accept is None or accept(k):
            return k
    raise ValueError("calibration: no grid point is accepted (the set's step is not converged "
                     "at any)")


def step_check(ps: ParameterSet, subjects, data_dir=None, tol: float = STEP_TOL):
    """accept(point) for :func:`best`: the set's step converged at the grid point (STEP_TOL,
    STEP_REFINE), remembered per point."""
    seen: dict[tuple, bool] = {}

    def accept(point) -> bool:
        if point not in seen:
            model = compile_model(variant(ps, *point))
            err = 0.0
            for sid in subjects:
                sc = get_scenario(f"{NBDL_PREFIX}{sid}", data_dir)
                try:
                    a, b = (run_scenario(model, sc, dt=dt, detail=False)["head_t1.theta"]
                            for dt in (model.dt, model.dt / STEP_REFINE))
                except SimulationError:
                    err = math.inf
                    break
                err = max(err, float(np.max(np.abs(a - b))))
            seen[point] = err <= tol
        return seen[point]
    return accept


def loso(table: dict[tuple, dict[str, tuple[float, int]]], subjects,
         by: str = CRITERION, accept=None) -> dict[str, tuple]:
    """{left-out subject: (the point fitted on the others by ``by``, its targets met on the
    left-out subject, its objective there)}: the leave-one-subject-out prediction."""
    if len(subjects) < 2:
        raise ValueError("leave-one-subject-out needs at least two subjects")
    out = {}
    for s in subjects:
        k = best(table, [f for f in subjects if f != s], by, accept)
        out[s] = (k, table[k][s][1], table[k][s][0])
    return out


def score(table: dict[tuple, dict[str, tuple[float, int]]], k, sids) -> str:
    """"<targets met> of <8 per subject>, <mean objective>" of grid point k on the subjects sids."""
    return (f"{sum(table[k][s][1] for s in sids)} of {8 * len(sids)}, "
            f"{np.mean([table[k][s][0] for s in sids]):.1f}")


def compare(table: dict[tuple, dict[str, tuple[float, int]]], subjects,
            accept=None) -> list[list[str]]:
    """Rows per criterion: its all-subject point's targets met and mean objective, and its
    leave-one-subject-out predictions' targets met (sum) and mean objective."""
    rows = []
    for by in CRITERIA:
        b, pred = best(table, subjects, by, accept), loso(table, subjects, by, accept)
        rows.append([by + (" (chosen)" if by == CRITERION else ""), score(table, b, subjects),
                     f"{sum(p[1] for p in pred.values())} of {8 * len(subjects)} "
                     f"({' / '.join(str(p[1]) for p in pred.values())}), "
                     f"{np.mean([p[2] for p in pred.values()]):.1f}"])
    return rows


def study(ps: ParameterSet, subjects, data_dir=None) -> tuple[list[list[str]], list[list[str]]]:
    """Two tables: rows of the all-subject fit by CRITERION, then each leave-one-subject-out fit
    and its prediction (the predicted subject's targets met of 8 and objective); and
    :func:`compare`'s rows, both criteria in and out of sample."""
    table = grid(ps, subjects, data_dir)
    accept = step_check(ps, subjects, data_dir)

    def name(k):
        return ", ".join(f"{n} {v:g}" for n, v in zip(GRID, k))

    b = best(table, subjects, accept=accept)
    rows = [["all", name(b), "—", score(table, b, subjects) + " (mean)", "—"]]
    for out, (k, _, _) in loso(table, subjects, accept=accept).items():
        rows.append([", ".join(s for s in subjects if s != out), name(k), out,
                     score(table, k, [out]), score(table, b, [out])])
    return rows, compare(table, subjects, accept)
