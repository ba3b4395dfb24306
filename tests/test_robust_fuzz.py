"""Property-based tests (hypothesis) of the library's loaders and command line, as a careless user
or a hostile file would drive them (issue 11).

* Parameter files mutated as parsed documents (values replaced by numbers of every size and sign,
  NaN, infinities, strings, booleans, arrays, tables, deep nesting; keys deleted, added, elements
  duplicated) and as text (bytes inserted, including bytes that are not UTF-8; lines dropped or
  repeated; number literals replaced by huge integers, deep arrays, tables, strings): every
  mutated file either loads, compiles to finite arrays and gives finite outputs (a short step
  may diverge with SimulationError, never silently), or raises ParameterError in one line that
  starts with the file's name. Nothing else may escape.
* Random ``headneck`` command lines (scenarios, --set, --dt, --record-dt, --scale, --parameters,
  --with/--without, --data-dir with malformed NBDL files, stray tokens): exit code 0 with the
  three result files, or exit code 2 with exactly one line ``headneck: error: ...`` on stderr;
  never a traceback.

Two tiers, as in test_fmu_fuzz.py: a quick one in ``make test`` and ``make test-fast``, and the
same properties with many more examples under the ``fuzz`` marker (``make fuzz``;
``LIB_FUZZ_EXAMPLES`` sets the examples per property). The counts of fuzzed values are printed
at the end of the run ("library fuzzing").
"""
from __future__ import annotations

import contextlib
import copy
import functools
import io
import math
import os
import re
import sys
import tempfile
import warnings
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from headneck import limits
from headneck.cli import main
from headneck.errors import ParameterError, SimulationError
from headneck.mechanics.model import compile_model
from headneck.mechanics.params import SCALABLE, builtin_sets, load_parameters, parse_parameters
from headneck.mechanics.simulator import Simulator

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

QUICK = dict(deadline=None, derandomize=True, database=None,
             suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                    HealthCheck.function_scoped_fixture])
FUZZ = dict(QUICK, max_examples=int(os.environ.get("LIB_FUZZ_EXAMPLES", "400")), derandomize=False)


def two_tiers(quick_examples: int, fuzz_share: float = 1.0, **strategies):
    """A property as two tests: a quick one (``make test``) and a ``fuzz`` one with
    fuzz_share x LIB_FUZZ_EXAMPLES examples (``make fuzz``)."""
    def deco(prop):
        tests = []
        fuzz = dict(FUZZ, max_examples=max(1, int(FUZZ["max_examples"] * fuzz_share)))
        for tier in (dict(QUICK, max_examples=quick_examples), fuzz):
            def test(*args, **kwargs):
                return prop(*args, **kwargs)
            functools.update_wrapper(test, prop)
            tests.append(settings(**tier)(given(**strategies)(test)))
        tests[1] = pytest.mark.fuzz(tests[1])
        return tuple(tests)
    return deco


# ---- the documents mutated ----------------------------------------------------------------------
SETS = builtin_sets()
TEXTS = {name: path.read_bytes() for name, path in SETS.items()}
DOCS = {name: tomllib.loads(text.decode()) for name, text in TEXTS.items()}


def _with_via_points(doc: dict, n: int = 6) -> dict:
    """A copy of doc whose first n muscles run through a via point (on the segment of end a,
    at the middle of the straight path): the via-point schema is fuzzed too."""
    doc = copy.deepcopy(doc)
    cg = {s["name"]: s["cg"]["value"] for s in doc["segments"]}
    for m in doc["muscles"][:n]:
        a, b = m["a"], m["b"]
        ga = [cg[a["segment"]][k] + a["point"][k] for k in (0, 1)]
        gb = [cg[b["segment"]][k] + b["point"][k] for k in (0, 1)]
        mid = [(ga[k] + gb[k]) / 2 - cg[a["segment"]][k] for k in (0, 1)]
        m["via"] = [{"segment": a["segment"], "point": mid, "source": "fuzz: mid-path"}]
    return doc


DOCS["reber1979+via"] = _with_via_points(DOCS["reber1979"])


def _paths(x, prefix=()) -> list[tuple]:
    """Every node of a parsed document, as a path of keys and indices."""
    out = [prefix] if prefix else []
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else ()
    for k, v in items:
        out += _paths(v, prefix + (k,))
    return out


def _parent(doc, path):
    node = doc
    for k in path[:-1]:
        node = node[k]
    return node


PATHS = {name: _paths(doc) for name, doc in DOCS.items()}
#: The numbers of each document (nudged by a factor of 10^±1.5: many such files load).
NUMERIC = {name: [p for p in paths if isinstance(_parent(DOCS[name], p)[p[-1]], (int, float))
                  and not isinstance(_parent(DOCS[name], p)[p[-1]], bool)]
           for name, paths in PATHS.items()}
