"""Kernel benchmark: the 300 ms NBDL 15 g run (scenario nbdl-15g-1635) at the default step.

Timing lives here, never in the tests. Run ``make bench`` or
``python benchmarks/bench_kernel.py [--repeat 5] [--no-cold]``. Prints one JSON document to
stdout and writes it to ``benchmarks/results/kernel.json``.

Measured, all in one warm process after one warm-up run unless stated:

- ``rhs``: cost of one ``headneck.mechanics.dynamics.rhs`` evaluation on a mid-run state with a
  Simulator's scratch arrays, timed two ways: inside a compiled loop (the kernel's own cost, as
  seen by ``rk_steps``) and as separate calls from Python (adds numba's dispatch overhead).
- ``simulate``: wall time of ``headneck.simulate`` (inputs sampled at every stage, states
  recorded every 0.1 ms, outputs evaluated with ``detail=True`` as the CLI does), median of
  ``--repeat`` runs; the integration part alone (``Simulator._advance`` on the pre-sampled
  inputs, i.e. ``rk_steps``) separately.
- ``step_zoh``: ``Simulator.step`` over the run with zero-order-hold inputs, once per RK step
  (h = dt) and once per 1 ms communication step (1 ms / dt substeps each), median of ``--repeat``.
- ``real_time_factor``: simulated seconds per wall-clock second (> 1: faster than real time).
- ``fresh_process``: the first run in a new Python process (``python -c`` that imports headneck
  and runs the scenario once), with and without numba's on-disk cache: ``cache_used`` says
  whether the compiled kernels were loaded from the cache (numba's cache hits), and
  ``cache_index_existed`` whether the cache index files were there before the run. The
  ``cold`` entry points NUMBA_CACHE_DIR at an empty temporary folder, so it measures a full
  compile without touching the project's cache (skip it with ``--no-cold``).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SCENARIO = "nbdl-15g-1635"
HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "kernel.json"

# Run in a fresh interpreter: import, build, simulate once; report timings and numba cache use.
FRESH = r"""
import json, os, sys, time
t0 = time.perf_counter()
import headneck
from headneck import compile_model, load_parameters, simulate
from headneck.mechanics.integrators import rk_steps
from headneck.mechanics.outputs import evaluate
from headneck.scenarios import get_scenario
t1 = time.perf_counter()
kernels = {"rk_steps": rk_steps, "evaluate": evaluate}
def index_exists(f):
    try:
        return os.path.exists(f._cache._cache_file._index_path)
    except AttributeError:
        return None
existed = {k: index_exists(f) for k, f in kernels.items()}
sc = get_scenario(%(scenario)r)
model = compile_model(load_parameters())
r = simulate(model, sc.inputs, sc.duration, record_dt=1e-4, impact_point=sc.impact_point,
             detail=True)
t2 = time.perf_counter()
hits = {k: sum(f.stats.cache_hits.values()) for k, f in kernels.items()}
misses = {k: sum(f.stats.cache_misses.values()) for k, f in kernels.items()}
print(json.dumps({"import_s": t1 - t0, "first_run_s": t2 - t1, "total_in_process_s": t2 - t0,
                  "cache_index_existed": all(existed.values()), "cache_index": existed,
                  "cache_used": all(h > 0 for h in hits.values()) and not any(misses.values()),
                  "cache_hits": hits, "cache_misses": misses,
                  "cache_dir": os.environ.get("NUMBA_CACHE_DIR", "(default: __pycache__)")}))
