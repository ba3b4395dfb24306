"""Command-line interface: ``headneck list``, ``headneck run SCENARIO`` and ``headneck validate``.

``headneck run`` simulates a built-in scenario and writes, into the output folder
(default ``results/<scenario>``):

- ``results.csv``: a ``time`` column (s) and one column per output: the main outputs
  (kinematics, section and disk loads, contacts, cord strains, angles, largest ligament and
  muscle stress and strain); with ``--detail`` also every ligament's and muscle's force, stress
  and strain;
- ``units.csv``: ``name,unit`` for every column of results.csv (SI);
- ``summary.json``: the run's settings, peaks of the main outputs with their times and the
  injury criteria of :mod:`headneck.analysis.criteria` (each criterion guarded: a failure is stored as an
  ``{"error": "..."}`` entry, never raised);
- ``head_kinematics.png`` and ``spine.png`` (:mod:`headneck.analysis.plotting`).

The files and the printed summary come from :mod:`headneck.analysis.report`, shared with ``crashsim run``.
A run that diverges writes results.csv, units.csv and summary.json (whose ``error`` records the
message, the time and the last good state) and then fails. Errors of headneck (unknown scenario,
bad parameter file or option, failed integration) are printed as one line
``headneck: error: <message>`` on stderr with exit code 2.

Each command imports what it needs when it runs: ``list`` no model kernels, ``run`` matplotlib
only to draw, ``validate`` the validation suite.
"""
from __future__ import annotations

import argparse
import math
import sys
import time as _time
from pathlib import Path
from typing import Any, Sequence


from . import __version__
from .errors import HeadneckError, SimulationError
from .mechanics.params import builtin_sets
from .analysis.report import ReportSpec, print_summary
from .scenarios import G0, get_scenario, list_scenarios, scenario_params
from .mechanics.model import DEFAULT_DT

PROG = "headneck"
#: Default recording interval, s: fine enough for the CFC 1000 filter of HIC (corner 2077.5 Hz
#: must lie below the Nyquist frequency 1/(2 record_dt)).
DEFAULT_RECORD_DT = 1.0e-4

#: Outputs whose peaks go into summary.json and the printed table: (name, display unit, factor).
MAIN_OUTPUTS: tuple[tuple[str, str, float], ...] = (
    ("head_rel.theta", "deg", 180.0 / math.pi),
    ("head_rel.x", "mm", 1e3),
    ("head_rel.z", "mm", 1e3),
    ("head.theta", "deg", 180.0 / math.pi),
    ("head.a_res", "g", 1.0 / G0),
    ("head.alpha", "rad/s2", 1.0),
    ("neck.upper.Fx", "N", 1.0),
    ("neck.upper.Fz", "N", 1.0),
    ("neck.upper.My", "N.m", 1.0),
    ("neck.lower.Fx", "N", 1.0),
    ("neck.lower.Fz", "N", 1.0),
    ("neck.lower.My", "N.m", 1.0),
    ("ligament.max_strain", "1", 1.0),
    ("ligament.max_stress", "MPa", 1e-6),
    ("muscle.max_strain", "1", 1.0),
    ("muscle.max_stress", "MPa", 1e-6),
)

#: The run report of headneck run: a criterion whose CFC filter the record step cannot carry
#: is an error in summary.json (record at <= 2.4e-4 s for HIC).
REPORT = ReportSpec(main=MAIN_OUTPUTS)


