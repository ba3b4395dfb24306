"""Tests of headneck.scenarios and headneck.nbdl: pulse shapes, parameters, NBDL data, errors."""

from __future__ import annotations

import csv
import dataclasses
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from headneck import nbdl
from headneck.errors import ScenarioError
from headneck.analysis.filters import integrate
from headneck.scenarios import G0, get_scenario, list_scenarios, scenario_params

DATA = Path(nbdl.__file__).resolve().parent / "data" / "nbdl-15g-frontal"
SUBJECT_FILES = sorted(p.name[len("subject-") : -len(".csv")] for p in DATA.glob("subject-*.csv"))


def u_at(name: str, t, **params) -> np.ndarray:
    """Inputs of scenario `name` at times t, (n, 5)."""
    return get_scenario(name, **params).inputs(np.asarray(t, dtype=float))


# ---------------------------------------------------------------------------------------------
# Landkof 1976 (Run 1)
# ---------------------------------------------------------------------------------------------


def test_landkof_peak_at_half_tau_and_zero_after() -> None:
    tau = 0.0025
    u = u_at("landkof-1976", [tau / 2, tau, 1.0001 * tau, 0.01, 0.049])
    assert u[0, 3] == pytest.approx(1272.0, rel=1e-12)
    np.testing.assert_array_equal(u[1:, 3], 0.0)
    np.testing.assert_array_equal(u[:, [0, 1, 2, 4]], 0.0)  # radial along +x only, no torso input


def test_landkof_half_sine_shape() -> None:
    tau = 0.0025
    t = np.linspace(0.0, tau, 51)[:-1]
    np.testing.assert_allclose(u_at("landkof-1976", t)[:, 3], 1272.0 * np.sin(np.pi * t / tau), rtol=1e-12)
    assert u_at("landkof-1976", [-1e-4])[0, 3] == 0.0


def test_landkof_tau_changes_pulse() -> None:
    u = u_at("landkof-1976", [0.0115, 0.010, 0.022, 0.0231], tau=0.023)
    assert u[0, 3] == pytest.approx(1272.0)
    assert u[1, 3] > 1000.0 and u[2, 3] > 0.0  # default tau would give 0 here
    assert u[3, 3] == 0.0
    assert get_scenario("landkof-1976", tau=0.023).params["tau"] == 0.023


def test_landkof_direction_and_point() -> None:
    s = get_scenario("landkof-1976", direction_deg=90.0, impact_point=(0.01, -0.02))
    u = s.inputs(np.array([0.00125]))
    assert u[0, 3] == pytest.approx(0.0, abs=1e-9) and u[0, 4] == pytest.approx(1272.0)
    assert s.impact_point == (0.01, -0.02)
    s0 = get_scenario("landkof-1976")
    assert s0.base == "fixed" and s0.duration == pytest.approx(0.050) and s0.impact_point == (0.0, 0.0)


# ---------------------------------------------------------------------------------------------
# Huston 1976 (Run 2)
# ---------------------------------------------------------------------------------------------


def test_huston_ramp_to_8kn_at_5ms_then_zero() -> None:
    u = u_at("huston-1976", [0.0, 0.0025, 0.005, 0.005 + 1e-9, 0.006, 0.029])
    np.testing.assert_allclose(u[:, 3], [0.0, 4000.0, 8000.0, 0.0, 0.0, 0.0], rtol=1e-12)
    s = get_scenario("huston-1976")
    assert s.base == "fixed" and s.duration == pytest.approx(0.030)