"""


def fresh_process(env_extra: dict | None = None) -> dict:
    env = dict(os.environ)
    env.update(env_extra or {})
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", FRESH % {"scenario": SCENARIO}], env=env,
                       capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        return {"error": (p.stderr.strip().splitlines() or ["?"])[-1], "process_wall_s": wall}
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["process_wall_s"] = wall
    return out


def median_time(fn, repeat: int) -> tuple[float, list[float]]:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), ts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed repetitions (median reported)")
    ap.add_argument("--rhs-calls", type=int, default=20000, help="rhs evaluations per timing")
    ap.add_argument("--no-cold", action="store_true", help="skip the empty-cache compile run")
    args = ap.parse_args(argv)

    # fresh processes first, while this process has compiled nothing
    fresh = {"default_cache": fresh_process()}
    fresh["default_cache_again"] = fresh_process()
    if not args.no_cold:
        with tempfile.TemporaryDirectory(prefix="numba-cold-") as d:
            fresh["cold_empty_cache"] = fresh_process({"NUMBA_CACHE_DIR": d})

    import numba
    from numba import njit

    from headneck import Simulator, compile_model, load_parameters, simulate
    from headneck.mechanics.dynamics import rhs
    from headneck.scenarios import get_scenario
    from headneck.mechanics.simulator import N_INPUTS, pad_inputs

    sc = get_scenario(SCENARIO)
    model = compile_model(load_parameters())
    dt = model.dt   # the set's own RK4 step ([solver] dt: 5e-5 s for reber1979)
    record_dt = 1e-4
    nsteps = int(round(sc.duration / dt))

    def run_simulate():
        return simulate(model, sc.inputs, sc.duration, dt=dt, record_dt=record_dt,
                        impact_point=sc.impact_point, detail=True)

    warm = run_simulate()                                   # warm-up (compile or cache load)
    t_sim, t_sim_all = median_time(run_simulate, args.repeat)

    # integration alone: rk_steps on pre-sampled stage inputs, no recording, no outputs
    sim0 = Simulator(model, dt, impact_point=sc.impact_point)
    c = sim0.tableau.c
    tg = (np.arange(nsteps)[:, None] + c[None, :]) * dt
    U = np.ascontiguousarray(pad_inputs(sc.inputs(tg.ravel())).reshape(nsteps, len(c), N_INPUTS))

    def run_advance():
        s = Simulator(model, dt, impact_point=sc.impact_point)
        s._advance(dt, nsteps, U, 0, s._norec)
        return s

    run_advance()
    t_adv, t_adv_all = median_time(run_advance, args.repeat)

    # Simulator.step with zero-order-hold inputs (what an FMU master does)
    def run_step(h: float):
        s = Simulator(model, dt, impact_point=sc.impact_point)
        n = int(round(sc.duration / h))
        uz = sc.inputs(np.arange(n) * h)
        for k in range(n):
            s.step(h, uz[k])
        return s

    run_step(1e-3)
    t_step_dt, _ = median_time(lambda: run_step(dt), args.repeat)
    t_step_1ms, _ = median_time(lambda: run_step(1e-3), args.repeat)

    # rhs on a mid-run state with a Simulator's scratch arrays
    mid = len(warm.time) // 2
    y = np.ascontiguousarray(warm.states[mid])
    u = np.ascontiguousarray(pad_inputs(sc.inputs(np.array([warm.time[mid]])))[0])
    S = sim0._scratch
    A = model.arrays
    ydot = np.zeros(model.n_state)
    args_rhs = (y, u, sim0.options, A, S, ydot)   # options, model arrays, scratch (issue 10)

    @njit
    def rhs_loop(ncalls, y, u, O, A, S, ydot):
        acc = 0.0
        for _ in range(ncalls):
            rhs(y, u, O, A, S, ydot)
            acc += ydot[-1]
        return acc

    rhs(*args_rhs)
    rhs_loop(10, *args_rhs)
    n = args.rhs_calls
    t_loop, _ = median_time(lambda: rhs_loop(n, *args_rhs), args.repeat)
    npy = max(1000, n // 4)

    def py_calls():
        for _ in range(npy):
            rhs(*args_rhs)

    t_py, _ = median_time(py_calls, args.repeat)

    report = {
        "scenario": SCENARIO,
        "simulated_s": sc.duration,
        "dt_s": dt,
        "method": "RK4",
        "record_dt_s": record_dt,
        "steps": nsteps,
        "rhs_evaluations_per_run": nsteps * len(c),
        "segments": model.n_segments,
        "elements": len(model.element_names),
        "contacts": len(model.contact_names),
        "outputs_recorded": len(warm.names),
        "rhs_us": {"in_compiled_loop": t_loop / n * 1e6,
                   "called_from_python": t_py / npy * 1e6,
                   "mid_run_time_s": float(warm.time[mid])},
        "simulate_s": {"median": t_sim, "all": t_sim_all,
                       "note": "sample inputs, integrate with recording, evaluate outputs (detail=True)"},
        "integration_only_s": {"median": t_adv, "all": t_adv_all,
                               "note": "Simulator._advance (rk_steps) on pre-sampled stage inputs"},
        "step_zoh_s": {"h_dt_median": t_step_dt, "h_1ms_median": t_step_1ms,
                       "note": "Simulator.step over the run, inputs held per step"},
        "integration_us_per_step": t_adv / nsteps * 1e6,
        "real_time_factor": {"simulate": sc.duration / t_sim,
                             "integration_only": sc.duration / t_adv,
                             "step_zoh_1ms": sc.duration / t_step_1ms,
                             "note": "simulated seconds per wall-clock second"},
        "fresh_process": fresh,
        "environment": {"python": platform.python_version(), "numpy": np.__version__,
                        "numba": numba.__version__, "machine": platform.machine(),
                        "processor": platform.processor() or platform.machine(),
                        "cpu_count": os.cpu_count(),
                        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())},
    }
    text = json.dumps(report, indent=2)
    print(text)
    try:
        OUT.parent.mkdir(parents=True, exist_ok=True)
        OUT.write_text(text + "\n", encoding="utf-8")
    except OSError as exc:
        print(f"bench_kernel: could not write {OUT}: {exc}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
