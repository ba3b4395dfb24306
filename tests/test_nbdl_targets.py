"""The active set against the issue's targets, as regression tests that can fail: every NBDL
subject's peak, timing, acceleration, ISO/TS 18571, rebound and range-of-motion target
(docs/validation.md section 2), and the range-of-motion bound (every level within 1.5 x the
published arc, headneck.validation.targets.ROM) in every built-in scenario, the crashsim ones
included.

A target the shipped set misses today is listed in KNOWN_MISSES and runs as a strict xfail: it
must still miss (so the list stays true), and it turns into a failure the day it is met, when it
is to be taken off the list."""
import pytest

from headneck import compile_model, load_parameters
from headneck.nbdl import list_subjects
from headneck.scenarios import get_scenario, list_scenarios
from headneck.validation.cases import run_scenario
from headneck.validation.targets import ROM_FACTOR
from headneck.validation.volunteers import lowest_extension, rom_ratios, run_subjects, targets

pytestmark = pytest.mark.slow

SUBJECTS = ("1635", "1637", "1639", "1644")
TARGETS = ("peak", "time", "ares", "iso.rot", "iso.z", "iso.ares", "rebound", "rom")
#: (subject, target) pairs the shipped active set misses (docs/validation.md section 2).
KNOWN_MISSES: set[tuple[str, str]] = {
    ("1635", "iso.rot"), ("1635", "iso.ares"), ("1635", "rom"),
    ("1637", "time"), ("1637", "iso.rot"), ("1637", "iso.z"), ("1637", "iso.ares"),
    ("1637", "rom"),
    ("1639", "rom"),
    ("1644", "iso.ares"), ("1644", "rom"),
}
#: Built-in scenarios whose range-of-motion bound the shipped active set misses.
ROM_MISSES: set[str] = {
    "nbdl-15g-1635", "nbdl-15g-1637", "nbdl-15g-1639", "nbdl-15g-1644", "frontal-15g",
}


def _mark(key: tuple, misses: set) -> object:
    """The test case ``key`` (a tuple of its arguments), a strict xfail if it is in ``misses``
    (pairs for the subject targets, names for the scenarios)."""
    miss = (key if len(key) > 1 else key[0]) in misses
    return pytest.param(*key, marks=pytest.mark.xfail(strict=True, reason="known miss")) \
        if miss else pytest.param(*key)


@pytest.fixture(scope="module")
def active():
    return compile_model(load_parameters("active"))


@pytest.fixture(scope="module")
def subject_targets(active):
    runs = run_subjects(active, list_subjects())
    low = lowest_extension(runs)
    return {r.subject: dict(zip(TARGETS, targets(r, low))) for r in runs}


@pytest.mark.parametrize("subject, target", [_mark((s, t), KNOWN_MISSES) for s in SUBJECTS for t in TARGETS])
def test_nbdl_target(subject_targets, subject, target):
    name, ok, numbers = subject_targets[subject][target]
    assert ok, f"{subject}: {name}: {numbers}"


def _worst(ratios: dict[str, float]) -> tuple[str, float]:
    assert ratios, "no per-level angle among the outputs"
    lv = max(ratios, key=ratios.get)
    return lv, ratios[lv]


@pytest.mark.parametrize("name", [_mark((s,), ROM_MISSES) for s in list_scenarios()])
def test_every_level_within_its_range_in_every_scenario(active, name):
    lv, r = _worst(rom_ratios(run_scenario(active, get_scenario(name), detail=False)))
    assert r <= 1.0, f"{name}: {lv} at {r:.2f} of {ROM_FACTOR:g} x its published arc"


CRASHSIM = ("euroncap-whiplash-low", "euroncap-whiplash-medium", "euroncap-whiplash-high", "frontal-15g")


@pytest.mark.fmu
@pytest.mark.parametrize("name", [_mark((s,), ROM_MISSES) for s in CRASHSIM])
def test_every_level_within_its_range_in_crashsim(crashsim_run, name):
    r = crashsim_run(name, **{"headneck.parameter_set": "active"})
    lv, ratio = _worst(rom_ratios(r, prefix="HeadNeck."))
    assert ratio <= 1.0, f"{name}: {lv} at {ratio:.2f} of {ROM_FACTOR:g} x its published arc"
