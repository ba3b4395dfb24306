"""Issue 11, library side: each malformed input of the issue gives the project's error in one
line naming the file (and line, column, element or field), the run-size bounds refuse up front,
the scale table is one, and stresses stay finite for every accepted scale."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from headneck import limits
from headneck.cli import main
from headneck.errors import ParameterError, ResourceLimitError, ScenarioError, SimulationError
from headneck.mechanics.model import compile_model
from headneck.nbdl import load_subject
from headneck.mechanics.params import (DEFAULT_FILE, SCALE_FACTORS, apply_scale_factors, check_factor,
                             load_parameters, parse_parameters, scale)
from headneck.schema import MAX_DEPTH, short
from headneck.mechanics.simulator import Simulator, simulate

SRC = DEFAULT_FILE.read_text()
NBDL = Path(__file__).resolve().parents[1] / "headneck" / "data" / "nbdl-15g-frontal" / "subject-1635.csv"


def _one_line_error(path: Path, *needles: str) -> str:
    with pytest.raises(ParameterError) as e:
        load_parameters(path)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    for n in needles:
        assert n in msg, (n, msg)
    return msg


def _cli_error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("headneck: error: "), err
    return err[0]


# ---- parameter files ---------------------------------------------------------------------------
def test_non_utf8_byte_names_line_and_column(tmp_path):
    p = tmp_path / "latin1.toml"
    i = SRC.index('name = "reber1979"')
    p.write_bytes(SRC[:i].encode() + b"\xe9" + SRC[i:].encode())
    line = SRC[:i].count("\n") + 1
    _one_line_error(p, f"line {line}, column 1", "not UTF-8", "0xe9")


def test_deep_nesting_is_refused(tmp_path):
    for depth in (1000, MAX_DEPTH + 1):
        p = tmp_path / f"deep{depth}.toml"
        p.write_text(f"x = {'[' * depth}{']' * depth}\n" + SRC)
        _one_line_error(p, "nested deeper than the limit", str(MAX_DEPTH))


@pytest.mark.parametrize("digits", [309, 400, 5000])
def test_huge_integer_literal(tmp_path, digits):
    p = tmp_path / "bigint.toml"
    p.write_text(SRC.replace("value = 3.454,", f"value = {'9' * digits},", 1))
    msg = _one_line_error(p)
    assert len(msg) < 300 and ("head" in msg or "TOML" in msg), msg


@pytest.mark.parametrize("old,new,needles", [
    ('segment = "C4"', 'segment = ["C4"]', ("b.segment", "expected a non-empty string", "array")),
    ('segment = "C4"', 'segment = {a = 1}', ("segment", "table")),
    ('name = "T3"', 'name = ["T3"]', ("segments[0]", "name", "array")),
    ('name = "T3"', 'name = {x = 1}', ("segments[0]", "name", "table")),
    ('upper = "C4"', 'upper = ["C4"]', ("upper", "array")),
    ('option = "endplate_contact"', 'option = [1]', ("option", "array")),
    ('enabled = false', 'enabled = "no"', ("options.endplate_contact", "enabled", "true or false")),
])
def test_field_of_the_wrong_type(tmp_path, old, new, needles):
    assert old in SRC, old
    p = tmp_path / "typed.toml"
    p.write_text(SRC.replace(old, new, 1))
    _one_line_error(p, *needles)


def test_missing_landmarks_fail_at_load(tmp_path):
    p = tmp_path / "nolandmarks.toml"
    p.write_text(re.sub(r'\[\[landmarks\]\]\nname = "[^"]*"\npoint = [^\n]*\n', "", SRC))
    _one_line_error(p, "landmarks", "occipital_condyle", "c7_t1", "neck.upper")


def test_unreadable_paths(tmp_path):
    _one_line_error(tmp_path, "cannot read parameter file")       # a folder
    with pytest.raises(ParameterError, match="NUL"):
        load_parameters("bad\x00name.toml")
    with pytest.raises(ParameterError) as e:
        load_parameters("x" * 5000 + ".toml")
    assert "\n" not in str(e.value) and len(str(e.value)) < 300


def test_law_constants_that_a_law_divides_by_must_be_positive():
    import copy
    from headneck.schema import tomllib   # tomllib, or tomli on Python 3.10
    active = tomllib.loads((DEFAULT_FILE.parent / "active.toml").read_text())
    for law, key in (("hill", "gamma"), ("hill", "v_max"), ("hill", "a_f"), ("hill", "sigma_max")):
        doc = copy.deepcopy(active)
        doc["laws"][law][key]["value"] = 0.0
        with pytest.raises(ParameterError, match=rf"laws\.{law}: {key}\.value: 0\.0 outside"):
            parse_parameters(doc, "active.toml")
    doc = copy.deepcopy(active)
    doc["activation"]["tau_act"]["value"] = 0
    with pytest.raises(ParameterError, match=r"activation: tau_act\.value"):
        parse_parameters(doc, "active.toml")
    doc = copy.deepcopy(active)
    doc["laws"]["hill"]["f_len"]["value"] = 0.9    # kappa < 0: the eccentric branch would divide by 0
    with pytest.raises(ParameterError, match="f_len"):
        parse_parameters(doc, "active.toml")


def test_parse_parameters_rejects_non_tables_and_odd_keys(raw):
    with pytest.raises(ParameterError, match="expected a table"):
        parse_parameters([1, 2], "x.toml")
    raw["options"][7] = {"enabled": True, "description": "x"}
    with pytest.raises(ParameterError, match="not a non-empty string"):
        parse_parameters(raw, "x.toml")


def test_messages_are_short_for_huge_values(raw):
    raw["muscles"][0]["area"]["value"] = "x" * 10_000_000
    with pytest.raises(ParameterError) as e:
        parse_parameters(raw, "x.toml")
    assert len(str(e.value)) < 400
    assert short(10 ** 5000) == "an integer of thousands of digits"
    assert short(10 ** 400) == "an integer of 401 digits"


# ---- scale factors -----------------------------------------------------------------------------
@pytest.mark.parametrize("factor", [0, 0.0, -1, float("nan"), float("inf"), 10 ** 400, True, "2"])
def test_scale_factor_must_be_finite_and_positive(params, factor):
    with pytest.raises(ParameterError, match="scale factor must be"):
        scale(params, "muscles", "area", factor)
    with pytest.raises(ParameterError, match="scale.muscle_area"):
        apply_scale_factors(params, {"scale.muscle_area": factor})


def test_scaled_values_stay_inside_the_bounds(params):
    with pytest.raises(ParameterError, match=r"area: .* outside the physical bounds"):
        scale(params, "ligaments", "area", 1e-300)
    with pytest.raises(ParameterError, match="scale.ligament_area=1e-300"):
        apply_scale_factors(params, {"scale.ligament_area": 1e-300})


@pytest.mark.parametrize("opt", ["muscles.area=0", "ligaments.area=0", "muscles.area=-1",
                                 "ligaments.area=1e-300", "muscles.area=nan", "muscles.area=1e400"])
def test_cli_refuses_scales_that_would_give_non_finite_stress(tmp_path, capsys, opt):
    assert "scale" in _cli_error(capsys, ["run", "landkof-1976", "--scale", opt,
                                          "--out", str(tmp_path / "x")])
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_stress_is_finite_at_the_smallest_accepted_scale(params):
    """The smallest factor the bounds accept for muscle and ligament areas: stresses (tension /
    area) stay finite through a loaded run."""
    least = max(1e-8 / min(m.area.value for m in params.muscles),
                1e-8 / min(lg.area.value for lg in params.ligaments)) * 1.0001
    ps = apply_scale_factors(params, {"scale.muscle_area": least, "scale.ligament_area": least})
    sim = Simulator(compile_model(ps), dt=1e-4)
    for _ in range(20):
        try:
            sim.step(1e-3, [-60.0, 0.0, 0.0, 0.0, 0.0])
        except SimulationError:
            break
        out = sim.outputs()
        assert np.all(np.isfinite(out))
    stress = [n for n in sim.output_names if n.endswith("max_stress")]
    assert stress and all(np.isfinite(sim.outputs()[sim.output_names.index(n)]) for n in stress)


def test_one_scale_table_for_cli_fmu_and_crashsim(params):
    """The FMU's scale parameters are the library's table; crashsim has no table of its own."""
    import importlib.util   # loaded under a name of its own: the FMU tests import the package
    path = Path(__file__).resolve().parents[1] / "fmu_src" / "headneck_fmu_support" / "naming.py"
    spec = importlib.util.spec_from_file_location("naming_of_the_fmu_source", path)
    naming = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(naming)
    assert [n for n, _, _ in naming.SCALES] == [f.name for f in SCALE_FACTORS]
    assert [list(t) for _, _, t in naming.SCALES] == [list(f.targets) for f in SCALE_FACTORS]
    for src in (Path(__file__).resolve().parents[1] / "crashsim").glob("*.py"):
        assert '"scale.muscle_area"' not in src.read_text(), f"{src}: a scale table of its own"
    a = apply_scale_factors(params, {"scale.damping": 2.0, "scale.disk_stiffness": 0.5})
    b = scale(scale(scale(params, "dampers", "damping", 2.0), "muscles", "damping", 2.0),
              "springs", "stiffness", 0.5, structure="disk")
    assert a == b
    assert check_factor("x", 3) == 3.0
    with pytest.raises(ParameterError, match="no such scale factor"):
        apply_scale_factors(params, {"scale.colour": 2.0})


# ---- resource bounds ---------------------------------------------------------------------------
@pytest.mark.parametrize("opts", [["--set", "duration=1e6"], ["--dt", "1e-9"],
                                  ["--set", "duration=1e300"], ["--dt", "1e-300"],
                                  ["--dt", "5e-324"]])
def test_run_size_refused_up_front(tmp_path, capsys, opts):
    msg = _cli_error(capsys, ["run", "landkof-1976", *opts, "--out", str(tmp_path / "x")])
    assert "RK steps (limit 10,000,000)" in msg and "MB of input and record arrays (limit" in msg
    assert not (tmp_path / "x").exists()


def test_run_size_numbers(model):
    steps, mb = limits.run_size(1.0, 1e-5, 1e-4, model.n_state, 100)
    assert steps == pytest.approx(1e5)
    assert mb == pytest.approx((1e5 * 4 * limits.BYTES_PER_STAGE
                                + (1e4 + 1) * 8 * (1 + model.n_state + 100 + 7)) / 1e6)
    with pytest.raises(ResourceLimitError, match=r"2e\+07 RK steps"):
        simulate(model, lambda t: np.zeros((len(t), 5)), 2.0, dt=1e-7, record_dt=1e-4)
    with pytest.raises(SimulationError, match="longer than the run"):
        simulate(model, lambda t: np.zeros((len(t), 5)), 1e-3, dt=1e-2)
    with pytest.raises(SimulationError, match="duration must be"):
        simulate(model, lambda t: np.zeros((len(t), 5)), float("nan"))


def test_record_dt_longer_than_the_run(tmp_path, capsys):
    assert "longer than the run" in _cli_error(capsys, ["run", "landkof-1976", "--record-dt",
                                                        "1e300", "--out", str(tmp_path)])


# ---- NBDL CSV ----------------------------------------------------------------------------------
def _bad_subjects(tmp_path: Path) -> Path:
    src = NBDL.read_bytes()
    (tmp_path / "subject-9001.csv").write_bytes(src[:300] + b"\xff" + src[300:])
    lines = src.split(b"\n")
    lines[5] += b"," + b"x" * 140_000
    (tmp_path / "subject-9002.csv").write_bytes(b"\n".join(lines))
    return tmp_path


def test_nbdl_loader_errors_name_file_and_line(tmp_path):
    d = _bad_subjects(tmp_path)
    with pytest.raises(ScenarioError, match=r"subject-9001\.csv: line \d+, column \d+: .*not UTF-8"):
        load_subject("9001", d)
    with pytest.raises(ScenarioError, match=r"subject-9002\.csv: line 6: malformed CSV"):
        load_subject("9002", d)


def test_nbdl_errors_in_run_and_list(tmp_path, capsys):
    d = _bad_subjects(tmp_path)
    for sid, needle in (("9001", "not UTF-8"), ("9002", "malformed CSV")):
        msg = _cli_error(capsys, ["run", f"nbdl-15g-{sid}", "--data-dir", str(d),
                                  "--out", str(tmp_path / "o")])
        assert f"subject-{sid}.csv" in msg and needle in msg
    assert main(["list", "--data-dir", str(d)]) == 0
    out = capsys.readouterr().out.splitlines()
    bad = [ln for ln in out if ln.startswith("nbdl-15g-900")]
    assert len(bad) == 2 and all("cannot be built" in ln and ".csv: line" in ln for ln in bad)


# ---- failed runs keep what they computed --------------------------------------------------------
def test_diverging_run_with_a_user_file_writes_tables_and_error(tmp_path, capsys):
    """A user parameter file whose run diverges: results.csv, units.csv and summary.json with
    the error, its time and the last good state; then one error line."""
    p = tmp_path / "stiff.toml"
    p.write_text(SRC.replace('dt = {value = 5.0e-5,', 'dt = {value = 4.0e-3,'))
    out = tmp_path / "run"
    msg = _cli_error(capsys, ["run", "huston-1976", "--parameters", str(p), "--record-dt", "4e-3",
                              "--out", str(out)])
    assert "results up to" in msg
    s = json.loads((out / "summary.json").read_text())
    assert s["error"]["message"] in msg and s["error"]["time"] > 0
    assert s["error"]["last_good"]["state"] and s["parameter_file"] == str(p)
    assert (out / "results.csv").read_text().count("\n") >= 2
    assert (out / "units.csv").read_text().startswith("name,unit\ntime,s\n")


@pytest.mark.parametrize("name", ["reber1979", "active"])
def test_built_in_sets_give_finite_outputs_with_a_free_t1(name):
    """With T3 alone as the base (T1, T2 free), a via path whose nodes on T1 and T2 coincide at
    rest (active.toml's trapezius) must not turn into NaN forces (piece of zero length)."""
    sim = Simulator(compile_model(load_parameters(name)), detail=True)
    assert np.all(np.isfinite(sim.outputs()))
    sim.step(5e-3, [-50.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.5])
    assert np.all(np.isfinite(sim.outputs()))


def test_cosim_run_size_numbers():
    """headneck.limits.check_cosim, the bound crashsim applies to its runs (steps, substeps of
    each FMU, records of the master)."""
    from headneck import limits
    from headneck.errors import ResourceLimitError, SimulationError
    assert limits.check_cosim(0.2, 5e-4, 150, {"HeadNeck.substep": 1e-4}) == 400
    with pytest.raises(ResourceLimitError, match=r"needs 1e\+08 steps \(limit 10,000,000\)"):
        limits.check_cosim(1e4, 1e-4)
    with pytest.raises(ResourceLimitError, match=r"needs 2e\+07 substeps of HeadNeck.substep"):
        limits.check_cosim(2.0, 1e-3, 0, {"HeadNeck.substep": 1e-7})
    # 1e6 steps of 150 columns: 6,000 MB of records
    with pytest.raises(ResourceLimitError, match=r"and 6e\+03 MB of records of 150 columns"):
        limits.check_cosim(1e3, 1e-3, 150)
    assert limits.check_cosim(1e2, 1e-3, 150) == 100_000     # 600 MB: accepted
    for bad in (0.0, -1.0, math.nan, math.inf, True):
        with pytest.raises(SimulationError, match="positive finite"):
            limits.check_cosim(bad, 1e-3)
