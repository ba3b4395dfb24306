"""Run a built-in crashsim scenario from Python and read its criteria.

    python examples/run_scenario_api.py [SCENARIO]

Same as ``crashsim run SCENARIO`` without the files: crashsim.scenario.load_scenario builds the
system (FMUs from build/out or $CRASHSIM_FMU_DIR), crashsim.run.simulate co-simulates it,
crashsim.analysis.criteria evaluates headneck.analysis.criteria on the HeadNeck outputs.
"""
import math
import os
import sys

from crashsim import analysis
from crashsim.run import simulate
from crashsim.scenario import load_scenario

name = sys.argv[1] if len(sys.argv) > 1 else "euroncap-whiplash-medium"
overrides = {}
if "CRASHSIM_EXAMPLE_DURATION" in os.environ:
    overrides["duration"] = float(os.environ["CRASHSIM_EXAMPLE_DURATION"])
for backset in (0.03, 0.09):
    sc = load_scenario(name, {**overrides, "seat.hr.backset": backset})
    r, _ = simulate(sc)
    c = analysis.criteria(r)
    th = r["HeadNeck.head_rel.theta"]
    print(f"{name}, backset {backset * 1e3:.0f} mm: head extension {math.degrees(th.min()):.1f} deg, "
          f"NIC {c['whiplash']['NIC']:.1f} m2/s2, Nkm {c['neck']['Nkm']:.2f}, HIC15 {c['head']['HIC15']:.1f}"
          + (f" (error: {r.error})" if r.error else ""))
