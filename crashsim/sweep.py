"""Parameter sweeps: a grid of scenario settings run in local processes or on a Dask cluster.

Sweep file (TOML)::

    scenario = "euroncap-whiplash-medium"   # built-in name or a path (relative to this file)
    description = "head-restraint backset study"
    workers = 2                             # local processes (default: os.cpu_count())

    [set]                                   # fixed overrides for every case ("section.key")
    duration = 0.15

    [grid]                                  # every combination of these values is one case
    seat.hr.backset = [0.02, 0.05, 0.08, 0.11]
    sled.peak_g = [6.0, 10.0]

Each case runs in its own worker process, which extracts and instantiates its own FMUs
(pythonfmu FMUs share one interpreter per process, so processes - not threads - give parallel
speed). The result is one table: the case's parameter values, the criteria (HIC15, HIC36, Nij,
Nkm, NIC) and peaks, the worker's process id and wall time, and the error if the case failed.
"""
from __future__ import annotations

import csv
import itertools
import json
import math
import os
import sys
import time as _time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from .scenario import ScenarioFileError, _flatten, load_scenario

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SWEEP_DIR = Path(__file__).resolve().parent / "data" / "sweeps"
SWEEP_KEYS = ("scenario", "description", "workers", "set", "grid")
CRITERIA_COLUMNS = [
    ("HIC15", "head", "HIC15"), ("HIC36", "head", "HIC36"), ("Nij", "neck", "Nij"),
    ("Nkm", "neck", "Nkm"), ("NIC", "whiplash", "NIC"), ("NIC_until", "whiplash", "NIC_until"),
    ("Fz_tension_max", "neck", "Fz_tension_max"), ("Fz_compression_max", "neck", "Fz_compression_max"),
    ("Fx_shear_max", "neck", "Fx_shear_max"),
]
PEAK_COLUMNS = [("head_rel.theta_min", "HeadNeck.head_rel.theta", "min"),
                ("head_rel.theta_max", "HeadNeck.head_rel.theta", "max"),
                ("neck.upper.My_min", "HeadNeck.neck.upper.My", "min"),
                ("neck.upper.My_max", "HeadNeck.neck.upper.My", "max"),
                ("hr.force_max", "Seat.hr.force", "max")]


def builtin_sweeps() -> list[str]:
    return sorted(p.stem for p in SWEEP_DIR.glob("*.toml"))