def test_huston_parameters_change_pulse() -> None:
    u = u_at("huston-1976", [0.005, 0.0075, 0.01, 0.0101], peak=6000.0, rise=0.010)
    np.testing.assert_allclose(u[:, 3], [3000.0, 4500.0, 6000.0, 0.0], rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# Ewing & Thomas 1972 (Run 3)
# ---------------------------------------------------------------------------------------------


def test_ewing_thomas_peak_times_and_sign() -> None:
    peak = 7.4 * G0
    assert peak == pytest.approx(72.57, abs=0.005)
    u = u_at("ewing-thomas-1972", [0.0, 0.0071, 0.0142, 0.340, 0.35, 0.5])
    np.testing.assert_allclose(u[:, 0], [0.0, -peak / 2, -peak, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(u[:, 1:], 0.0)
    s = get_scenario("ewing-thomas-1972")
    assert s.base == "prescribed" and s.duration == pytest.approx(0.25)


def test_ewing_thomas_linear_decay() -> None:
    t = np.linspace(0.0142, 0.340, 40)
    expected = -7.4 * G0 * (0.340 - t) / (0.340 - 0.0142)
    np.testing.assert_allclose(u_at("ewing-thomas-1972", t)[:, 0], expected, atol=1e-9)
    # constant slope: second differences vanish on each leg
    assert np.max(np.abs(np.diff(u_at("ewing-thomas-1972", np.linspace(0.0, 0.0142, 20))[:, 0], 2))) < 1e-9


def test_ewing_thomas_t_end_changes_pulse() -> None:
    u = u_at("ewing-thomas-1972", [0.0142, 0.0241, 0.034, 0.1], t_end=0.034)
    np.testing.assert_allclose(u[:, 0], [-7.4 * G0, -7.4 * G0 / 2, 0.0, 0.0], atol=1e-9)
    u = u_at("ewing-thomas-1972", [0.01], peak_g=10.0, t_peak=0.02)
    assert u[0, 0] == pytest.approx(-5.0 * G0)


# ---------------------------------------------------------------------------------------------
# Vectorisation, registry
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["landkof-1976", "huston-1976", "ewing-thomas-1972", "nbdl-15g-1635"])
def test_inputs_are_vectorised(name: str) -> None:
    s = get_scenario(name)
    t = np.linspace(0.0, s.duration, 101)
    u = s.inputs(t)
    assert u.shape == (101, 5) and np.all(np.isfinite(u))
    np.testing.assert_allclose(s.inputs(t[37]), u[37])  # a scalar time gives one row
    assert s.inputs(t[37]).shape == (5,)
    pickle.loads(pickle.dumps(s.inputs))  # picklable for worker processes


def test_every_subject_file_is_a_scenario() -> None:
    assert SUBJECT_FILES, "no subject files in the package data folder"
    names = list_scenarios()
    for sid in SUBJECT_FILES:
        assert f"nbdl-15g-{sid}" in names
    assert [n for n in names if n.startswith("nbdl-15g-")] == [f"nbdl-15g-{s}" for s in SUBJECT_FILES]
    assert nbdl.list_subjects() == SUBJECT_FILES


def test_new_subject_file_in_folder_becomes_a_scenario(tmp_path: Path) -> None:
    shutil.copy(DATA / "subject-1635.csv", tmp_path / "subject-9001.csv")
    assert list_scenarios(tmp_path)[-1] == "nbdl-15g-9001"
    s = get_scenario("nbdl-15g-9001", data_dir=tmp_path)
    assert s.reference.subject == "9001"


def test_nbdl_scenario_fields() -> None:
    s = get_scenario("nbdl-15g-1635")
    assert s.base == "prescribed"
    assert s.duration == pytest.approx(0.299)
    assert isinstance(s.reference, nbdl.NBDLSubject) and s.reference.subject == "1635"
    assert s.params == {"cfc": 20.0, "rot_cfc": 60.0, "duration": pytest.approx(0.299),
                        "t1_z": "displacement", "gravity": True, "z_cfc": 20.0}
    assert s.rigid_base == "T1" and s.gravity
    np.testing.assert_array_equal(s.inputs(np.array([0.1, 0.2]))[:, 3:], 0.0)


def test_nbdl_delta_v_matches_documented_17_m_per_s() -> None:
    # literature.md 2a: T1 ΔV (∫a_x) 17.0 ± 0.25 m/s; a deceleration, so ∫a_x < 0
    s = get_scenario("nbdl-15g-1635")
    t = np.arange(0.0, s.duration + 1e-12, 1e-4)
    dv = integrate(s.inputs(t)[:, 0], 1e-4)[-1]
    assert -18.0 < dv < -16.5
    for sid in SUBJECT_FILES:
        time, u = nbdl.torso_inputs(sid)
        assert -18.0 < integrate(u[:, 0], time[1] - time[0])[-1] < -16.0, sid


def test_nbdl_interpolation_is_linear_between_samples() -> None:
    time, u = nbdl.torso_inputs("1635")
    s = get_scenario("nbdl-15g-1635")
    mid = 0.5 * (time[200] + time[201])
    np.testing.assert_allclose(s.inputs(np.array([mid]))[0], 0.5 * (u[200] + u[201]))
    np.testing.assert_allclose(s.inputs(time[::50]), u[::50])


def test_torso_alpha_integrates_back_to_t1_rotation() -> None:
    subj = nbdl.load_subject("1639")
    time, u = nbdl.torso_inputs(subj)
    dt = time[1] - time[0]
    theta = integrate(integrate(u[:, 2], dt), dt)
    assert np.max(np.abs(theta - subj.t1_rot)) < np.radians(0.1)
    assert subj.t1_rot.max() == pytest.approx(np.radians(27.314), rel=1e-4)  # deg -> rad


@pytest.mark.parametrize("sid", nbdl.list_subjects())
def test_head_channels_are_relative_to_t1(sid: str) -> None:
    """head_x, head_z are the double integral of head minus T1 acceleration (so already relative
    to T1), to well under the 83-192 mm that T1's own sled-relative displacement would add."""
    subj = nbdl.load_subject(sid)
    x, z = nbdl.head_relative_from_accelerations(subj)
    assert np.max(np.abs(x - subj.head_x)) < 1e-3 and np.max(np.abs(z - subj.head_z)) < 1e-3
    assert np.max(np.abs(x - (subj.head_x - subj.t1_x))) > 0.05   # head - t1 is another path
    assert np.max(np.abs(subj.t1_x)) > 0.05


def test_head_relative_from_accelerations_constant_case() -> None:
    """Head 2 g ahead of T1's acceleration in x, 1 g below in z: ½ a t² each (trapezoid exact)."""
    subj = nbdl.load_subject("1635")
    g, t = 9.80665, subj.time
    fake = dataclasses.replace(subj, t1_ax=np.full_like(t, -15 * g), head_ax=np.full_like(t, -13 * g),
                               t1_az=np.zeros_like(t), head_az=np.full_like(t, -g))
    x, z = nbdl.head_relative_from_accelerations(fake)
    np.testing.assert_allclose(x, 0.5 * 2 * g * t**2, atol=1e-12)
    np.testing.assert_allclose(z, -0.5 * g * t**2, atol=1e-12)


def test_nbdl_traces_compare_head_channels_as_recorded() -> None:
    from headneck.validation.cases import nbdl_traces
    subj = nbdl.load_subject("1637")
    t = np.linspace(0.0, 0.1, 101)
    fake = {k: np.zeros_like(t) for k in ("head.x", "head.z", "t1.x", "t1.z", "head.ax", "head.az", "head_t1.theta")}
    result = type("R", (), {"time": t, "__getitem__": lambda self, k: fake[k]})()
    tr = nbdl_traces(result, subj)
    np.testing.assert_array_equal(tr["x"][3], subj.head_x)
    np.testing.assert_array_equal(tr["z"][3], subj.head_z)


def test_load_subject_si_units() -> None:
    subj = nbdl.load_subject("1635")
    with (DATA / "subject-1635.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    k = 180
    assert subj.time[k] == pytest.approx(float(rows[k]["time_s"]))
    assert subj.t1_ax[k] == pytest.approx(float(rows[k]["t1_ax_g"]) * 9.80665)
    assert subj.t1_x[k] == pytest.approx(float(rows[k]["t1_x_mm"]) * 1e-3)
    assert subj.head_rot[k] == pytest.approx(np.radians(float(rows[k]["head_rot_deg"])))
    assert subj.head_alpha[k] == pytest.approx(float(rows[k]["head_alpha_rad_s2"]))
    assert subj.dt == pytest.approx(5e-4)
    assert nbdl.load_subject(1635).subject == nbdl.load_subject("subject-1635").subject == "1635"


def test_torso_inputs_cfc_parameters() -> None:
    # z_cfc filters the T1 z channel alone (its jolt near 100 ms), cfc the x channel
    t = np.linspace(0.09, 0.11, 41)
    s60 = get_scenario("nbdl-15g-1635", z_cfc=60.0).inputs(t)
    s20 = get_scenario("nbdl-15g-1635").inputs(t)
    assert np.max(np.abs(s20[:, 1])) < 0.5 * np.max(np.abs(s60[:, 1]))
    np.testing.assert_array_equal(s20[:, [0, 2]], s60[:, [0, 2]])
    x60 = get_scenario("nbdl-15g-1635", cfc=60.0).inputs(t)     # the default x class is 20
    np.testing.assert_array_equal(x60[:, 1], s20[:, 1])
    assert np.max(np.abs(s20[:, 0] - np.mean(s20[:, 0]))) < 0.75 * np.max(np.abs(x60[:, 0] - np.mean(x60[:, 0])))
    with pytest.raises(ScenarioError, match="z_cfc"):
        get_scenario("nbdl-15g-1635", z_cfc=0.0)


def test_mount_jolt_finds_a_burst_in_both_channels() -> None:
    # a smooth 15 g pulse with a 60 Hz burst centred at 98 ms in x and z: the largest content
    # above CFC 20 lies on the burst in both channels, and the burst carries the energy share
    subj = nbdl.load_subject(1635)
    t = subj.time
    pulse = -15 * nbdl.G0 * np.exp(-(((t - 0.12) / 0.04) ** 2))
    burst = 20 * nbdl.G0 * np.sin(2 * np.pi * 60 * (t - 0.098)) * np.exp(-(((t - 0.098) / 0.006) ** 2))
    quiet = dataclasses.replace(subj, t1_ax=pulse, t1_az=0 * pulse, head_ax=pulse, head_az=0 * pulse)
    loud = dataclasses.replace(quiet, t1_ax=pulse + burst, t1_az=burst)
    for ch in ("t1_ax", "t1_az"):
        time, value = nbdl.mount_jolt(loud)[ch]
        assert abs(time - 0.098) < 0.006 and abs(value) > 10 * nbdl.G0
    assert nbdl.energy_shares(quiet)["t1_ax"] < 0.01 < 0.1 < nbdl.energy_shares(loud)["t1_ax"]


def test_t1_x_rings_with_the_z_jolt_in_the_subject_files() -> None:
    # the evidence for filtering T1 x at the z channel's class (docs/validation.md section 2):
    # the x content above CFC 20 peaks at the z jolt's sample in 1635 and 1644, within 6 ms in
    # the others, and is a larger share of T1 x than of the head's x
    for sid in nbdl.list_subjects():
        subj = nbdl.load_subject(sid)
        jolt, share = nbdl.mount_jolt(subj), nbdl.energy_shares(subj)
        dt = abs(jolt["t1_ax"][0] - jolt["t1_az"][0])
        assert dt == 0.0 if sid in ("1635", "1644") else dt < 0.0065, (sid, jolt)
        assert share["t1_ax"] > 1.5 * share["head_ax"], (sid, share)


# ---------------------------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------------------------


def test_unknown_scenario_lists_valid_names() -> None:
    with pytest.raises(ScenarioError, match="no-such-run") as exc:
        get_scenario("no-such-run")
    assert "landkof-1976" in str(exc.value) and "nbdl-15g-1635" in str(exc.value)
    with pytest.raises(ScenarioError, match="nbdl-15g-0000"):
        get_scenario("nbdl-15g-0000")


def test_unknown_parameter_is_named() -> None:
    with pytest.raises(ScenarioError, match="taux") as exc:
        get_scenario("landkof-1976", taux=0.01)
    assert "tau" in str(exc.value).split("valid:")[1]
    with pytest.raises(ScenarioError, match="tau"):
        get_scenario("nbdl-15g-1635", tau=0.01)
    assert "t_end" in scenario_params("ewing-thomas-1972")


@pytest.mark.parametrize(
    "name, params",
    [
        ("landkof-1976", {"tau": 0.0}),
        ("landkof-1976", {"tau": -1.0}),
        ("landkof-1976", {"impact_point": (0.0,)}),
        ("landkof-1976", {"direction_deg": float("nan")}),
        ("huston-1976", {"rise": "5ms"}),
        ("ewing-thomas-1972", {"t_end": 0.01}),
        ("ewing-thomas-1972", {"duration": 0.0}),
        ("nbdl-15g-1635", {"cfc": -60.0}),
    ],
)
def test_invalid_parameter_values(name: str, params: dict) -> None:
    with pytest.raises(ScenarioError, match=name):
        get_scenario(name, **params)


def test_missing_folder_is_named(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere"
    with pytest.raises(ScenarioError, match="nowhere"):
        nbdl.list_subjects(missing)
    with pytest.raises(ScenarioError, match="nowhere"):
        list_scenarios(missing)
    with pytest.raises(ScenarioError, match="nowhere"):
        get_scenario("nbdl-15g-1635", data_dir=missing)
    assert get_scenario("landkof-1976", data_dir=missing).name == "landkof-1976"  # needs no data


def test_missing_subject_lists_available() -> None:
    with pytest.raises(ScenarioError, match="4242") as exc:
        nbdl.load_subject("4242")
    msg = str(exc.value)
    assert str(DATA) in msg and "1635" in msg and "1644" in msg


def _write_broken(tmp_path: Path, edit) -> Path:
    """Copy subject 1635 to tmp_path as subject 7777, with rows passed through edit()."""
    with (DATA / "subject-1635.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    rows = edit(rows)
    path = tmp_path / "subject-7777.csv"
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return path


def test_missing_column_names_file_and_column(tmp_path: Path) -> None:
    def drop_rot(rows):
        k = rows[0].index("t1_rot_deg")
        return [r[:k] + r[k + 1 :] for r in rows]

    _write_broken(tmp_path, drop_rot)
    with pytest.raises(ScenarioError, match=r"subject-7777\.csv.*t1_rot_deg"):
        nbdl.load_subject("7777", tmp_path)
    with pytest.raises(ScenarioError, match="t1_rot_deg"):
        get_scenario("nbdl-15g-7777", data_dir=tmp_path)


def test_non_numeric_value_names_file_column_and_line(tmp_path: Path) -> None:
    def spoil(rows):
        rows[11][rows[0].index("head_az_g")] = "n/a"
        return rows

    _write_broken(tmp_path, spoil)
    with pytest.raises(ScenarioError, match=r"subject-7777\.csv.*head_az_g.*line 12"):
        nbdl.load_subject("7777", tmp_path)


def test_non_uniform_time_is_rejected(tmp_path: Path) -> None:
    def skip(rows):
        return rows[:50] + rows[51:]

    _write_broken(tmp_path, skip)
    with pytest.raises(ScenarioError, match="time_s"):
        nbdl.load_subject("7777", tmp_path)