class UsageError(Exception):
    """A malformed command line (reported like every other error, exit code 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line instead of usage + message
        raise UsageError(message)


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a positive finite number of seconds, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Reber & Goldsmith (1979) planar head-neck model.")
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    lp = sub.add_parser("list", help="list the scenarios", description="List every scenario, "
                        "one line each with its description.")
    lp.add_argument("--data-dir", metavar="DIR", help="NBDL subject folder (default: package data)")
    lp.add_argument("--params", action="store_true",
                    help="also show each scenario's parameters and defaults (for run --set)")

    rp = sub.add_parser(
        "run", help="simulate a scenario and write results, summary and figures",
        description="Simulate SCENARIO and write results.csv, units.csv, summary.json, "
                    "head_kinematics.png and spine.png into the output folder.",
        epilog="examples: headneck run landkof-1976 --set tau=0.023 ; "
               "headneck run nbdl-15g-1635 --scale muscles.area=1.2 --out results/stiff")
    rp.add_argument("scenario", metavar="SCENARIO", help="scenario name (see headneck list)")
    rp.add_argument("--parameters", metavar="NAME|FILE",
                    help="built-in parameter set name (%s) or a TOML file (default: reber1979)"
                         % ", ".join(builtin_sets()))
    rp.add_argument("--with", dest="with_", action="append", default=[], metavar="GROUP",
                    help="switch an optional element group on (repeatable; see the set's [options])")
    rp.add_argument("--without", action="append", default=[], metavar="GROUP",
                    help="switch an optional element group off (repeatable)")
    rp.add_argument("--data-dir", metavar="DIR", help="NBDL subject folder (default: package data)")
    rp.add_argument("--out", metavar="DIR", help="output folder (default: results/<scenario>)")
    rp.add_argument("--dt", type=_positive_float, default=None, metavar="S",
                    help=f"RK4 step, s (default: the parameter set's [solver] dt, else {DEFAULT_DT:g})")
    rp.add_argument("--record-dt", type=_positive_float, metavar="S",
                    help=f"recording interval, s, a multiple of dt (default: the multiple of dt "
                         f"nearest {DEFAULT_RECORD_DT:g}; HIC's CFC 1000 filter needs <= 2.4e-4)")
    rp.add_argument("--gravity", action="store_true",
                    help="apply gravity (-z); the NBDL scenarios have it on anyway")
    rp.add_argument("--scale", action="append", default=[], metavar="kind.field[@group]=factor",
                    help="scale a parameter, e.g. muscles.area=1.2, ligaments.area@ALL=0.5, "
                         "springs.stiffness@disk=2 (repeatable)")
    rp.add_argument("--set", action="append", default=[], metavar="name=value", dest="set_",
                    help="scenario parameter, e.g. tau=0.0025, t_end=0.034, duration=0.02, "
                         "impact_point=0.01,0.02 (repeatable)")
    rp.add_argument("--detail", action="store_true",
                    help="also write every ligament's and muscle's force, stress and strain "
                         "(about 400 more columns in results.csv)")
    rp.add_argument("--quiet", "-q", action="store_true", help="print only where the files are")
    _add_validate_parser(sub)
    return p


# ------------------------------------------------------------------------------------------
def parse_set_options(items: Sequence[str]) -> dict[str, Any]:
    """``name=value`` -> {name: float}; ``x,z`` values give a tuple of floats."""
    out: dict[str, Any] = {}
    for item in items:
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise UsageError(f"--set {item!r}: expected name=value, e.g. tau=0.0025")
        try:
            parts = [float(v) for v in value.split(",")]
        except ValueError:
            raise UsageError(f"--set {item!r}: value {value!r} is not a number") from None
        out[name] = parts[0] if len(parts) == 1 else tuple(parts)
    return out


# ------------------------------------------------------------------------------------------
def cmd_list(args) -> int:
    names = list_scenarios(args.data_dir)
    width = max(len(n) for n in names)
    for name in names:
        try:
            sc = get_scenario(name, args.data_dir)
            desc = sc.description
        except HeadneckError as exc:
            sc, desc = None, f"(cannot be built: {exc})"
        print(f"{name:<{width}}  {desc}")
        if args.params:
            if sc is not None:
                pv = ", ".join(f"{k}={_fmt_param(v)}" for k, v in sc.params.items())
            else:
                pv = ", ".join(scenario_params(name, args.data_dir))
            print(f"{'':<{width}}    parameters: {pv}")
    return 0


def _fmt_param(v: Any) -> str:
    if isinstance(v, (tuple, list)):
        return ",".join(f"{float(x):g}" for x in v)
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def cmd_run(args) -> int:
    """Simulate, then write the report (headneck.analysis.report) and the figures, drawn meanwhile by a
    helper process (headneck.analysis.plotjobs); a failed run writes what it recorded and its error
    record, then fails with one line."""
    from .analysis.plotjobs import PlotWorkers
    with PlotWorkers(n=1) as workers:   # importing matplotlib overlaps the simulation
        return _run(args, workers)


def _run(args, workers) -> int:
    from .mechanics.model import compile_model
    from .mechanics.params import load_parameters, parse_scale_option
    from .analysis.report import write_report
    from .mechanics.simulator import simulate
    setp = parse_set_options(args.set_)
    scenario = get_scenario(args.scenario, args.data_dir, **setp)
    options = {**{g: True for g in args.with_}, **{g: False for g in args.without}}
    ps = load_parameters(args.parameters, options)
    for s in args.scale:
        ps = parse_scale_option(ps, s)
    model = compile_model(ps)
    dt = args.dt if args.dt is not None else model.dt
    record_dt = args.record_dt if args.record_dt is not None else _default_record_dt(dt)
    out = Path(args.out) if args.out else Path("results") / scenario.name

    t0 = _time.perf_counter()
    try:
        result = simulate(model, scenario.inputs, scenario.duration, dt=dt, record_dt=record_dt,
                          gravity=args.gravity or scenario.gravity, rigid_base=scenario.rigid_base,
                          impact_point=scenario.impact_point,
                          base="prescribed", detail=args.detail)
    except SimulationError as exc:     # no lost results: report what was computed, then fail
        result = getattr(exc, "partial", None)
        if result is None:
            raise
    wall = _time.perf_counter() - t0

    settings = {
        "headneck_version": __version__, "scenario": scenario.name,
        "description": scenario.description, "scenario_base": scenario.base,
        "params": scenario.params, "parameter_file": ps.path,
        "parameter_set": ps.meta.get("name"),
        "options": {name: o.enabled for name, o in ps.options.items()}, "scale": list(args.scale),
        "duration": scenario.duration, "dt": dt, "record_dt": record_dt,
        "steps": int(round(scenario.duration / dt)), "gravity": bool(args.gravity or scenario.gravity),
        "impact_point": scenario.impact_point, "detail": bool(args.detail), "wall_time_s": wall,
    }

    def figures(folder: Path):
        workers.start(_figure_jobs(result, model, scenario, folder))
        return workers.finish

    summary = write_report(result, REPORT, settings, out, None if result.error else figures)
    if args.quiet:
        print(out)
    else:
        print_summary(summary, REPORT, _header(summary), out)
    if result.error:
        raise SimulationError(f"{result.error} (results up to t = {result.time[-1]:.6g} s "
                              f"written to {out}/)")
    return 0


def _default_record_dt(dt: float) -> float:
    """The multiple of dt nearest DEFAULT_RECORD_DT (dt itself if dt is larger or tiny)."""
    ratio = DEFAULT_RECORD_DT / dt
    return max(1, int(round(ratio))) * dt if math.isfinite(ratio) else dt


def _figure_jobs(result, model, scenario, out: Path) -> list:
    """head_kinematics.png (with the NBDL reference where there is one) and spine.png."""
    ref = scenario.reference if hasattr(scenario.reference, "head_rot") else None
    title = {"title": scenario.name}
    return [("head_kinematics", "headneck.analysis.plotting:plot_head_kinematics",
             (result, model, out / "head_kinematics.png"), {"reference": ref, **title}),
            ("spine", "headneck.analysis.plotting:plot_spine", (result, model, out / "spine.png"), title)]


def _header(s: dict) -> list[str]:
    """The first lines of the printed summary: scenario, parameters, settings."""
    return [f"{s['scenario']}: {s['description']}",
            f"  parameters {s['parameter_set']} ({s['parameter_file']})"
            + (f", scaled {' '.join(s['scale'])}" if s["scale"] else ""),
            f"  {s['duration'] * 1e3:g} ms, dt {s['dt']:g} s, {s['steps']} RK4 steps, gravity "
            f"{'on' if s['gravity'] else 'off'}, {s['wall_time_s']:.2f} s wall"]


# ------------------------------------------------------------------------------------------
def _add_validate_parser(sub) -> None:
    """``headneck validate [--out DIR]``: the generated validation report (headneck.validation)."""
    vp = sub.add_parser(
        "validate", help="run every validation case and write the generated validation report",
        description="Run the paper's runs, the NBDL 15 g subjects, the step-convergence study and "
                    "the energy balance, and write DIR/validation.md with its figures in "
                    "DIR/validation/ (generated: never edit them by hand).")
    vp.add_argument("--out", metavar="DIR", default="docs", help="output folder (default: docs)")
    vp.add_argument("--data-dir", metavar="DIR", help="NBDL subject folder (default: package data)")


def cmd_validate(args) -> int:
    from .validation import generate_report  # matplotlib and scipy only when validating
    out = Path(args.out)
    cmd = "headneck validate" + ("" if args.out == "docs" else f" --out {args.out}") \
        + (f" --data-dir {args.data_dir}" if args.data_dir else "")
    md = generate_report(out, data_dir=args.data_dir, command=cmd)
    print(md)
    return 0


# ------------------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 2 error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command == "list":
            return cmd_list(args)
        if args.command == "validate":
            return cmd_validate(args)
        return cmd_run(args)
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else 0
    except (HeadneckError, UsageError, OSError) as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
