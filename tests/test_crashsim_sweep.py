"""Sweeps: a grid over local processes (both cores used) and the same grid on a Dask
LocalCluster; identical inputs must give identical criteria (the runs are deterministic)."""
from __future__ import annotations

import csv
import math

import pytest


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    f = d / "grid.toml"
    f.write_text("scenario = 'euroncap-whiplash-medium'\nworkers = 2\n[set]\nduration = 0.08\n"
                 "step = 5e-4\n[grid]\nseat.hr.backset = [0.02, 0.1]\nsled.peak_g = [6.0, 10.0]\n")
    return f


@pytest.fixture(scope="module")
def local_sweep(fmus, sweep_file, tmp_path_factory):
    """The grid run once in two local processes: (result, rows by (backset, peak_g))."""
    from crashsim.sweep import load_sweep, run_sweep
    sw = load_sweep(str(sweep_file))
    assert len(sw["cases"]) == 4
    res = run_sweep(sw, tmp_path_factory.mktemp("local"), fmus=str(fmus), progress=False,
                    echo=lambda *a: None)
    rows = list(csv.DictReader(open(res["table"])))
    return res, {(float(r["seat.hr.backset"]), float(r["sled.peak_g"])): r for r in rows}


def test_local_sweep_uses_two_processes(local_sweep):
    res, by = local_sweep
    assert res["failed"] == 0
    assert len(res["processes"]) == 2
    assert len(by) == 4 and {r["error"] for r in by.values()} == {""}
    for r in by.values():
        for k in ("HIC15", "Nij", "Nkm", "NIC", "head_rel.theta_min"):
            assert math.isfinite(float(r[k])), (k, r)
    # a larger backset gives a larger NIC on the same pulse (the head travels further)
    assert float(by[(0.1, 10.0)]["NIC"]) > float(by[(0.02, 10.0)]["NIC"])


def test_dask_sweep_matches_local(fmus, sweep_file, local_sweep, tmp_path):
    """The same grid on a Dask LocalCluster gives the same criteria (whichever test runs first:
    the local rows come from the fixture, not from another test)."""
    from distributed import LocalCluster
    from crashsim.sweep import load_sweep, run_sweep
    sw = load_sweep(str(sweep_file))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        res = run_sweep(sw, tmp_path, dask_address=lc.scheduler_address, fmus=str(fmus),
                        progress=False, echo=lambda *a: None)
    assert res["failed"] == 0 and res["backend"].startswith("dask")
    rows = list(csv.DictReader(open(res["table"])))
    _, local = local_sweep
    assert {(float(r["seat.hr.backset"]), float(r["sled.peak_g"])) for r in rows} == set(local)
    for r in rows:
        key = (float(r["seat.hr.backset"]), float(r["sled.peak_g"]))
        for k in ("HIC15", "Nkm", "NIC", "head_rel.theta_min"):
            assert float(r[k]) == pytest.approx(float(local[key][k]), rel=1e-9)


def test_sweep_streams_cases_and_resumes(fmus, tmp_path):
    """Cases are appended to cases.jsonl as they finish; a sweep stopped part-way (max_cases, or
    an interruption that cut the last line) keeps what it finished, and running it again runs
    only the rest; a changed sweep starts afresh."""
    import json
    from crashsim.sweep import STREAM, load_sweep, run_sweep
    f = tmp_path / "grid.toml"
    f.write_text("scenario = 'euroncap-whiplash-medium'\nworkers = 2\n[set]\nduration = 0.02\n"
                 "step = 5e-4\n[grid]\nseat.hr.backset = [0.02, 0.06, 0.1]\n")
    sw = load_sweep(str(f))
    out = tmp_path / "out"
    quiet = dict(fmus=str(fmus), progress=False, echo=lambda *a: None)
    r1 = run_sweep(sw, out, max_cases=2, **quiet)
    lines = (out / STREAM).read_text().splitlines()
    assert r1["run_now"] == 2 and r1["finished"] == 2 and len(lines) == 2
    first = {json.loads(x)["case"]: json.loads(x) for x in lines}
    with open(out / STREAM, "a") as fh:          # an interruption mid-line
        fh.write('{"case": 2, "seat.hr.backset": 0.1, "HIC')
    r2 = run_sweep(sw, out, **quiet)
    assert r2["resumed"] == 2 and r2["run_now"] == 1 and r2["finished"] == 3 and r2["failed"] == 0
    rows = [json.loads(x) for x in (out / STREAM).read_text().splitlines()[:2]]
    assert {r["case"]: r for r in rows} == first       # kept, not run again
    r3 = run_sweep(sw, out, **quiet)
    assert r3["run_now"] == 0 and r3["finished"] == 3
    sw2 = dict(sw, set={**sw["set"], "duration": 0.01})
    r4 = run_sweep(sw2, out, max_cases=1, **quiet)
    assert r4["resumed"] == 0 and r4["finished"] == 1