NUMBER_LITERALS = {name: [m.span(1) for m in re.finditer(rb"value = (-?[0-9][0-9.eE+\-_]*)", t)]
                   for name, t in TEXTS.items()}

deep = st.integers(1, 60).map(lambda n: functools.reduce(lambda a, _: [a], range(n), 1.0))
HOSTILE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(),
    st.integers(min_value=10 ** 300, max_value=10 ** 400),
    st.sampled_from([0, 0.0, -0.0, -1, 1e-300, 5e-324, 1e308, -1e308, True, False, "", " ", "C4",
                     "head", "T1", "disk", "hill", "rubber", "toe_linear", "flexors"]),
    st.builds(list), st.builds(dict),
    st.text(max_size=12),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.lists(st.text(max_size=3), min_size=1, max_size=2),
    st.dictionaries(st.text(max_size=6), st.integers(), max_size=2),
    st.dictionaries(st.integers(), st.integers(), min_size=1, max_size=1),
    deep,
)
OPS = st.sampled_from(["replace", "replace", "scale", "delete", "add", "wrap", "duplicate"])
MUTATION = st.one_of(st.tuples(OPS, st.integers(0, 10 ** 9), HOSTILE, st.floats(-8, 8)),
                     st.tuples(st.just("nudge"), st.integers(0, 10 ** 9), st.none(),
                               st.floats(-1.5, 1.5)))


def mutate(doc: dict, op: str, path: tuple, value, exponent: float) -> bool:
    """Apply one mutation at path; False if the path no longer exists (an earlier mutation)."""
    try:
        parent = _parent(doc, path)
        old = parent[path[-1]]
    except (KeyError, IndexError, TypeError):
        return False
    key = path[-1]
    if op == "replace":
        parent[key] = value
    elif op == "scale":   # stay near the file's values, so that many mutations are accepted
        try:
            parent[key] = old * 10.0 ** exponent if isinstance(old, (int, float)) and \
                not isinstance(old, bool) else value
        except OverflowError:
            parent[key] = value
    elif op == "delete":
        del parent[key]
    elif op == "add":
        if isinstance(old, dict):
            old["fuzz_key"] = value
        elif isinstance(old, list):
            old.append(value)
        elif isinstance(parent, dict):
            parent["fuzz_key"] = value
    elif op == "wrap":
        parent[key] = [old] if exponent > 0 else {"value": old}
    elif op == "duplicate":
        if isinstance(parent, list):
            parent.insert(key, copy.deepcopy(old))
        else:
            parent[key] = copy.deepcopy(parent)
    return True


def check_accepted(ps, where: str) -> None:
    """An accepted set compiles to finite arrays, and its outputs are finite at rest and after a
    short step (which may diverge, with SimulationError)."""
    try:
        model = compile_model(ps)
    except ParameterError as e:
        check_error(e, where)
        return
    for name, a in model.arrays._asdict().items():
        assert np.all(np.isfinite(a)), f"{where}: Arrays.{name} not finite"
    sim = Simulator(model, dt=1e-4)
    assert np.all(np.isfinite(sim.outputs())), f"{where}: outputs at rest not finite"
    try:
        sim.step(2e-3, np.full(7, 0.0) + np.array([-100.0, 0, 0, 200.0, 0, 0.5, 0.5]))
    except SimulationError as e:
        check_error(e, "")
        return
    out = sim.outputs()
    bad = [n for n, v in zip(sim.output_names, out) if not math.isfinite(v)]
    assert not bad, f"{where}: outputs {bad[:5]} not finite after a step that did not fail"


def check_error(e: Exception, starts: str) -> None:
    msg = str(e)
    assert "\n" not in msg and msg.strip(), repr(msg)
    assert msg.startswith(starts), (starts, msg)


@two_tiers(20, fuzz_share=1.5, name=st.sampled_from(sorted(DOCS)),
           mutations=st.lists(MUTATION, min_size=1, max_size=4))
def _documents_prop(fuzz_counts, name, mutations):
    """Mutated parsed documents: ParameterError in one line, or a set that behaves."""
    doc = copy.deepcopy(DOCS[name])
    paths = PATHS[name]
    for op, pick, value, exponent in mutations:
        if op == "nudge":
            mutate(doc, "scale", NUMERIC[name][pick % len(NUMERIC[name])], value, exponent)
        else:
            mutate(doc, op, paths[pick % len(paths)], value, exponent)
    fuzz_counts["parameter documents"] += 1
    fuzz_counts["parameter values mutated"] += len(mutations)
    try:
        ps = parse_parameters(doc, "fuzz.toml")
    except ParameterError as e:
        check_error(e, "fuzz.toml")
        fuzz_counts["parameter documents rejected"] += 1
        return
    check_accepted(ps, "fuzz.toml")


