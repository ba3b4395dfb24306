"""SSP 1.0 files: round trip, schema validity, and one system in three masters.

The three-master check runs the Euro NCAP medium rear scenario (Sled + Seat + HeadNeck, head
restraint contact, 120 ms at 0.5 ms) from one exported .ssp in crashsim (Jacobi), libcosimpy
(CosimExecution.from_ssp_file) and fmpy.ssp.simulate_ssp. All three are fixed-step Jacobi
masters driving the same FMUs with the same inputs, so head rotation must agree to round-off:
the stated tolerance is 1e-6 rad (6e-5 deg) on HeadNeck.head_rel.theta over the whole run
(measured: ~1e-15 rad), which a one-step shift in any master's exchange (~1e-2 rad here)
or an unapplied parameter binding would exceed by orders of magnitude.
"""
from __future__ import annotations

import zipfile

import numpy as np
import pytest

TOL_RAD = 1e-6


@pytest.fixture(scope="module")
def rear_ssp(fmus, tmp_path_factory):
    from crashsim import ssp
    from crashsim.scenario import load_scenario
    sc = load_scenario("euroncap-whiplash-medium", {"duration": 0.12, "step": 5e-4,
                                                     "seat.hr.backset": 0.04})
    path = tmp_path_factory.mktemp("ssp") / "rear.ssp"
    return ssp.write_ssp(sc.system(fmus), path, name=sc.name, algorithm="jacobi"), sc


def test_ssp_round_trip(rear_ssp, fmus):
    from crashsim import ssp
    from crashsim.master import resolve_initial
    path, sc = rear_ssp
    raw = sc.system(fmus)
    assert raw.initial  # the seat's posture comes from HeadNeck's initialization ...
    system = resolve_initial(raw)  # ... and SSP 1.0 stores it as the values it takes
    assert {c.dst_var for c in raw.initial} <= set(system.component("Seat").parameters)
    back, settings = ssp.read_ssp(path)
    assert [c.name for c in back.components] == [c.name for c in system.components]
    for a, b in zip(system.components, back.components):
        assert b.parameters == a.parameters  # floats are written with repr: exact
        assert b.fmu.endswith(f"resources/{a.fmu.split('/')[-1]}")
    assert back.connections == system.connections
    assert (back.start, back.stop, back.step) == (system.start, system.stop, system.step)
    assert settings["algorithm"] == "jacobi"
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        text = z.read("SystemStructure.ssd").decode()
    assert {"SystemStructure.ssd", "resources/Sled.fmu", "resources/Seat.fmu",
            "resources/HeadNeck.fmu"} <= names
    for tag in ("<ssd:SystemStructureDescription", "<ssd:Component", "<ssc:Real", "<ssv:Parameter",
                "<ssd:Connection ", "<osp:FixedStepAlgorithm"):
        assert tag in text


def test_ssp_validates_against_the_ssp1_schema(rear_ssp):
    from fmpy.ssp.ssd import read_ssd
    ssd = read_ssd(str(rear_ssp[0]), validate=True)
    assert {e.name for e in ssd.system.elements} == {"Sled", "Seat", "HeadNeck"}
    assert len(ssd.system.connections) == 12


def test_three_masters_agree_on_head_rotation(rear_ssp):
    from crashsim import compare
    var = "HeadNeck.head_rel.theta"
    res = compare.three_masters(str(rear_ssp[0]), [var, "Seat.hr.force"])
    t0, ref = res["crashsim"][0], res["crashsim"][1][var]
    assert np.max(np.abs(ref)) > np.radians(10.0)   # the head moves
    assert res["crashsim"][1]["Seat.hr.force"].max() > 100.0  # through head-restraint contact
    for name in ("libcosim", "fmpy.ssp"):
        t, d = res[name]
        assert np.allclose(t, t0, rtol=0, atol=1e-12)
        err = np.max(np.abs(d[var] - ref))
        assert err < TOL_RAD, f"{name}: max |delta head_rel.theta| = {err:.3g} rad"


def test_torso_table_cannot_be_exported(fmus, tmp_path):
    from crashsim import ssp
    from crashsim.scenario import load_scenario
    sc = load_scenario("nbdl-15g-1635", {"duration": 0.01})
    with pytest.raises(ssp.SSPError, match="torso-table"):
        ssp.write_ssp(sc.system(fmus), tmp_path / "x.ssp")
