"""Validation report and its building blocks: the generator end to end on one paper case and one
NBDL subject, nRMS on a hand case, the energy balance of a short Run 3, the tissue helpers on a
synthetic Result, and the output-name documentation covering every output."""
import math
import re

import numpy as np
import pytest

from headneck import Simulator, load_parameters, simulate
from headneck.analysis import tissue
from headneck.cli import main
from headneck.scenarios import get_scenario
from headneck.mechanics.simulator import Result
from headneck.validation import (energy_balance, generate_report, nrms, output_pattern)


@pytest.mark.slow
def test_report_generator_writes_md_and_pngs(tmp_path, model):
    notes = tmp_path / "notes.md"
    notes.write_text("Hand-written analysis, line one.\n\nParagraph two.\n")
    md = generate_report(tmp_path / "out", model=model, paper_cases=("ewing-thomas-1972",),
                         subjects=("1635",), verification=False, notes=notes,
                         log=lambda s: None, calibration=False)
    text = md.read_text()
    assert md == tmp_path / "out" / "validation.md"
    assert text.startswith("<!-- GENERATED FILE: do not edit by hand. -->")
    assert "`headneck validate`" in text
    assert "Why the model misses" in text and notes.read_text().strip() in text
    rows = [l for l in text.splitlines() if l.startswith("| head rotation rel. T1 peak |")]
    assert len(rows) == 2                                  # one target row per parameter set
    for row in rows:                                       # a verdict that agrees with its error
        cell = row.split("|")[2].strip()
        err = float(cell[2:].split("%")[0])
        assert cell[0] == ("✓" if abs(err) <= 15 else "✗"), row
    assert "| largest ligament stress (Fig. 16) | 10 MPa |" in text   # the Run 3 table
    links = re.findall(r"!\[[^\]]*\]\((validation/[^)]+\.png)\)", text)
    assert len(links) >= 8
    for link in links:
        p = tmp_path / "out" / link
        assert p.is_file() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", link
    pngs = {p.name for p in (tmp_path / "out" / "validation").glob("*.png")}
    assert pngs == {link.split("/")[1] for link in links}   # no stray figures


def test_cli_has_validate():
    assert main(["validate", "--help"]) == 0


def test_nrms_hand_case():
    t_ref, y_ref = [0.0, 1.0, 2.0], [0.0, 2.0, 0.0]           # range 2
    t_mod = [0.0, 0.5, 1.0, 1.5, 2.0]
    # model 1 above everywhere (interpolated at the reference times): RMS 1, nRMS 0.5
    assert nrms(t_mod, [1.0, 2.0, 3.0, 2.0, 1.0], t_ref, y_ref, window=(0.0, 2.0)) == pytest.approx(0.5)
    # model zero: errors 0, -2, 0 -> RMS sqrt(4/3), over range 2
    assert nrms(t_mod, np.zeros(5), t_ref, y_ref, window=(0.0, 2.0)) == pytest.approx(math.sqrt(4 / 3) / 2)
    # the window keeps the reference samples inside it (t = 0 and 1): errors 0 and -2, range 2
    assert nrms(t_mod, np.zeros(5), t_ref, y_ref, window=(0.0, 1.0)) == pytest.approx(math.sqrt(2) / 2)
    assert nrms(t_ref, y_ref, t_ref, y_ref, window=(0.0, 2.0)) == 0.0
    with pytest.raises(ValueError):
        nrms(t_mod, np.zeros(5), t_ref, [1.0, 1.0, 1.0], window=(0.0, 2.0))   # zero range
    with pytest.raises(ValueError):
        nrms(t_mod, np.zeros(5), t_ref, y_ref, window=(5.0, 6.0))             # empty window


@pytest.mark.slow
def test_energy_balance_short_run3(model):
    sc = get_scenario("ewing-thomas-1972")
    r = simulate(model, sc.inputs, 0.1, record_dt=1e-4)
    eb = energy_balance(model, r, sc.impact_point, inputs=sc.inputs)
    assert eb.work_in[-1] > 100.0                            # J: a real energy flow
    assert np.all(eb.dissipated[1:] >= -1e-9) and eb.elastic[-1] > 0.0
    assert eb.relative < 0.01, eb.relative                 # < 1 % of the input work
    assert eb.relative_internal < 0.01, eb.relative_internal   # and of the deformation energy
    # the trapezoidal fallback (no input function) balances too on this smooth input
    assert energy_balance(model, r, sc.impact_point).relative < 0.01


