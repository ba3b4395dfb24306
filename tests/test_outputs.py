"""The output kernel writes exactly the slots output_spec names: every one of them, none beyond."""
from __future__ import annotations

import numpy as np
import pytest

from headneck import Simulator
from headneck.mechanics.outputs import evaluate, evaluate_series, output_spec
from headneck.scenarios import get_scenario
from headneck.mechanics.simulator import pad_inputs


@pytest.fixture(scope="module")
def loaded_state(model):
    """A state 20 ms into Landkof's head impact (elements stretched, the head moving)."""
    sc = get_scenario("landkof-1976")
    sim = Simulator(model, impact_point=sc.impact_point)
    for k in range(20):
        sim.step(1e-3, sc.inputs(np.array([k * 1e-3]))[0])
    return sim.y.copy(), pad_inputs(sc.inputs(np.array([0.02]))[0])


@pytest.mark.parametrize("detail", [False, True])
def test_evaluate_fills_exactly_the_named_slots(model, loaded_state, detail):
    y, u = loaded_state
    sim = Simulator(model, impact_point=get_scenario("landkof-1976").impact_point, detail=detail)
    names, units = output_spec(model, detail)
    assert len(names) == len(set(names)) == len(units) == len(sim.output_names)
    extra = 7
    out = np.full(len(names) + extra, np.nan)           # NaN: not written
    evaluate(y, u, sim.options, model.arrays, sim._layout, sim._scratch, sim._ydot, out, detail)
    unwritten = [names[i] for i in np.flatnonzero(np.isnan(out[:len(names)]))]
    assert not unwritten, unwritten
    assert np.all(np.isnan(out[len(names):])), "evaluate wrote past the named slots"
    np.testing.assert_array_equal(out[:len(names)], sim.outputs(y=y, u=u))
    series = np.full((2, len(names) + extra), np.nan)
    evaluate_series(np.vstack([y, y]), np.vstack([u, u]), sim.options, model.arrays, sim._layout,
                    sim._scratch, sim._ydot, series, detail)
    np.testing.assert_array_equal(series[:, :len(names)], np.vstack([out[:len(names)]] * 2))
    assert np.all(np.isnan(series[:, len(names):]))


def test_segment_poses_are_the_state(model, loaded_state):
    """seg.<segment>.x/z/theta: every segment's CG (global) and rotation, in the state's order."""
    y, u = loaded_state
    sim = Simulator(model)
    out = dict(zip(sim.output_names, sim.outputs(y=y, u=u)))
    segs = model.segment_names
    assert [n for n in sim.output_names if n.startswith("seg.")] == \
        [f"seg.{s}.{q}" for s in segs for q in ("x", "z", "theta")]
    for i, s in enumerate(segs):
        assert (out[f"seg.{s}.x"], out[f"seg.{s}.z"], out[f"seg.{s}.theta"]) == tuple(y[3 * i:3 * i + 3])
    assert out["seg.head.theta"] == out["head.theta"] != 0.0
    assert out["seg.T1.x"] == out["t1.x"] and out["seg.T3.z"] == out["torso.z"]
    units = dict(zip(sim.output_names, sim.output_units))
    assert units["seg.C4.x"] == "m" and units["seg.C4.theta"] == "rad"
