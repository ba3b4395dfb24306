#!/usr/bin/env python3
"""Stability limit and step-size convergence study of the built-in parameter sets (issue 12).

    python benchmarks/bench_stability.py [--sets active reber1979] [--json PATH] [--no-convergence]
                                         [--scenarios nbdl-15g-1635 ...] [--steps 1e-4 2e-4 ...]

For each set and scenario (default nbdl-15g-1635, the NBDL 15 g frontal sled, gravity on, from
the settled equilibrium):

1. **Eigenvalues of the linearised system** at rest (the settled initial state) and at peak load
   (the states at 100, 104, 120, 140 and 160 ms): a central-difference
   Jacobian of ``headneck.mechanics.dynamics.rhs`` (relative perturbation 1e-7 of each state, with the
   inputs of that instant), then ``numpy.linalg.eigvals``. The prescribed base's rows (their
   accelerations are inputs) carry zero eigenvalues. Reported: the eigenvalue of largest
   modulus, the most negative real part, the largest imaginary part, and the **RK4 stability
   limit** h_max = the largest h with |R(h λ)| ≤ 1 for every eigenvalue λ, R(z) = 1 + z + z²/2 +
   z³/6 + z⁴/24 the RK4 stability polynomial (on the negative real axis |hλ| ≤ 2.785; on the
   imaginary axis 2.828), found by bisection along each eigenvalue's ray. The states are those of
   a run at a quarter of the set's step (104 ms: the C1-C2 contact and the reflex-driven
   suboccipital muscles loaded, the stiffest instant of the run).
2. **Convergence study**: the set's method at dt in {2e-4, 1.25e-4, 1e-4, 5e-5, 2.5e-5} (or
   ``--steps``; a diverged run is reported as such) against the adaptive reference
   (scipy DOP853, rtol 1e-10, atol 1e-12, inputs at the solver's own times), over the first
   ``--duration`` s (default 0.2 s): the largest error of head rotation (rad) and of the head CG
   position (m) at the 1 ms records, relative to the range of each, and of the head CG
   acceleration relative to its peak. Each run is timed (wall s per simulated s, same process).

JSON to stdout and to ``--json`` (default benchmarks/results/stability.json). The step each
set ships with is chosen from this study (docs/performance.md).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import emit  # noqa: E402  (benchmarks/ is not a package)

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "nbdl-15g-1635"
PEAK_TIMES = (0.10, 0.104, 0.12, 0.14, 0.16)
STEPS = (2.0e-4, 1.25e-4, 1.0e-4, 5.0e-5, 2.5e-5)


def rk4_amplification(z: complex) -> float:
    """|R(z)| of classical RK4, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24."""
    return abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24)


def rk4_limit(lams: np.ndarray, amplification=rk4_amplification) -> float:
    """Largest step h (s) with |R(h λ)| ≤ 1 for every eigenvalue λ (1/s) of Re λ < 0 (bisection
    along each ray from 0; eigenvalues with Re λ ≥ 0 are physical growth and are skipped)."""
    hmax = math.inf
    for lam in lams:
        if lam.real >= -1e-9 * max(1.0, abs(lam)) or abs(lam) < 1e-6:
            continue
        lo, hi = 0.0, 10.0 / abs(lam)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if amplification(mid * lam) <= 1.0 + 1e-12:
                lo = mid
            else:
                hi = mid
        hmax = min(hmax, lo)
    return hmax


def jacobian(f, y: np.ndarray, rel: float = 1e-7) -> np.ndarray:
    """Central-difference Jacobian of f at y, step rel·max(|y_j|, 1e-3)."""
    m = y.size
    J = np.zeros((m, m))
    for j in range(m):
        h = rel * max(abs(y[j]), 1e-3)
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        J[:, j] = (f(yp) - f(ym)) / (2 * h)
    return J


def summarize(lams: np.ndarray) -> dict:
    i = int(np.argmax(np.abs(lams)))
    k = int(np.argmin(lams.real))
    return {"largest_modulus": [float(lams[i].real), float(lams[i].imag)],
            "most_negative_real": float(lams[k].real),
            "largest_imag": float(np.max(np.abs(lams.imag))),
            "unstable_real_max": float(np.max(lams.real)),
            "rk4_limit_s": rk4_limit(lams)}


def study(set_name: str, duration: float, convergence: bool, scenario: str = SCENARIO,
          steps: tuple[float, ...] = STEPS) -> dict:
    from headneck import Simulator, compile_model, load_parameters, simulate
    from headneck.mechanics.dynamics import rhs
    from headneck.mechanics.reference import solve_reference
    from headneck.scenarios import get_scenario
    from headneck.mechanics.simulator import pad_inputs

    sc = get_scenario(scenario)
    model = compile_model(load_parameters(set_name))
    kw = dict(impact_point=sc.impact_point, gravity=sc.gravity, rigid_base=sc.rigid_base)
    sim = Simulator(model, **kw)
    O, A, S = sim.options, model.arrays, sim._scratch

    def f_at(t: float):
        u = np.ascontiguousarray(pad_inputs(sc.inputs(np.array([t]))[0]))

        def f(y):
            out = np.zeros(model.n_state)
            rhs(np.ascontiguousarray(y), u, O, A, S, out)
            return out
        return f

    res: dict = {"set": set_name, "scenario": scenario, "dt_default_s": model.dt,
                 "method": model.method, "n_state": model.n_state}
    # the onset latch (time since the onset, the last state of a set with drives) is a switch,
    # not a continuous state: its column is left out of the Jacobian
    latch = model.n_state - 1 if model.drive_names else None

    def eigvals(f, y):
        J = jacobian(f, y)
        if latch is not None:
            J[:, latch] = 0.0
        return np.linalg.eigvals(J)

    y0 = sim.initial_state()
    eig = {"rest": summarize(eigvals(f_at(0.0), y0))}
    # the states of a run at a quarter of the set's step (RK4 at the set's own step is outside
    # its stability region near 104 ms on `active`: docs/performance.md section 1)
    r = simulate(model, sc.inputs, max(PEAK_TIMES) + 1e-3, dt=model.dt / 4, record_dt=1e-3, **kw)
    for tp in PEAK_TIMES:
        i = int(round(tp / 1e-3))
        eig[f"t={tp * 1e3:.0f}ms"] = summarize(eigvals(f_at(r.time[i]), r.states[i]))
    res["eigen"] = eig
    res["rk4_limit_s"] = min(v["rk4_limit_s"] for v in eig.values())
    if not convergence:
        return res

    rec = 1e-3
    n = int(round(duration / rec))
    t_eval = np.arange(n + 1) * rec
    opts = sim.options
    t0 = time.perf_counter()
    Yref = solve_reference(model, sc.inputs, n * rec, t_eval, y0=y0, options=opts)
    t_ref = time.perf_counter() - t0
    names = sim.output_names
    Uref = pad_inputs(sc.inputs(t_eval))
    Oref = sim.output_series(Yref, Uref)
    ih = {k: names.index(k) for k in ("head.theta", "head.x", "head.z", "head.a_res")}
    rng = {k: float(np.ptp(Oref[:, i])) for k, i in ih.items()}
    peak_a = float(np.max(np.abs(Oref[:, ih["head.a_res"]])))
    rows = []
    for dt in steps:
        row = {"dt_s": dt}
        try:
            simulate(model, sc.inputs, 0.01, dt=dt, record_dt=rec, **kw)    # warm
            t0 = time.perf_counter()
            rr = simulate(model, sc.inputs, n * rec, dt=dt, record_dt=rec, **kw)
            wall = time.perf_counter() - t0
        except Exception as e:  # noqa: BLE001 - a diverged step is a result
            row["error"] = str(e).splitlines()[0]
            rows.append(row)
            continue
        O_ = rr.values
        row["wall_per_sim_s"] = wall / (n * rec)
        row["err_head_theta_rad"] = float(np.max(np.abs(O_[:, ih["head.theta"]] - Oref[:, ih["head.theta"]])))
        row["err_head_theta_rel_range"] = row["err_head_theta_rad"] / rng["head.theta"]
        ex = np.hypot(O_[:, ih["head.x"]] - Oref[:, ih["head.x"]], O_[:, ih["head.z"]] - Oref[:, ih["head.z"]])
        row["err_head_pos_m"] = float(np.max(ex))
        row["err_head_a_rel_peak"] = float(np.max(np.abs(O_[:, ih["head.a_res"]] - Oref[:, ih["head.a_res"]]))) / peak_a
        rows.append(row)
    res["convergence"] = {"duration_s": n * rec, "reference": "DOP853 rtol 1e-10 atol 1e-12",
                          "reference_wall_s": t_ref, "head_theta_range_rad": rng["head.theta"],
                          "head_a_res_peak": peak_a, "runs": rows}
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", nargs="+", default=["active", "reber1979"])
    ap.add_argument("--duration", type=float, default=0.2)
    ap.add_argument("--no-convergence", action="store_true")
    ap.add_argument("--scenarios", nargs="+", default=[SCENARIO])
    ap.add_argument("--steps", nargs="+", type=float, default=list(STEPS))
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "stability.json")
    args = ap.parse_args(argv)
    out = {"scenarios": args.scenarios,
           "sets": [study(s, args.duration, not args.no_convergence, sc, tuple(args.steps))
                    for s in args.sets for sc in args.scenarios]}
    return emit(out, args.json)


if __name__ == "__main__":
    sys.exit(main())
