"""Error-controlled ARK4(3) on `active` (issue 12, goal 1): a prototype controller in Python
around the compiled fixed step `integrators.imex_step`, with Kennedy & Carpenter's (2003) embedded
third-order weights b̂ of ARK4(3)6L[2]SA, e = b − b̂ on both parts' stage derivatives, the
controller of `integrators.rk_adaptive` (RMS error over atol + rtol|y|, factor 0.2-5, no growth
after a rejection), steps ending on the 1 ms records. Prints, on nbdl-15g-1635 over 0.25 s, the
steps (accepted, rejected) and the head-rotation error against ARK4 at 1.25e-5 s, beside the
fixed ARK4 steps. Counts steps, not time (the controller is Python).

    python benchmarks/bench_ark43.py [--rtol 1e-3 1e-4 1e-5] [--hmax 1e-3]
"""
from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from headneck import Simulator, compile_model, load_parameters
from headneck.mechanics.dynamics import N_INPUTS
from headneck.mechanics.integrators import ARK4, imex_step
from headneck.mechanics.simulator import pad_inputs
from headneck.scenarios import NBDL_PREFIX, get_scenario

#: Kennedy & Carpenter (2003), ARK4(3)6L[2]SA: the embedded third-order weights (both parts).
B_HAT = np.array([4586570599 / 29645900160, 0.0, 178811875 / 945068544, 814220225 / 1159782912,
                  -3700637 / 11593932, 61727 / 225920])
DURATION, RECORD = 0.25, 1e-3


def run(model, sc, dt: float, rtol: float | None = None, hmax: float = 1e-3):
    """(states at the records, accepted, rejected): fixed ARK4 at dt, or adaptive from dt."""
    sim = Simulator(model, dt=dt, gravity=sc.gravity, impact_point=sc.impact_point,
                    base="prescribed", rigid_base=sc.rigid_base, method="ARK4")
    y, S, I, c, e = sim.y.copy(), sim._scratch, sim._iscratch, ARK4.c, ARK4.b - B_HAT
    args = (sim.options, model.arrays, ARK4.A, ARK4.AI, ARK4.b, S, I)
    t, h, out, acc, rej, last_rej = 0.0, dt, [y.copy()], 0, 0, False
    for r in range(1, int(round(DURATION / RECORD)) + 1):
        t_end = r * RECORD
        while t < t_end - 1e-12:
            hs = min(h, hmax, t_end - t) if rtol else min(dt, t_end - t)
            last = t + hs >= t_end - 1e-12
            U = pad_inputs(np.asarray(sc.inputs(t + c * hs), float)).reshape(len(c), N_INPUTS)
            yn = y.copy()
            imex_step(yn, hs, U, *args)
            if rtol is None:
                y, t, acc = yn, t + hs, acc + 1
                continue
            scale = 1e-2 * rtol + rtol * np.maximum(np.abs(y), np.abs(yn))
            err = math.sqrt(np.mean((hs * (e @ (S.k + I.kI)) / scale) ** 2))
            if err <= 1.0:
                y, t, acc = yn, t + hs, acc + 1
                fac = 5.0 if err == 0 else min(5.0, max(0.2, 0.9 * err ** -0.25))
                fac = min(fac, 1.0) if last_rej else fac
                h = hs * fac if (not last or fac < 1) else max(h, hs * fac)
                last_rej = False
            else:
                rej, h, last_rej = rej + 1, hs * max(0.2, 0.9 * err ** -0.25), True
        out.append(y.copy())
    return np.array(out), acc, rej


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rtol", type=float, nargs="+", default=[1e-3, 1e-4, 1e-5])
    ap.add_argument("--hmax", type=float, default=1e-3)
    a = ap.parse_args(argv)
    model = compile_model(load_parameters("active"))
    sc = get_scenario(NBDL_PREFIX + "1635")
    k = 3 * (model.n_segments - 1) + 2          # head rotation
    ref = run(model, sc, 1.25e-5)[0][:, k]
    for dt in (1e-4, 2e-4):
        Y, acc, _ = run(model, sc, dt)
        print(f"ARK4 fixed {dt:g} s: {acc} steps, head rotation error {np.abs(Y[:, k] - ref).max():.2e} rad")
    for rtol in a.rtol:
        Y, acc, rej = run(model, sc, 1e-4, rtol, a.hmax)
        print(f"ARK4(3) rtol {rtol:g}, atol {1e-2 * rtol:g}, hmax {a.hmax:g} s: {acc} accepted, {rej} rejected, "
              f"error {np.abs(Y[:, k] - ref).max():.2e} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
