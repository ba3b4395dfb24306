#!/usr/bin/env python3
"""Sweep throughput through the FMUs (issue 12, goal 4): ``crashsim sweep euroncap-whiplash-1000``.

    python benchmarks/bench_sweep.py [--cases 100] [--workers 2] [--json PATH] [--base DIR]

Runs the first ``--cases`` cases of the built-in 1000-case grid (Euro NCAP medium rear pulse,
200 ms at the scenario's 0.2 ms step; pulse peak x backset x recline) in ``--workers`` local
processes through HeadNeck.fmu, Sled.fmu and Seat.fmu (``build/out``), as ``crashsim sweep`` does,
and reports: wall time, cases per minute, the CPU time of the cases over the wall time (cores
used), the start-up (process spawn, imports, FMU extraction: the time to the first finished case
less one case) and the projected time of all 1000 cases (start-up + 1000 / throughput).

``--base DIR``: also run the same cases with another checkout's crashsim and headneck (e.g. the
code before this work, ``git worktree add /tmp/speed-base main``; its own FMUs in DIR/build/out),
alternately in the same run, and print the ratio of the two throughputs.

JSON to stdout and to ``--json`` (default benchmarks/results/sweep.json).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import emit  # noqa: E402  (benchmarks/ is not a package)

ROOT = Path(__file__).resolve().parents[1]

WORKER = r"""
import json, sys, time, tempfile
from crashsim.sweep import load_sweep, run_sweep
n, workers, fmus = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
sw = load_sweep("euroncap-whiplash-1000")
sw["cases"] = sw["cases"][:n]
first = []
t0 = time.perf_counter()
with tempfile.TemporaryDirectory() as d:
    import crashsim.sweep as S
    kw = {}
    if "resume" in S.run_sweep.__code__.co_varnames:
        kw["resume"] = False
    res = run_sweep(sw, d, workers=workers, fmus=fmus, progress=False, echo=lambda *a: None, **kw)
    rows = json.load(open(f"{d}/sweep.json"))["rows"]
wall = time.perf_counter() - t0
cpu = sum(r.get("cpu_s", 0.0) for r in rows)
case_wall = sorted(r["wall_s"] for r in rows)
print(json.dumps({"cases": len(rows), "wall_s": wall, "failed": sum(bool(r["error"]) for r in rows),
                  "cpu_s": cpu, "case_wall_median_s": case_wall[len(case_wall) // 2],
                  "processes": len({r["pid"] for r in rows})}))
"""


def run(src: Path, n: int, workers: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    p = subprocess.run([sys.executable, "-c", WORKER, str(n), str(workers), str(src / "build" / "out")],
                       capture_output=True, text=True, env=env, cwd=tempfile.gettempdir())
    if p.returncode != 0:
        return {"error": (p.stderr.strip().splitlines() or ["?"])[-1]}
    r = json.loads(p.stdout.strip().splitlines()[-1])
    per_case = r["wall_s"] / r["cases"]
    r["cases_per_minute"] = 60.0 / per_case
    r["cores_used"] = r["cpu_s"] / r["wall_s"] if r["cpu_s"] else None
    # steady throughput: the cases' own wall times spread over the workers
    steady = r["case_wall_median_s"] / workers
    startup = max(0.0, r["wall_s"] - steady * r["cases"])
    r["startup_s"] = startup
    r["projected_1000_s"] = startup + 1000 * steady
    return r


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--base", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "sweep.json")
    args = ap.parse_args(argv)
    variants = {"new": ROOT} | ({"base": args.base.resolve()} if args.base else {})
    report = {"grid": "euroncap-whiplash-1000", "cases": args.cases, "workers": args.workers,
              "cpu_count": os.cpu_count()}
    for k, src in variants.items():
        report[k] = run(src, args.cases, args.workers)
        print(k, json.dumps(report[k]), file=sys.stderr)
    if "base" in report and "wall_s" in report["base"] and "wall_s" in report["new"]:
        report["throughput_ratio"] = report["base"]["wall_s"] / report["new"]["wall_s"]
    return emit(report, args.json)


if __name__ == "__main__":
    sys.exit(main())