test_mutated_parameter_documents, test_fuzz_mutated_parameter_documents = _documents_prop


LITERALS = st.one_of(
    st.sampled_from([b"1" * 309, b"9" * 5000, b"-" + b"1" * 400, b"nan", b"inf", b"-inf", b"1e999",
                     b"0", b"-0.0", b"5e-324", b"0x1F", b"1_000", b"true", b'"x"', b"{a = 1}",
                     b"[1, 2]", b"'C4'", b"1979-05-27"]),
    st.integers(1, 3000).map(lambda n: b"[" * n + b"]" * n),
    st.floats(allow_nan=False, allow_infinity=False).map(lambda f: repr(f).encode()),
)
TEXT_OPS = st.one_of(
    st.tuples(st.just("bytes"), st.integers(0, 10 ** 9), st.binary(min_size=1, max_size=6)),
    st.tuples(st.just("literal"), st.integers(0, 10 ** 9), LITERALS),
    st.tuples(st.just("drop_lines"), st.integers(0, 10 ** 9), st.integers(1, 40)),
    st.tuples(st.just("repeat_line"), st.integers(0, 10 ** 9), st.integers(1, 3)),
)


def mutate_text(text: bytes, literals: list, op: tuple) -> bytes:
    kind, pick, arg = op
    if kind == "bytes":
        i = pick % (len(text) + 1)
        return text[:i] + arg + text[i:]
    if kind == "literal":
        a, b = literals[pick % len(literals)]
        return text[:a] + arg + text[b:]
    lines = text.split(b"\n")
    i = pick % len(lines)
    if kind == "drop_lines":
        return b"\n".join(lines[:i] + lines[i + arg:])
    return b"\n".join(lines[:i] + [lines[i]] * (arg + 1) + lines[i + 1:])


@two_tiers(8, fuzz_share=0.4, name=st.sampled_from(sorted(TEXTS)),
           ops=st.lists(TEXT_OPS, min_size=1, max_size=3))
def _files_prop(fuzz_counts, tmp_path_factory, name, ops):
    """Mutated files on disk (load_parameters): ParameterError in one line naming the file, or
    a set that behaves."""
    text = TEXTS[name]
    for op in ops:
        text = mutate_text(text, NUMBER_LITERALS[name], op)
    path = tmp_path_factory.mktemp("pf") / "mutated.toml"
    path.write_bytes(text)
    fuzz_counts["parameter files"] += 1
    fuzz_counts["parameter file mutations"] += len(ops)
    try:
        ps = load_parameters(path)
    except ParameterError as e:
        check_error(e, str(path))
        fuzz_counts["parameter files rejected"] += 1
        return
    check_accepted(ps, str(path))


test_mutated_parameter_files, test_fuzz_mutated_parameter_files = _files_prop


