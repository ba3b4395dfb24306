"""Run 3 number by number: the paper's printed results against the replica (``reber1979``) with
its own element set, with the optional groups, and with the variants tried where a target is
missed (docs/validation.md, section 1).

Every quantity is computed from a recorded ``detail=True`` run; SI in, display units out."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..analysis import tissue
from ..points import segment_trig
from ..mechanics.dynamics import make_scratch
from ..mechanics.facets import facet_forces
from ..mechanics.model import Model, compile_model
from ..mechanics.params import ParameterSet, load_parameters, scale
from ..scenarios import get_scenario
from ..mechanics.simulator import Result, SimulationError
from .cases import run_scenario
from .targets import DEG

#: The paper's Run 3 numbers (Reber & Goldsmith 1979, pp. 219-221; model-notes.md section 5).
PAPER_EXCURSION_TIME = 0.140       # s, maximum spinal excursion (Fig. 15)
PAPER_LIGAMENT = (10e6, 3.5)       # Pa, strain (Fig. 16)
PAPER_MUSCLE = (4e6, 1.1)          # Pa, strain (Fig. 17)
PAPER_CORD = (1.52, 52.4, 0.100)   # C6-C7 cord strain, angular dislocation (deg), at 100 ms
PAPER_UPPER_CORD = (0.4, 30.0)     # C2-C3 and head-C1: strain and angle "of the order of"
#: Target tolerances of the issue "reber1979 as the paper's model".
TOL_TIME = 0.015                   # s
TOL_REL = 0.30                     # relative, for stresses, strains and angles
MANY_MS = 0.010                    # s above 0.5 MPa that counts as "for many ms"
ALL_OPTIONS = ("endplate_contact", "thorax_springs", "chin_chest_contact")


@dataclass(frozen=True)
class Variant:
    """A way to run Run 3: optional groups switched on, scale factors, scenario parameters."""
    label: str
    options: dict = field(default_factory=dict)
    scales: tuple = ()              # ((kind, field, factor), ...) for headneck.mechanics.params.scale
    scenario: dict = field(default_factory=dict)

    def params(self, base: str | None = None) -> ParameterSet:
        ps = load_parameters(base, self.options)
        for kind, fld, factor in self.scales:
            ps = scale(ps, kind, fld, factor)
        return ps


#: The element sets shown side by side in the table (the paper's set first).
SETS: tuple[Variant, ...] = (
    Variant("the paper's element set"),
    Variant("+ chin-chest contact", {"chin_chest_contact": True}),
    Variant("+ all optional groups", {k: True for k in ALL_OPTIONS}),
)
#: Variants tried for the missed targets (the mechanisms the paper and literature name).
VARIANTS: tuple[Variant, ...] = SETS + (
    Variant("all groups, ligament areas ×0.3 (the paper: its replica's areas were inaccurate)",
            {k: True for k in ALL_OPTIONS}, (("ligaments", "area", 0.3),)),
    Variant("chin-chest, ligament areas ×0.1", {"chin_chest_contact": True},
            (("ligaments", "area", 0.1),)),
    Variant("paper set, pulse ending at 34.0 ms (the other reading of the scan)",
            scenario={"t_end": 0.034}),
    Variant("paper set, dashpots ×333 (1000 N·s/m, the previous reading of the unit)",
            scales=(("dampers", "damping", 1000.0 / 3.0),)),
)


@dataclass
class Run3:
    """A Run 3 result with the numbers the paper prints, computed from it."""
    variant: Variant
    model: Model
    result: Result
    error: str = ""                 # the run ended early (SimulationError), else ""
    penetration: tuple[float, float] = (0.0, 0.0)   # chin behind the chest surface: m, at s

    @property
    def t(self) -> np.ndarray:
        return self.result.time

    def loads(self) -> dict[str, tissue.ElementLoad]:
        """Per-element stress summaries (computed once)."""
        if "_loads" not in self.__dict__:
            self.__dict__["_loads"] = {e.name: e for e in tissue.element_loads(self.result)}
        return self.__dict__["_loads"]

    def most_loaded(self, kind: str) -> tissue.ElementLoad:
        return max((e for e in self.loads().values() if e.kind == kind), key=lambda e: e.peak_stress)

    def excursion(self) -> tuple[float, float]:
        """Largest head rotation relative to T3 (rad) and its time (s)."""
        return tissue.peak(self.t, self.result["head_rel.theta"], "max")

    def c1_head_ligaments(self) -> list[tissue.ElementLoad]:
        A, names = self.model.arrays, self.model.segment_names
        head, c1 = len(names) - 1, names.index("C1")
        ids = {self.model.element_names[e] for e in range(len(self.model.element_names))
               if self.model.element_kinds[e] == "ligament"
               and {int(A.el_seg[e, 0]), int(A.el_seg[e, 1])} == {head, c1}}
        return sorted((v for k, v in self.loads().items() if k in ids and v.kind == "ligament"),
                      key=lambda e: -e.peak_stress)

    def ssl(self) -> tissue.ElementLoad:
        return max((e for e in self.loads().values() if e.kind == "ligament"
                    and e.name.startswith(("SSL.", "NUCH."))), key=lambda e: e.peak_stress)

    def cord(self, level: str, time: float | None = None) -> tuple[float, float, float]:
        """Cord strain, intervertebral angle (deg) and cord-segment angle (deg) at a level, at
        ``time`` or at their largest magnitudes."""
        r = self.result
        series = (r[f"cord.{level}.strain"], r[f"angle.{level}"] * DEG, r[f"cord.{level}.angle"] * DEG)
        if time is None:
            return tuple(float(s[np.argmax(np.abs(s))]) for s in series)
        return tuple(tissue.value_at(self.t, s, time) for s in series)

    def largest_cord_level(self) -> str:
        cs = {n[5:-7]: self.result[n].max() for n in self.result.names
              if n.startswith("cord.") and n.endswith(".strain")}
        return max(cs, key=cs.get)


def chin_penetration(ps_with_chin: ParameterSet, states: np.ndarray) -> tuple[float, float, int]:
    """Deepest penetration (m) of the chin line behind the chest line over the recorded states,
    its row, measured with the chin-chest pair of ``ps_with_chin`` (whether or not the run had
    it): a run without the contact lets the head pass into the torso."""
    m = compile_model(ps_with_chin)
    i = m.contact_names.index("chin_chest.head_torso")
    A = m.arrays
    S = make_scratch(A, 1)
    n = m.n_segments
    depth = np.zeros(len(states))
    for k, y in enumerate(states):
        cs = segment_trig(y, n)
        facet_forces(y, n, A, cs, S.Q, S.fc_force, S.fc_depth, S.fc_app, S.cand)
        depth[k] = S.fc_depth[i]
    j = int(np.argmax(depth))
    return float(depth[j]), j, i


def run3(variant: Variant, base: str | None = None) -> Run3:
    """Run 3 (ewing-thomas-1972, detail) for one variant; a run that ends early keeps its part."""
    ps = variant.params(base)
    model = compile_model(ps)
    sc = get_scenario("ewing-thomas-1972", **variant.scenario)
    err = ""
    try:
        r = run_scenario(model, sc)
    except SimulationError as e:
        r, err = e.partial, str(e)
    chin = variant.params(base) if variant.options.get("chin_chest_contact") else \
        Variant("", {**variant.options, "chin_chest_contact": True}, variant.scales).params(base)
    depth, j, _ = chin_penetration(chin, r.states)
    return Run3(variant, model, r, err, (depth, float(r.time[j])))


def _rel(x: float, ref: float) -> float:
    return x / ref - 1.0


def targets(run: Run3) -> list[tuple[str, bool, str]]:
    """The issue's five Run 3 targets: (target, met, the model's numbers)."""
    out = []
    th, tth = run.excursion()
    out.append((f"time of the largest spinal excursion within {TOL_TIME * 1e3:.0f} ms of 140 ms",
                abs(tth - PAPER_EXCURSION_TIME) <= TOL_TIME, f"{tth * 1e3:.0f} ms ({th * DEG:.0f}°)"))
    lig = run.most_loaded("ligament")
    c1 = {e.name for e in run.c1_head_ligaments()}
    kind_ok = lig.name.startswith(("SSL.", "NUCH.")) or lig.name in c1
    out.append(("largest ligament stress 10 MPa ±30 % at strain 3.5 ±30 %, a supraspinous or C1-head ligament",
                abs(_rel(lig.peak_stress, PAPER_LIGAMENT[0])) <= TOL_REL
                and abs(_rel(lig.strain_at_peak, PAPER_LIGAMENT[1])) <= TOL_REL and kind_ok,
                f"{lig.peak_stress / 1e6:.1f} MPa at {lig.strain_at_peak:.2f} ({lig.name})"))
    mus = run.most_loaded("muscle")
    out.append(("largest muscle stress 4 MPa ±30 % at strain 1.1 ±30 %",
                abs(_rel(mus.peak_stress, PAPER_MUSCLE[0])) <= TOL_REL
                and abs(_rel(mus.strain_at_peak, PAPER_MUSCLE[1])) <= TOL_REL,
                f"{mus.peak_stress / 1e6:.1f} MPa at {mus.strain_at_peak:.2f} ({mus.name})"))
    group = [run.ssl()] + run.c1_head_ligaments()
    out.append((f"supraspinous and the three C1-head ligaments above 0.5 MPa for ≥ {MANY_MS * 1e3:.0f} ms",
                all(e.time_above >= MANY_MS for e in group),
                ", ".join(f"{e.name} {e.time_above * 1e3:.0f} ms" for e in group)))
    lv = run.largest_cord_level()
    s100, a100, c100 = run.cord("C6_C7", PAPER_CORD[2])
    ok_v = abs(_rel(s100, PAPER_CORD[0])) <= TOL_REL
    ok_a = abs(_rel(a100, PAPER_CORD[1])) <= TOL_REL or abs(_rel(c100, PAPER_CORD[1])) <= TOL_REL
    out.append(("largest cord strain at C6-C7; at 100 ms strain 1.52 ±30 % and angle 52.4° ±30 % (either measure)",
                lv == "C6_C7" and ok_v and ok_a,
                f"largest at {lv.replace('_', '-')}; C6-C7 at 100 ms: {s100:.2f}, "
                f"{a100:.1f}° intervertebral, {c100:.1f}° cord segment"))
    return out


def number_rows(runs: list[Run3]) -> list[list[str]]:
    """Every number the paper prints for Run 3, the model's per run and model/paper."""
    rows: list[list[str]] = []

    def row(label: str, paper: str, cell: Callable[[Run3], tuple[str, float | None]]):
        cells = []
        for r in runs:
            text, ratio = cell(r)
            cells.append(text + ("" if ratio is None else f" (×{ratio:.2f})"))
        rows.append([label, paper] + cells)

    def exc(r):
        th, t = r.excursion()
        return f"{t * 1e3:.0f} ms, {th * DEG:.0f}°", t / PAPER_EXCURSION_TIME
    row("time of the largest spinal excursion (head rotation rel. T3)", "≈ 140 ms", exc)

    def facets(r):
        i = int(np.argmin(np.abs(r.t - r.excursion()[1])))
        fac = [n for n in r.result.names if n.startswith("facet.") and n.endswith(".contact")]
        return f"{int(sum(r.result[n][i] for n in fac))} of {len(fac)}", None
    row("facets in contact at the largest excursion", "numerous", facets)
    row("head passes into the torso (chin behind the chest surface)", "—",
        lambda r: ((f"yes: {r.penetration[0] * 1e3:.0f} mm at {r.penetration[1] * 1e3:.0f} ms"
                    if r.penetration[0] > 0.02 else f"no ({r.penetration[0] * 1e3:.0f} mm)"), None))
    for kind, (s, e), fig in (("ligament", PAPER_LIGAMENT, "16"), ("muscle", PAPER_MUSCLE, "17")):
        def top(r, kind=kind, s=s):
            x = r.most_loaded(kind)
            return f"{x.peak_stress / 1e6:.2f} MPa ({x.name})", x.peak_stress / s

        def strain(r, kind=kind, e=e):
            x = r.most_loaded(kind)
            return f"{x.strain_at_peak:.2f}", x.strain_at_peak / e
        row(f"largest {kind} stress (Fig. {fig})", f"{s / 1e6:g} MPa", top)
        row("its strain", f"{e:g}", strain)
    row("supraspinous ligament: peak / 0.5 MPa, time above", "up to ×10, many ms",
        lambda r: (f"{r.ssl().name} ×{r.ssl().ratio:.1f}, {r.ssl().time_above * 1e3:.0f} ms", None))
    for k in range(3):
        row(f"C1-head ligament {k + 1}: peak / 0.5 MPa, time above", "up to ×10, many ms",
            lambda r, k=k: (f"{r.c1_head_ligaments()[k].name} ×{r.c1_head_ligaments()[k].ratio:.1f}, "
                            f"{r.c1_head_ligaments()[k].time_above * 1e3:.0f} ms", None))
    row("level of the largest cord (PLL) strain", "C6-C7",
        lambda r: (r.largest_cord_level().replace("_", "-"), None))
    row("cord strain at C6-C7, 100 ms", "1.52",
        lambda r: (f"{r.cord('C6_C7', 0.1)[0]:.2f}", r.cord("C6_C7", 0.1)[0] / PAPER_CORD[0]))
    row("angular dislocation C6-C7, 100 ms: intervertebral", "52.4°",
        lambda r: (f"{r.cord('C6_C7', 0.1)[1]:.1f}°", r.cord("C6_C7", 0.1)[1] / PAPER_CORD[1]))
    row("angular dislocation C6-C7, 100 ms: cord segment vs C7", "52.4°",
        lambda r: (f"{r.cord('C6_C7', 0.1)[2]:.1f}°", r.cord("C6_C7", 0.1)[2] / PAPER_CORD[1]))
    for lv, lab in (("C2_C3", "C2-C3"), ("C1_C2", "C1-C2 (no PLL above C1; nearest to head-C1)")):
        row(f"largest cord strain {lab}", "≈ 0.4",
            lambda r, lv=lv: (f"{r.cord(lv)[0]:.2f}", r.cord(lv)[0] / PAPER_UPPER_CORD[0]))
        row(f"largest angle {lab}: intervertebral / cord segment", "≈ 30°",
            lambda r, lv=lv: (f"{r.cord(lv)[1]:.0f}° / {r.cord(lv)[2]:.0f}°", None))
    for lv in ("T2_T3", "C7_T1", "C4_C5"):
        def disk(r, lv=lv):
            d = tissue.disk_loads(r.result).get(lv)
            if d is None:
                return "—", None
            return (f"axial {d['axial'].min():.0f} … {d['axial'].max():.0f} N, "
                    f"shear {d['shear'].min():.0f} … {d['shear'].max():.0f} N"), None
        row(f"disk {lv.replace('_', '-')} loads (Figs. 18-20)", "within Kulak et al. 1976 test ranges", disk)
    return rows