def _synthetic_result():
    t = np.linspace(0.0, 1.0, 11)
    tri = 1.0e6 * (1.0 - np.abs(t - 0.5) / 0.5)              # 0 -> 1 MPa at 0.5 s -> 0
    low = 0.4e6 * np.ones_like(t)
    names, cols = [], []
    for nm, s in (("A.C4_C5", tri), ("B.C4_C5", low)):
        names += [f"ligament.{nm}.force", f"ligament.{nm}.stress", f"ligament.{nm}.strain"]
        cols += [s * 1e-5, s, s / 1e6]
    names += ["cord.C4_C5.strain", "angle.C4_C5", "disk.C4_C5.shear", "disk.C4_C5.axial",
              "disk.C4_C5.moment", "facet.C4_C5.force", "facet.C4_C5.contact"]
    f = np.where(t > 0.55, 100.0, 0.0)
    cols += [t, 2 * t, -t, t, 0 * t, f, (f > 0).astype(float)]
    return Result(t, np.column_stack(cols), tuple(names), ("1",) * len(names),
                  np.zeros((t.size, 66)), np.zeros((t.size, 5)))


def test_tissue_time_above_synthetic():
    r = _synthetic_result()
    # the triangle is above 0.5 MPa from 0.25 s to 0.75 s: crossings interpolated, exactly 0.5 s
    assert tissue.time_above(r.time, r["ligament.A.C4_C5.stress"], 0.5e6) == pytest.approx(0.5)
    assert tissue.intervals_above(r.time, r["ligament.A.C4_C5.stress"], 0.5e6) == \
        [pytest.approx((0.25, 0.75))]
    assert tissue.time_above(r.time, r["ligament.A.C4_C5.stress"], 0.9e6) == pytest.approx(0.1)
    assert tissue.time_above(r.time, r["ligament.B.C4_C5.stress"], 0.5e6) == 0.0
    loads = tissue.element_loads(r)
    assert [e.name for e in loads] == ["A.C4_C5", "B.C4_C5"]
    a = loads[0]
    assert a.peak_stress == pytest.approx(1e6) and a.t_peak_stress == pytest.approx(0.5)
    assert a.strain_at_peak == pytest.approx(1.0) and a.ratio == pytest.approx(2.0)
    assert a.time_above == pytest.approx(0.5) and a.first_above == pytest.approx(0.25)
    assert [e.output for e in tissue.exceeding(r)] == ["ligament.A.C4_C5"]
    assert set(tissue.disk_loads(r)["C4_C5"]) == {"axial", "shear", "moment"}
    assert list(tissue.cord_strains(r)) == ["C4_C5"] and list(tissue.angles(r)) == ["C4_C5"]
    (c,) = tissue.contacts(r)
    assert c.name == "facet.C4_C5" and c.peak_force == 100.0 and c.first_contact == pytest.approx(0.6)
    assert c.contact_time == pytest.approx(0.4)
    with pytest.raises(ValueError, match="detail=True"):
        tissue.element_loads(Result(r.time, r.values[:, 6:], r.names[6:], r.units[6:],
                                    r.states, r.inputs))


def test_output_patterns_document_every_output(model):
    names = Simulator(model, detail=True).output_names
    missing = [n for n in names if output_pattern(n) is None]
    assert not missing, missing
    assert output_pattern("ligament.SSL.C6_C7.stress") == "ligament.<name>.stress"
    assert output_pattern("ligament.max_stress") == "ligament.max_stress"
    assert output_pattern("disk.C4_C5.axial") == "disk.<level>.axial"


