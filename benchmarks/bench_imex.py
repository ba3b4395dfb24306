#!/usr/bin/env python3
"""The additive (IMEX) pairs against RK4 at equal error, in one process (issue 12, goal 1).

    python benchmarks/bench_imex.py [--repeat 3] [--duration 0.2] [--json PATH]

Set ``active``, two cases, gravity on, from the settled equilibrium, the first ``--duration`` s:

- ``nbdl-15g-1635``: the NBDL 15 g frontal sled (T1 prescribed);
- ``rear-10g``: a crashsim-like rear pulse without a seat: the Euro NCAP medium triangle (10 g
  forward torso acceleration, peak at 45.3 ms, zero at 90.6 ms; crashsim's
  euroncap-whiplash-medium sled pulse) on T1, no head restraint.

Each method (RK4, and ARK3, ARK4 with the linear damping implicit) runs at several fixed steps;
errors against the adaptive reference (scipy DOP853, rtol 1e-10, atol 1e-12, inputs at the
solver's own times, cached in benchmarks/results/reference/): the largest error of head rotation
(rad) and of the head CG acceleration relative to its peak at the 1 ms records. Wall time per
simulated second: best of ``--repeat`` runs, the configurations alternated so that the load of
the machine hits all alike; ``over_rk4_1e-4`` is that time over RK4's at 1e-4 s in the same run
(< 1: faster), ``over_rk4_5e-5`` over RK4's at 5e-5 s. Also the cost of one step and of its
parts (one ``rhs``, one ``rhs`` that also builds the damping matrix (its cost over rhs: ``damping_matrix_us``), ``damping_factor`` and ``damping_solve``; process CPU
time in a compiled loop) on a mid-run state. JSON to stdout and to ``--json`` (default benchmarks/results/imex.json).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import emit  # noqa: E402  (benchmarks/ is not a package)

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = (("RK4", 1e-4), ("RK4", 5e-5), ("RK4", 2.5e-5),
           ("ARK3", 1e-4), ("ARK3", 2e-4), ("ARK3", 2.5e-4),
           ("ARK4", 5e-5), ("ARK4", 1e-4), ("ARK4", 2e-4), ("ARK4", 2.5e-4), ("ARK4", 5e-4))


def rear_pulse(peak_g: float = 10.0, rise: float = 0.0453, end: float = 0.0906):
    """Torso inputs of a symmetric triangle pulse along +x (m/s²; rear impact: the seat pushes
    the torso forward), shape (len(t), 5)."""
    def inputs(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        a = np.where(t < rise, t / rise, np.clip((end - t) / (end - rise), 0.0, None)) * peak_g * 9.80665
        u = np.zeros((t.size, 5))
        u[:, 0] = a
        return u
    return inputs


def cases():
    from headneck.scenarios import get_scenario
    sc = get_scenario("nbdl-15g-1635")
    return {"nbdl-15g-1635": (sc.inputs, dict(impact_point=sc.impact_point, gravity=True,
                                              rigid_base=sc.rigid_base)),
            "rear-10g": (rear_pulse(), dict(gravity=True, rigid_base="T1"))}


def reference(model, name: str, inputs, kw: dict, duration: float) -> dict:
    from headneck import Simulator
    from headneck.mechanics.reference import solve_reference
    from headneck.mechanics.simulator import pad_inputs
    path = ROOT / "benchmarks" / "results" / "reference" / f"active-{name}-{duration:g}-rtol1e-10.npz"
    if not path.is_file():
        sim = Simulator(model, **kw)
        t = np.arange(int(round(duration / 1e-3)) + 1) * 1e-3
        Y = solve_reference(model, inputs, t[-1], t, y0=sim.initial_state(), options=sim.options,
                            rtol=1e-10, atol=1e-12)
        O = sim.output_series(Y, pad_inputs(inputs(t)))
        names = list(sim.output_names)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, theta=O[:, names.index("head.theta")], a_res=O[:, names.index("head.a_res")])
    R = np.load(path)
    return {"theta": R["theta"], "a_res": R["a_res"]}


def step_costs(model, inputs, kw: dict) -> dict:
    """µs of one step and of its parts on the state at 104 ms (CPU time, compiled loops)."""
    from numba import njit
    from headneck import Simulator, simulate
    from headneck.mechanics.dynamics import N_INPUTS, rhs
    from headneck.mechanics.integrators import (ARK3, ARK4, RK4, damping_factor, damping_matrix,
                                                damping_solve, imex_step, rk_step)
    from headneck.mechanics.simulator import pad_inputs

    @njit
    def loop_rhs(k, y, u, O, A, S, yd):
        for _ in range(k):
            rhs(y, u, O, A, S, yd)

    @njit
    def loop_rhs_damping(k, y, u, O, A, S, yd, I, rb):     # the RHS walk that also builds D
        for _ in range(k):
            rhs(y, u, O, A, S, yd, I, rb)

    @njit
    def loop_factor(k, n, f0, hg, A, I):
        for _ in range(k):
            damping_factor(n, f0, hg, A, I)

    @njit
    def loop_solve(k, y, n, f0, hg, A, I):
        y0 = y.copy()
        for _ in range(k):
            y[:] = y0
            damping_solve(y, n, f0, hg, A, I)

    @njit
    def loop_imex(k, y, h, U, O, A, tA, tAI, tb, S, I):
        y0 = y.copy()
        for _ in range(k):
            y[:] = y0
            imex_step(y, h, U, O, A, tA, tAI, tb, S, I)

    @njit
    def loop_rk(k, y, h, U, O, A, tA, tb, S):
        y0 = y.copy()
        for _ in range(k):
            y[:] = y0
            rk_step(y, h, U, O, A, tA, tb, S)

    r = simulate(model, inputs, 0.104, dt=5e-5, record_dt=1e-3, **kw)
    y = np.ascontiguousarray(r.states[-1])
    u = np.ascontiguousarray(pad_inputs(inputs(np.array([r.time[-1]])))[0])
    sim = Simulator(model, method="ARK4", **kw)
    O, A, S, I = sim.options, model.arrays, sim._scratch, sim._iscratch
    n, f0 = model.n_segments, 3 * O.rigid_base
    from headneck.mechanics.kinematics import segment_trig
    segment_trig(y, n, S.cs)
    damping_matrix(y, n, O.rigid_base, A, S.cs, I)
    damping_factor(n, f0, 2.5e-5, A, I)

    def cost(f, *a, k=20000):
        f(10, *a)
        t0 = time.process_time()
        f(k, *a)
        return (time.process_time() - t0) / k * 1e6

    out = {"rhs_us": cost(loop_rhs, y, u, O, A, S, np.zeros_like(y)),
           "rhs_with_damping_matrix_us": cost(loop_rhs_damping, y, u, O, A, S, np.zeros_like(y), I,
                                              O.rigid_base),
           "damping_factor_us": cost(loop_factor, n, f0, 2.5e-5, A, I),
           "damping_solve_us": cost(loop_solve, y.copy(), n, f0, 2.5e-5, A, I)}
    out["damping_matrix_us"] = out["rhs_with_damping_matrix_us"] - out["rhs_us"]
    for T in (RK4, ARK3, ARK4):
        U = np.zeros((len(T.b), N_INPUTS)) + u
        if T.imex:
            out[f"{T.name}_step_us"] = cost(loop_imex, y.copy(), 1e-4, U, O, A, T.A, T.AI, T.b, S, I)
        else:
            out[f"{T.name}_step_us"] = cost(loop_rk, y.copy(), 1e-4, U, O, A, T.A, T.b, S)
    return out


def study(duration: float, repeat: int) -> dict:
    from headneck import compile_model, load_parameters, simulate
    model = compile_model(load_parameters("active"))
    rep: dict = {"set": "active", "duration_s": duration, "reference": "DOP853 rtol 1e-10 atol 1e-12",
                 "cases": {}}
    for name, (inputs, kw) in cases().items():
        R = reference(model, name, inputs, kw, duration)
        peak = float(np.max(np.abs(R["a_res"])))
        walls = {c: [] for c in CONFIGS}
        res = {}
        for c in CONFIGS:                              # warm (compile, settle) and check
            try:
                simulate(model, inputs, 0.01, dt=c[1], record_dt=1e-3, method=c[0], **kw)
            except Exception as e:  # noqa: BLE001
                res[c] = {"error": str(e).splitlines()[0]}
        for _ in range(repeat):
            for c in CONFIGS:
                if c in res and "error" in res[c]:
                    continue
                t0 = time.perf_counter()
                try:
                    r = simulate(model, inputs, duration, dt=c[1], record_dt=1e-3, method=c[0], **kw)
                except Exception as e:  # noqa: BLE001 - a diverged run is a result
                    res[c] = {"error": str(e).splitlines()[0]}
                    continue
                walls[c].append(time.perf_counter() - t0)
                th = r.values[:, r.names.index("head.theta")]
                a = r.values[:, r.names.index("head.a_res")]
                res[c] = {"err_head_theta_rad": float(np.max(np.abs(th - R["theta"]))),
                          "err_head_a_rel_peak": float(np.max(np.abs(a - R["a_res"]))) / peak}
        base1 = min(walls[("RK4", 1e-4)]) if walls[("RK4", 1e-4)] else np.nan
        base2 = min(walls[("RK4", 5e-5)]) if walls[("RK4", 5e-5)] else np.nan
        rows = {}
        for c in CONFIGS:
            row = dict(res.get(c, {}))
            if walls[c]:
                w = min(walls[c]) / duration
                row.update(wall_per_sim_s=w, **{"over_rk4_1e-4": w * duration / base1,
                                                "over_rk4_5e-5": w * duration / base2})
            rows[f"{c[0]} {c[1]:g}"] = row
        rep["cases"][name] = {"head_a_res_peak": peak,
                              "head_theta_range_rad": float(np.ptp(R["theta"])), "runs": rows}
    sc_inputs, sc_kw = cases()["nbdl-15g-1635"]
    rep["step_costs_at_104ms_nbdl"] = step_costs(model, sc_inputs, sc_kw)
    return rep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=0.2)
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "imex.json")
    args = ap.parse_args(argv)
    rep = study(args.duration, args.repeat)
    for name, case in rep["cases"].items():
        print(f"# {name}", file=sys.stderr)
        for k, r in case["runs"].items():
            if "error" in r:
                print(f"  {k:12s} {r['error'][:70]}", file=sys.stderr)
                continue
            print(f"  {k:12s} theta {r['err_head_theta_rad']:.2e} rad  a {100 * r['err_head_a_rel_peak']:6.2f} %"
                  f"  wall/sim {r.get('wall_per_sim_s', float('nan')):.3f} s  /RK4@1e-4 "
                  f"{r.get('over_rk4_1e-4', float('nan')):.2f}  /RK4@5e-5 {r.get('over_rk4_5e-5', float('nan')):.2f}",
                  file=sys.stderr)
    return emit(rep, args.json)


if __name__ == "__main__":
    sys.exit(main())