# ---- the command line ---------------------------------------------------------------------------
NUMBERS = st.one_of(
    st.sampled_from(["0", "-1", "1e-9", "1e-7", "2e-4", "1e-3", "0.01", "0.02", "1e6", "1e300",
                     "1e-300", "5e-324", "nan", "inf", "-inf", "1e400", "abc", "", "0x10", "1_0",
                     "1,2", "0.01,0.02", "1,2,3", "2", "0.5", "1e-5"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10 ** 30, 10 ** 30).map(str),
    st.text(max_size=8),
)
SET_NAMES = ["tau", "peak", "direction_deg", "impact_point", "duration", "rise", "peak_g",
             "t_peak", "t_end", "cfc", "rot_cfc", "t1_z", "gravity", "bogus", ""]
SCALE_TARGETS = [f"{k}.{f}" for k, f in SCALABLE] + ["ligaments.area@ALL", "springs.stiffness@disk",
                                                     "muscles.colour", "segments.mass", "x"]
GROUPS = ["endplate_contact", "thorax_springs", "chin_chest_contact", "extension_stops", "nope", ""]


def _bad_nbdl_dir() -> str:
    """A data folder with a subject file that is not UTF-8 and one with a 200,000-char field."""
    d = Path(tempfile.mkdtemp(prefix="nbdl-fuzz-"))
    src = (Path(__file__).resolve().parents[1] / "headneck" / "data" / "nbdl-15g-frontal"
           / "subject-1635.csv").read_bytes()
    (d / "subject-9001.csv").write_bytes(src[:300] + b"\xff\xfe" + src[300:])
    lines = src.split(b"\n")
    lines[7] += b"," + b"7" * 200_000
    (d / "subject-9002.csv").write_bytes(b"\n".join(lines))
    (d / "subject-9003.csv").write_bytes(src[:2000])
    return str(d)


BAD_NBDL = _bad_nbdl_dir()
PLAUSIBLE = st.one_of(
    st.tuples(st.just("--set"), st.floats(1e-3, 0.05).map(lambda d: f"duration={d:.4g}")),
    st.tuples(st.just("--dt"), st.sampled_from(["1e-4", "5e-5", "2e-5", "2e-4", "1e-3"])),
    st.tuples(st.just("--record-dt"), st.sampled_from(["1e-4", "2e-4", "1e-3"])),
    st.tuples(st.just("--scale"), st.tuples(st.sampled_from(SCALE_TARGETS[:7]),
                                            st.floats(0.3, 3).map("{:.3g}".format)).map("=".join)),
    st.tuples(st.sampled_from(["--with", "--without"]), st.sampled_from(GROUPS[:4])),
    st.tuples(st.just("--parameters"), st.sampled_from(["reber1979", "active"])),
    st.sampled_from([("--gravity",), ("--detail",), ("-q",)]),
)
OPTION = st.one_of(
    PLAUSIBLE, PLAUSIBLE, PLAUSIBLE,
    st.tuples(st.just("--dt"), NUMBERS),
    st.tuples(st.just("--record-dt"), NUMBERS),
    st.tuples(st.just("--set"), st.tuples(st.sampled_from(SET_NAMES), NUMBERS).map("=".join)),
    st.tuples(st.just("--set"), st.text(max_size=10)),
    st.tuples(st.just("--scale"), st.tuples(st.sampled_from(SCALE_TARGETS), NUMBERS).map("=".join)),
    st.tuples(st.just("--parameters"), st.sampled_from(["reber1979", "active", "nope", "/dev/null",
                                                        "/", "/nonexistent/x.toml", ""])),
    st.tuples(st.sampled_from(["--with", "--without"]), st.sampled_from(GROUPS)),
    st.tuples(st.just("--data-dir"), st.sampled_from([BAD_NBDL, "/nonexistent", "/", ""])),
    st.sampled_from([("--gravity",), ("--detail",), ("-q",), ("--bogus",), ("-h",)]),
    st.tuples(st.text(max_size=6)),
)
SCENARIOS = st.sampled_from(["landkof-1976", "huston-1976", "ewing-thomas-1972", "nbdl-15g-1635",
                             "nbdl-15g-9001", "nbdl-15g-9002", "nbdl-15g-9003", "no-such-run", ""])
COMMAND = st.one_of(
    st.tuples(st.just(["run"]), SCENARIOS, st.lists(OPTION, max_size=5)),
    st.tuples(st.just(["list"]), st.just(""), st.lists(st.sampled_from(
        [("--params",), ("--data-dir", BAD_NBDL), ("--data-dir", "/nonexistent"), ("-x",)]),
        max_size=2)),
    st.tuples(st.sampled_from([["frobnicate"], [], ["--version"], ["run", "--help"]]), st.just(""),
              st.just([])),
)


@two_tiers(25, fuzz_share=1.0, command=COMMAND)
def _command_line_prop(fuzz_counts, tmp_path_factory, command):
    """headneck with random arguments: 0 and the result files, or 2 and one error line."""
    words, scenario, options = command
    out = tmp_path_factory.mktemp("cli") / "out"
    argv = list(words) + ([scenario] if words == ["run"] else [])
    for opt in options:
        argv += list(opt)
    if words == ["run"]:
        argv += ["--out", str(out)]
    fuzz_counts["command lines"] += 1
    fuzz_counts["command-line values"] += len(argv)
    stdout, stderr = io.StringIO(), io.StringIO()
    # Keep each example short: runs over 4,000 steps are refused (the same one-line refusal as
    # beyond the real limit), and the figures, which are not fuzzed here, are not drawn.
    with mock.patch.object(limits, "MAX_STEPS", 4000), \
            mock.patch("headneck.cli._figure_jobs", lambda *a: []), \
            contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr), \
            warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(argv)
    # a warning would be a line on stderr more than the one the contract allows
    assert not caught, (argv, [str(w.message) for w in caught])
    err = stderr.getvalue().strip().splitlines()
    assert code in (0, 2), (argv, code, err)
    if code == 2:
        assert len(err) == 1 and err[0].startswith("headneck: error: "), (argv, err)
        fuzz_counts["command lines refused"] += 1
    elif words == ["run"] and "usage:" not in stdout.getvalue():
        assert not err, (argv, err)
        for f in ("results.csv", "units.csv", "summary.json"):
            assert (out / f).is_file(), (argv, f)
        fuzz_counts["command lines run"] += 1


test_random_command_lines, test_fuzz_random_command_lines = _command_line_prop
