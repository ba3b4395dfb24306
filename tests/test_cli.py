"""Tests of the command-line interface (headneck.cli.main run in-process)."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from headneck import Simulator, compile_model, load_parameters, simulate
from headneck.cli import main
from headneck.nbdl import list_subjects
from headneck.scenarios import BUILTINS, get_scenario

SHORT = "duration=0.01"   # 10 ms: enough to exercise every file, fast


@pytest.fixture(scope="module")
def landkof_run(tmp_path_factory):
    """One full `headneck run landkof-1976` (50 ms), shared by the output tests."""
    out = tmp_path_factory.mktemp("cli") / "landkof"
    code = main(["run", "landkof-1976", "--out", str(out), "-q"])
    return code, out


def _read_results(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        header = next(csv.reader(fh))
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def _error_lines(capsys) -> list[str]:
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


# ---------------------------------------------------------------------------------------------
def test_list_shows_builtins_and_every_nbdl_subject(capsys) -> None:
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = [ln.split()[0] for ln in lines]
    expected = list(BUILTINS) + [f"nbdl-15g-{s}" for s in list_subjects()]
    assert names == expected
    assert len(list_subjects()) >= 4
    for ln, name in zip(lines, expected):
        assert ln[len(name):].strip()   # a description follows the name on the same line
    assert "Landkof" in lines[0]


def test_list_params_shows_defaults(capsys) -> None:
    assert main(["list", "--params"]) == 0
    out = capsys.readouterr().out
    assert "tau=0.0025" in out and "t_end=0.34" in out


@pytest.mark.slow
def test_run_writes_results_equal_to_direct_simulate(landkof_run) -> None:
    """By default results.csv holds the main outputs (no per-element columns)."""
    code, out = landkof_run
    assert code == 0
    header, data = _read_results(out / "results.csv")
    assert header[0] == "time" and header[1] == "head.x"
    assert "neck.upper.Fz" in header and "ligament.max_stress" in header
    assert not any(h.endswith((".force", ".stress", ".strain")) and h.startswith(("ligament.", "muscle."))
                   and ".max_" not in h for h in header)
    sc = get_scenario("landkof-1976")
    model = compile_model(load_parameters())
    r = simulate(model, sc.inputs, sc.duration, record_dt=1e-4,   # the set's own step
                 impact_point=sc.impact_point)
    assert header[1:] == list(r.names)
    np.testing.assert_allclose(data[:, 0], r.time, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(data[:, 1:], r.values, rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_detail_writes_every_element(tmp_path, model) -> None:
    """--detail adds every ligament's and muscle's force, stress and strain, same names and units."""
    assert main(["run", "landkof-1976", "--set", SHORT, "--detail", "--out", str(tmp_path), "-q"]) == 0
    header, data = _read_results(tmp_path / "results.csv")
    sc = get_scenario("landkof-1976", duration=0.01)
    r = simulate(model, sc.inputs, sc.duration, record_dt=1e-4, impact_point=sc.impact_point,
                 detail=True)
    assert header[1:] == list(r.names)
    assert len(r.names) > len(Simulator(model).output_names) + 300     # the per-element columns
    np.testing.assert_allclose(data[:, 1:], r.values, rtol=1e-9, atol=1e-12)
    with open(tmp_path / "units.csv", newline="") as fh:
        units = dict(list(csv.reader(fh))[1:])
    assert [units[n] for n in r.names] == list(r.units)
    assert json.loads((tmp_path / "summary.json").read_text())["detail"] is True


@pytest.mark.slow
def test_units_sidecar_matches_columns(landkof_run) -> None:
    _, out = landkof_run
    header, _ = _read_results(out / "results.csv")
    with open(out / "units.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["name", "unit"]
    units = dict(rows[1:])
    assert [r[0] for r in rows[1:]] == header
    assert units["time"] == "s" and units["head.x"] == "m" and units["head.a_res"] == "m/s2"
    assert units["neck.upper.Fz"] == "N" and units["neck.upper.My"] == "N.m"


@pytest.mark.slow
def test_summary_json_has_criteria_and_peaks(landkof_run) -> None:
    _, out = landkof_run
    s = json.loads((out / "summary.json").read_text())
    assert s["scenario"] == "landkof-1976"
    assert s["params"]["tau"] == pytest.approx(0.0025)
    assert s["dt"] == pytest.approx(compile_model(load_parameters()).dt)   # the set's [solver] dt
    assert s["parameter_file"].endswith("reber1979.toml")
    head = s["criteria"]["head"]
    assert "error" not in head
    assert head["HIC15"] > 0.0 and head["HIC36"] >= head["HIC15"]
    assert "Nij" in s["criteria"]["neck"] and "NIC" in s["criteria"]["nic"]
    pk = s["peaks"]["head.a_res"]
    assert pk["unit"] == "m/s2" and 0.0 < pk["t_max"] <= 0.0025 + 1e-4   # during the pulse


@pytest.mark.slow
def test_pngs_exist_and_are_not_empty(landkof_run) -> None:
    _, out = landkof_run
    for name in ("head_kinematics.png", "spine.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_run_prints_summary(tmp_path, capsys) -> None:
    assert main(["run", "landkof-1976", "--set", SHORT, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "head_rel.theta" in out and "HIC15" in out and str(tmp_path) in out


@pytest.mark.slow
def test_nbdl_run_with_reference_overlay(tmp_path) -> None:
    code = main(["run", "nbdl-15g-1635", "--set", "duration=0.005", "--out", str(tmp_path), "-q"])
    assert code == 0
    assert (tmp_path / "head_kinematics.png").stat().st_size > 10_000
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["scenario"] == "nbdl-15g-1635" and s["duration"] == pytest.approx(0.005)


@pytest.mark.slow
def test_set_tau_changes_the_pulse(tmp_path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["run", "landkof-1976", "--set", SHORT, "--out", str(a), "-q"]) == 0
    assert main(["run", "landkof-1976", "--set", SHORT, "--set", "tau=0.005", "--out", str(b), "-q"]) == 0
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    assert sb["params"]["tau"] == pytest.approx(0.005)
    # the half-sine now lasts 5 ms: the impact force peaks at 2.5 ms instead of 1.25 ms
    assert sa["input_peaks"]["impact.Fx"]["t_max"] == pytest.approx(0.00125, abs=1e-4)
    assert sb["input_peaks"]["impact.Fx"]["t_max"] == pytest.approx(0.0025, abs=1e-4)
    ha, da = _read_results(a / "results.csv")
    _, db = _read_results(b / "results.csv")
    k = ha.index("head.ax")
    assert not np.allclose(da[:, k], db[:, k])
    sc = get_scenario("landkof-1976", tau=0.005, duration=0.01)
    r = simulate(compile_model(load_parameters()), sc.inputs, sc.duration, record_dt=1e-4,
                 impact_point=sc.impact_point, detail=True)
    np.testing.assert_allclose(db[:, k], r["head.ax"], rtol=1e-9, atol=1e-9)


def test_scale_option_is_applied(tmp_path, params) -> None:
    """--scale changes the physics: the run equals the library run of the scaled set and
    differs from the unscaled one (twice the muscle area: half the muscle stress at the same
    tension, and stiffer muscles)."""
    from headneck.mechanics.params import scale
    a, b = tmp_path / "plain", tmp_path / "scaled"
    assert main(["run", "landkof-1976", "--set", SHORT, "--out", str(a), "-q"]) == 0
    assert main(["run", "landkof-1976", "--set", SHORT, "--scale", "muscles.area=2",
                 "--out", str(b), "-q"]) == 0
    assert json.loads((b / "summary.json").read_text())["scale"] == ["muscles.area=2"]
    header, plain = _read_results(a / "results.csv")
    _, scaled = _read_results(b / "results.csv")
    sc = get_scenario("landkof-1976", duration=0.01)
    r = simulate(compile_model(scale(params, "muscles", "area", 2.0)), sc.inputs, sc.duration,
                 record_dt=1e-4, impact_point=sc.impact_point)
    np.testing.assert_allclose(scaled[:, 1:], r.values, rtol=1e-9, atol=1e-12)
    k = header.index("muscle.max_stress")
    assert scaled[-1, k] < 0.9 * plain[-1, k]          # stress = tension / area
    kt = header.index("head_rel.theta")
    assert not np.array_equal(plain[:, kt], scaled[:, kt])


# ---------------------------------------------------------------------------------------------
# errors: one line on stderr, exit code 2
# ---------------------------------------------------------------------------------------------
def test_unknown_scenario(tmp_path, capsys) -> None:
    assert main(["run", "no-such-run", "--out", str(tmp_path / "x")]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("headneck: error:") and "no-such-run" in err[0]
    assert not (tmp_path / "x").exists()


def test_missing_parameter_file(tmp_path, capsys) -> None:
    missing = tmp_path / "nope.toml"
    assert main(["run", "landkof-1976", "--parameters", str(missing), "--out", str(tmp_path / "x")]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("headneck: error:") and "nope.toml" in err[0]


def test_malformed_parameter_file(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("this is = = not toml\n")
    assert main(["run", "landkof-1976", "--parameters", str(bad), "--out", str(tmp_path / "x")]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and "bad.toml" in err[0]


@pytest.mark.parametrize("opt", ["muscles.area", "muscles.colour=2", "muscles.area=abc",
                                 "ligaments.area@NOGROUP=2"])
def test_bad_scale(tmp_path, capsys, opt) -> None:
    assert main(["run", "landkof-1976", "--scale", opt, "--out", str(tmp_path / "x")]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("headneck: error:") and "scale" in err[0]


@pytest.mark.parametrize("opt,needle", [("bogus=1", "bogus"), ("tau=abc", "abc"),
                                        ("tau", "name=value"), ("tau=-1", "tau")])
def test_bad_set(tmp_path, capsys, opt, needle) -> None:
    assert main(["run", "landkof-1976", "--set", opt, "--out", str(tmp_path / "x")]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("headneck: error:") and needle in err[0]


@pytest.mark.parametrize("argv", [["run"], ["frobnicate"], ["run", "landkof-1976", "--dt", "0"],
                                  ["run", "landkof-1976", "--record-dt", "nan"]])
def test_bad_command_line_is_one_line(capsys, argv) -> None:
    assert main(argv) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("headneck: error:")


def test_record_dt_not_multiple_of_dt(tmp_path, capsys) -> None:
    assert main(["run", "landkof-1976", "--set", SHORT, "--record-dt", "1.25e-4",
                 "--out", str(tmp_path)]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and "record_dt" in err[0]


def test_simulation_error_is_one_line(tmp_path, capsys) -> None:
    # a huge impact with a coarse step runs away: SimulationError, reported, no traceback
    assert main(["run", "landkof-1976", "--set", "peak=1e9", "--set", SHORT, "--dt", "1e-3",
                 "--out", str(tmp_path)]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("headneck: error: t =")


def test_coarse_recording_reports_criterion_error(tmp_path) -> None:
    # at record_dt 1 ms the CFC 1000 filter of HIC is above Nyquist: reported in the JSON
    assert main(["run", "landkof-1976", "--record-dt", "1e-3", "--out", str(tmp_path), "-q"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert "error" in s["criteria"]["head"]
    assert "error" not in s["criteria"]["nic"]


def test_help_returns_zero(capsys) -> None:
    assert main(["run", "--help"]) == 0
    assert "--scale" in capsys.readouterr().out


def test_failed_run_keeps_results_written_so_far(tmp_path, capsys):
    """A run that diverges still writes the records computed before the failure, their units
    and a summary.json that records the error, its time and the last good state."""
    out = tmp_path / "fail"
    code = main(["run", "huston-1976", "--dt", "0.004", "--record-dt", "0.004", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "t = " in err[0] and "results up to" in err[0]
    header, data = _read_results(out / "results.csv")
    assert header[0] == "time" and data.ndim == 2 and len(data) >= 2
    with open(out / "units.csv", newline="") as fh:
        assert [r[0] for r in list(csv.reader(fh))[1:]] == header
    s = json.loads((out / "summary.json").read_text())
    e = s["error"]
    assert e["message"] in err[0] and e["message"].startswith(f"t = {e['time']:.6g} s")
    last = e["last_good"]
    assert last["time"] == pytest.approx(data[-1, 0]) and last["time"] < e["time"]
    model = compile_model(load_parameters())
    assert list(last["state"]) == list(Simulator(model).state_names)
    assert all(isinstance(v, float) for v in last["state"].values())   # finite (null if not)
    assert "head" in s["criteria"] and "error" in s["criteria"]["head"]   # recorded, not raised
    assert set(s["files"]) == {"results", "units", "summary"}
