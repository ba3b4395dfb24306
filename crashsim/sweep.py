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


def run_case(scenario: str, overrides: dict, fmus: str | None = None) -> dict:
    """One case in this process: criteria and peaks (never raises)."""
    t0 = _time.perf_counter()
    row: dict[str, Any] = {"pid": os.getpid(), "error": ""}
    try:
        from . import analysis
        from .run import simulate
        sc = load_scenario(scenario, overrides)
        r, _ = simulate(sc, progress=False, fmus=Path(fmus) if fmus else None)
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
    return row


def _init_worker():  # imported once per worker process (fmpy; HeadNeck.fmu loads its own library)
    import fmpy  # noqa: F401


def run_sweep(sweep: dict, out: Path, workers: int | None = None, dask_address: str | None = None,
              fmus: str | None = None, progress: bool = True, echo=print) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cases = sweep["cases"]
    n_workers = int(workers or sweep["workers"])
    t0 = _time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(cases), desc="sweep", unit="case", leave=False)
    merged = [{**sweep["set"], **c} for c in cases]
    rows: list[dict] = [None] * len(cases)  # type: ignore[list-item]
    if dask_address:
        from distributed import Client, as_completed
        with Client(dask_address) as client:
            futs = {client.submit(run_case, sweep["scenario"], m, fmus, pure=False): i
                    for i, m in enumerate(merged)}
            for f in as_completed(futs):
                rows[futs[f]] = f.result()
                if bar is not None:
                    bar.update(1)
        backend = f"dask {dask_address}"
    else:
        import multiprocessing as mp
        from concurrent.futures import as_completed as cf_done
        with ProcessPoolExecutor(max_workers=n_workers, mp_context=mp.get_context("spawn"),
                                 initializer=_init_worker) as pool:
            futs = {pool.submit(run_case, sweep["scenario"], m, fmus): i for i, m in enumerate(merged)}
            for f in cf_done(futs):
                rows[futs[f]] = f.result()
                if bar is not None:
                    bar.update(1)
        backend = f"{n_workers} local processes"
    if bar is not None:
        bar.close()
    wall = _time.perf_counter() - t0
    table = []
    for i, (case, row) in enumerate(zip(cases, rows)):
        table.append({"case": i, **case, **row})
    cols = ["case"] + sweep["keys"] + [c for c, *_ in CRITERIA_COLUMNS] + [c for c, *_ in PEAK_COLUMNS] \
        + ["steps", "wall_s", "pid", "error"]
    p = out / "sweep.csv"
    with open(p, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in table:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    res = {"sweep": sweep["path"], "scenario": sweep["scenario"], "cases": len(cases),
           "backend": backend, "wall_s": wall, "cases_per_minute": 60.0 * len(cases) / wall,
           "processes": sorted({r.get("pid") for r in rows}), "failed": sum(bool(r["error"]) for r in rows),
           "table": str(p)}
    from headneck.serialize import jsonable
    (out / "sweep.json").write_text(json.dumps(jsonable({**res, "rows": table}), indent=1) + "\n")
    echo(f"sweep {Path(sweep['path']).name}: {len(cases)} cases of {sweep['scenario']} on {backend}: "
         f"{wall:.1f} s ({res['cases_per_minute']:.1f} cases/min), {res['failed']} failed")
    keys = sweep["keys"]
    head = "  " + "".join(f"{k[-18:]:>19}" for k in keys) + "".join(
        f"{c:>11}" for c in ("HIC15", "Nij", "Nkm", "NIC", "theta_min"))
    echo(head)
    for r in table:
        vals = "".join(f"{r[k]!s:>19}" for k in keys)
        crit = "".join(f"{r.get(c, math.nan):>11.4g}" for c in ("HIC15", "Nij", "Nkm", "NIC"))
        th = r.get("head_rel.theta_min", math.nan) * 180 / math.pi
        echo(f"  {vals}{crit}{th:>10.2f}°" + (f"  error: {r['error']}" if r["error"] else ""))
    echo(f"  table: {p}")
    return res