def test_calibration_criteria_and_leave_one_out():
    """headneck.validation.calibration: by "objective" the least mean objective on the fitted
    subjects wins; by "targets" the most targets met, the objective breaking a tie; the subjects
    left out count in neither; loso fits on the others and scores the one left out; an unknown
    criterion is an error naming the choices."""
    from headneck.validation import calibration as cal
    table = {"a": {"s1": (1.0, 5), "s2": (1.0, 5), "s3": (0.1, 8)},
             "b": {"s1": (5.0, 6), "s2": (5.0, 6), "s3": (9.0, 0)},
             "c": {"s1": (3.0, 6), "s2": (3.0, 6), "s3": (9.0, 0)}}
    assert cal.best(table, ["s1", "s2"], "targets") == "c"          # 12 each for b and c: objective
    assert cal.best(table, ["s1", "s2", "s3"], "targets") == "a"    # 18 against 12
    assert cal.best(table, ["s1", "s2"], "objective") == "a"        # 1.0 against 3.0 and 5.0
    assert cal.best(table, ["s3"], "objective") == "a"
    assert cal.best(table, ["s1", "s2"]) == cal.best(table, ["s1", "s2"], cal.CRITERION)
    pred = cal.loso(table, ["s1", "s2", "s3"], "targets")
    assert pred["s3"] == ("c", 0, 9.0)                              # fitted on s1, s2 only
    assert pred["s1"] == ("a", 5, 1.0)                              # s2 + s3: a 13, b/c 6
    assert cal.loso(table, ["s1", "s2", "s3"], "objective")["s3"] == ("a", 8, 0.1)
    rows = {r[0].split()[0]: r for r in cal.compare(table, ["s1", "s2", "s3"])}
    assert rows["targets"][2].startswith("10 of 24 (5 / 5 / 0)")    # a, a, c
    assert rows["objective"][2].startswith("18 of 24 (5 / 5 / 8)")  # a every time
    with pytest.raises(ValueError, match="objective"):
        cal.best(table, ["s1"], "count")
    # a failed run (FAILED, 0 targets) or a NaN objective never wins; a fit needs subjects
    bad = {"ok": {"s1": (3.0, 5), "s2": (3.0, 5), "s3": (3.0, 5)},
           "crash": {"s1": (cal.FAILED, 0), "s2": (0.1, 8), "s3": (0.1, 8)},
           "nan": {"s1": (float("nan"), 8), "s2": (0.1, 8), "s3": (0.1, 8)}}
    for by in cal.CRITERIA:
        assert cal.best(bad, ["s1", "s2", "s3"], by) == "ok"
        assert cal.best(dict(reversed(bad.items())), ["s1", "s2", "s3"], by) == "ok"
    with pytest.raises(ValueError, match="no subject"):
        cal.best(table, [])
    # only an accepted point (the set's step converged there) is taken: the next best otherwise
    assert cal.best(table, ["s1", "s2"], "objective", accept=lambda k: k != "a") == "c"
    assert cal.ranking(table, ["s1", "s2"], "objective") == ["a", "c", "b"]
    assert cal.loso(table, ["s1", "s2", "s3"], "objective", lambda k: k != "a")["s3"] == ("c", 0, 9.0)
    with pytest.raises(ValueError, match="no grid point"):
        cal.best(table, ["s1"], accept=lambda k: False)
    with pytest.raises(ValueError, match="two subjects"):
        cal.loso(table, ["s1"])

@pytest.mark.slow
def test_calibration_takes_only_points_where_the_step_is_converged():
    """headneck.validation.calibration.step_check: the shipped point passes (ARK4 at 10⁻⁴ s
    within 10⁻⁴ rad of 2.5×10⁻⁵ s on every subject; about 2×10⁻⁶ rad), the grid point with both
    drives at 1.0, τ_act 10 ms and v_max 6 does not (about 5×10⁻³ rad on 1637: the upper neck's
    modes outrun the step there)."""
    from headneck.nbdl import list_subjects
    from headneck.validation import calibration as cal
    ps = load_parameters("active")
    act = ps.activation
    shipped = (act["delay"].value, act["drives"]["flexors"]["level"].value,
               act["drives"]["extensors"]["level"].value, act["tau_act"].value,
               ps.laws["hill"]["v_max"].value)
    accept = cal.step_check(ps, list_subjects())
    assert accept(shipped)
    assert not accept((shipped[0], 1.0, 1.0, 0.010, 6.0))