def load_sweep(name_or_path: str) -> dict:
    """Validated sweep: {path, scenario, description, workers, set, cases: [dict]}."""
    p = Path(name_or_path)
    if not p.is_file():
        b = SWEEP_DIR / f"{name_or_path}.toml"
        if b.is_file():
            p = b
        else:
            raise ScenarioFileError(f"{name_or_path}: no such sweep file; built-in sweeps: "
                                    f"{', '.join(builtin_sweeps())}")
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ScenarioFileError(f"{p}: invalid TOML: {e}") from None
    unknown = sorted(set(raw) - set(SWEEP_KEYS))
    if unknown:
        raise ScenarioFileError(f"{p}: unknown key {unknown[0]!r}; valid: {', '.join(SWEEP_KEYS)}")
    if "scenario" not in raw:
        raise ScenarioFileError(f"{p}: key 'scenario' is missing (a built-in name or a .toml path)")
    scen = str(raw["scenario"])
    if scen.endswith(".toml") and not Path(scen).is_absolute():
        scen = str((p.parent / scen).resolve())
    for k in ("set", "grid"):
        if k in raw and not isinstance(raw[k], dict):
            raise ScenarioFileError(f"{p}: key {k!r} must be a table ([{k}])")
    fixed = _flatten(raw.get("set", {}))
    grid = _flatten(raw.get("grid", {}))
    if not grid:
        raise ScenarioFileError(f"{p}: key [grid] is missing or empty (parameter = [values...])")
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            raise ScenarioFileError(f"{p}: key grid.{k}: expected a non-empty list of values")
    workers = raw.get("workers", os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ScenarioFileError(f"{p}: key workers: expected a positive integer, got {workers!r}")
    keys = list(grid)
    cases = [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]
    # validate every key once (scenario loading checks names, types and the FMU parameters)
    for case in (cases[0], cases[-1]):
        try:
            sc = load_scenario(scen, {**fixed, **case})
            from .scenario import validate_parameters
            validate_parameters(sc, sc.system())
        except ScenarioFileError as e:
            raise ScenarioFileError(f"{p}: {e}") from None
    return {"path": str(p), "scenario": scen, "description": str(raw.get("description", "")),
            "workers": workers, "set": fixed, "keys": keys, "cases": cases}


_EXTRACTED: dict[str, str] = {}   # per process: FMU folder -> folder of extracted FMUs


def _extracted(fmus: str | None) -> str:
    """The FMUs of ``fmus`` (a folder of .fmu files; None: crashsim's default) extracted once per
    process into a temporary folder, as ``<name>.fmu`` directories that the master instantiates
    without extracting again (fmpy reads an extracted FMU from its folder). Fixed costs are paid
    once per worker process, not once per case."""
    import atexit
    import shutil
    import tempfile
    from .scenario import fmu_dir
    src = str(Path(fmus) if fmus else fmu_dir())
    if src in _EXTRACTED and Path(_EXTRACTED[src]).is_dir():
        return _EXTRACTED[src]
    from fmpy import extract
    d = tempfile.mkdtemp(prefix="crashsim_fmus_")
    atexit.register(shutil.rmtree, d, True)
    for f in Path(src).glob("*.fmu"):
        if f.is_file():
            extract(str(f), unzipdir=str(Path(d) / f.name))
    _EXTRACTED[src] = d
    return d


def run_case(scenario: str, overrides: dict, fmus: str | None = None, reuse: bool = True) -> dict:
    """One case in this process: criteria and peaks (never raises). ``reuse``: run the FMUs
    extracted once per process (:func:`_extracted`) instead of extracting them for the case.
    The row's ``cpu_s`` is the process CPU time of the case (s)."""
    t0 = _time.perf_counter()
    c0 = _time.process_time()
    row: dict[str, Any] = {"pid": os.getpid(), "error": ""}
    try:
        from . import analysis
        from .run import simulate
        sc = load_scenario(scenario, overrides)
        where = Path(_extracted(fmus)) if reuse else (Path(fmus) if fmus else None)
        r, _ = simulate(sc, progress=False, fmus=where)
        if r.error:
            row["error"] = r.error
        crit = analysis.criteria(r)
        for col, group, key in CRITERIA_COLUMNS:
            v = crit.get(group, {}).get(key)
            row[col] = float(v) if isinstance(v, (int, float)) else math.nan
        for col, name, kind in PEAK_COLUMNS:
            row[col] = float(getattr(r[name], kind)()) if name in r and len(r.time) else math.nan
        row["steps"] = r.stats.get("steps")
    except Exception as e:  # noqa: BLE001 - a failed case is a row, not a failed sweep
        row["error"] = " ".join(f"{type(e).__name__}: {e}".split())
    row["wall_s"] = _time.perf_counter() - t0
    row["cpu_s"] = _time.process_time() - c0
    return row


def _init_worker(fmus: str | None = None):  # once per worker process: fmpy, FMUs extracted
    import fmpy  # noqa: F401  (HeadNeck.fmu loads its own bundled library)
    try:
        _extracted(fmus)
    except Exception:  # noqa: BLE001 - reported by the first case that needs them
        pass


STREAM = "cases.jsonl"   # one JSON line per finished case, appended as cases finish
META = "sweep.meta.json"


def _identity(sweep: dict) -> dict:
    """What makes two sweeps the same (a resumed sweep must match the finished rows)."""
    return {"scenario": sweep["scenario"], "set": sweep["set"], "keys": sweep["keys"],
            "cases": len(sweep["cases"])}


def _finished(out: Path, sweep: dict) -> dict[int, dict]:
    """Rows already streamed to out/cases.jsonl by an earlier run of the same sweep (by case
    index; a line cut by an interruption is ignored)."""
    meta, stream = out / META, out / STREAM
    if not (meta.is_file() and stream.is_file()):
        return {}
    try:
        if json.loads(meta.read_text(encoding="utf-8")) != json.loads(json.dumps(_identity(sweep))):
            return {}
    except (OSError, ValueError):
        return {}
    done: dict[int, dict] = {}
    cases = sweep["cases"]
    for line in stream.read_text(encoding="utf-8").splitlines():
        try:
            r = json.loads(line)
        except ValueError:
            continue
        i = r.get("case")
        if isinstance(i, int) and 0 <= i < len(cases) and all(r.get(k) == v for k, v in cases[i].items()):
            done[i] = r
    return done


def run_sweep(sweep: dict, out: Path, workers: int | None = None, dask_address: str | None = None,
              fmus: str | None = None, progress: bool = True, echo=print, resume: bool = True,
              max_cases: int | None = None) -> dict:
    """Run every case of ``sweep`` (local processes, or a Dask scheduler at ``dask_address``),
    streaming each finished case as one line to out/cases.jsonl. ``resume``: the cases an earlier,
    interrupted run of the same sweep finished (same scenario, fixed settings and grid) are kept
    and not run again. ``max_cases``: stop after this many new cases (a partial run, resumable).
    Then writes out/sweep.csv and out/sweep.json (all cases, in grid order) and returns the
    summary (wall time, cases per minute, cores used = CPU time of the cases / wall time)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cases = sweep["cases"]
    n_workers = int(workers or sweep["workers"])
    done = _finished(out, sweep) if resume else {}
    (out / META).write_text(json.dumps(_identity(sweep)) + "\n", encoding="utf-8")
    # the stream anew with the rows kept (a line an interruption cut short is dropped)
    from headneck.analysis.serialize import jsonable
    (out / STREAM).write_text("".join(json.dumps(jsonable(done[i])) + "\n" for i in sorted(done)),
                              encoding="utf-8")
    todo = [i for i in range(len(cases)) if i not in done]
    if max_cases is not None:
        todo = todo[:max(0, int(max_cases))]
    t0 = _time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(cases), initial=len(done), desc="sweep", unit="case", smoothing=0.05)
    merged = {i: {**sweep["set"], **cases[i]} for i in todo}
    rows: list[dict] = [None] * len(cases)  # type: ignore[list-item]
    for i, r in done.items():
        rows[i] = {k: v for k, v in r.items() if k != "case" and k not in cases[i]}
    new_rows: list[dict] = []
    stream = open(out / STREAM, "a", encoding="utf-8")

    def finished(i: int, row: dict) -> None:
        rows[i] = row
        new_rows.append(row)
        stream.write(json.dumps(jsonable({"case": i, **cases[i], **row})) + "\n")
        stream.flush()
        if bar is not None:
            bar.update(1)

    try:
        if not todo:
            backend = "nothing to run"
        elif dask_address:
            from distributed import Client, as_completed
            with Client(dask_address) as client:
                futs = {client.submit(run_case, sweep["scenario"], merged[i], fmus, pure=False): i
                        for i in todo}
                for f in as_completed(futs):
                    finished(futs[f], f.result())
            backend = f"dask {dask_address}"
        else:
            import multiprocessing as mp
            from concurrent.futures import as_completed as cf_done
            with ProcessPoolExecutor(max_workers=n_workers, mp_context=mp.get_context("spawn"),
                                     initializer=_init_worker, initargs=(fmus,)) as pool:
                futs = {pool.submit(run_case, sweep["scenario"], merged[i], fmus): i for i in todo}
                for f in cf_done(futs):
                    finished(futs[f], f.result())
            backend = f"{n_workers} local processes"
    finally:
        stream.close()
        if bar is not None:
            bar.close()
    wall = _time.perf_counter() - t0
    table = []
    for i, (case, row) in enumerate(zip(cases, rows)):
        if row is not None:
            table.append({"case": i, **case, **row})
    cols = ["case"] + sweep["keys"] + [c for c, *_ in CRITERIA_COLUMNS] + [c for c, *_ in PEAK_COLUMNS] \
        + ["steps", "wall_s", "cpu_s", "pid", "error"]
    p = out / "sweep.csv"
    with open(p, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in table:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    cpu = sum(r.get("cpu_s", 0.0) for r in new_rows)
    res = {"sweep": sweep["path"], "scenario": sweep["scenario"], "cases": len(cases),
           "finished": len(table), "run_now": len(new_rows), "resumed": len(done),
           "backend": backend, "wall_s": wall,
           "cases_per_minute": 60.0 * len(new_rows) / wall if wall > 0 else math.nan,
           "cpu_s": cpu, "cores_used": cpu / wall if wall > 0 else math.nan,
           "processes": sorted({r.get("pid") for r in new_rows}),
           "failed": sum(bool(r["error"]) for r in table), "table": str(p),
           "stream": str(out / STREAM)}
    from headneck.analysis.serialize import jsonable
    (out / "sweep.json").write_text(json.dumps(jsonable({**res, "rows": table}), indent=1) + "\n")
    echo(f"sweep {Path(sweep['path']).name}: {len(new_rows)} cases of {sweep['scenario']} run on "
         f"{backend} in {wall:.1f} s ({res['cases_per_minute']:.1f} cases/min, "
         f"{res['cores_used']:.2f} cores used)" + (f", {len(done)} kept from an earlier run" if done else "")
         + f"; {len(table)}/{len(cases)} finished, {res['failed']} failed")
    keys = sweep["keys"]
    head = "  " + "".join(f"{k[-18:]:>19}" for k in keys) + "".join(
        f"{c:>11}" for c in ("HIC15", "Nij", "Nkm", "NIC", "theta_min"))
    echo(head)
    shown = table if len(table) <= 40 else table[:20]
    for r in shown:
        vals = "".join(f"{r[k]!s:>19}" for k in keys)
        crit = "".join(f"{r.get(c, math.nan):>11.4g}" for c in ("HIC15", "Nij", "Nkm", "NIC"))
        th = r.get("head_rel.theta_min", math.nan) * 180 / math.pi
        echo(f"  {vals}{crit}{th:>10.2f}°" + (f"  error: {r['error']}" if r["error"] else ""))
    if len(shown) < len(table):
        echo(f"  ... {len(table) - len(shown)} more cases in the table")
    echo(f"  table: {p}")
    return res
