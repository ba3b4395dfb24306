"""Parameter files: loading, validation and scaling.

A parameter file is TOML (format in ``docs/model.md``, section "Parameter file"). Every numeric
value is an inline table ``{value = ..., source = "..."}``; an attachment point is
``{segment = "C4", point = [x, z], source = "..."}`` with (x, z) in metres in the segment's
moving frame (origin at the CG, axes parallel to the global frame in the initial posture).

``load_parameters(path=None)`` returns a validated :class:`ParameterSet`; every problem raises
:class:`~headneck.errors.ParameterError` with one line ``file: element: field: what``.
"""
from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .errors import ParameterError
from .laws import OPTIONAL_CONSTANTS
from .laws import TABLES as LAW_TABLES

DEFAULT_FILE = Path(__file__).parent / "data" / "reber1979.toml"

# Physical bounds used by validation (SI). Wider than the paper's ranges on purpose: a user's
# file may leave the paper's ranges, but not physics.
BOUNDS: dict[str, tuple[float, float]] = {
    "mass": (1e-4, 100.0),            # kg
    "inertia": (1e-8, 10.0),          # kg m^2
    "area": (1e-8, 1e-2),             # m^2
    "stiffness": (1.0, 1e9),          # N/m
    "damping": (0.0, 1e5),            # N s/m
    "coordinate": (-1.0, 1.0),        # m
    "angle": (-math.pi, math.pi),     # rad
    "length": (1e-4, 0.2),            # m (pedicle bars)
    "diameter": (1e-4, 0.05),         # m
    "modulus": (1e6, 1e12),           # Pa
    "law": (0.0, 1e9),                # law constants
    "step": (1e-7, 1e-2),             # s, integration step
    "fraction": (0.0, 1.0),           # activation levels
    "gain": (-1e3, 1e3),              # 1/rad, feedback gains
}


@dataclass(frozen=True)
class Value:
    """A number (or vector) with its source."""
    value: Any
    source: str


@dataclass(frozen=True)
class Point:
    """An attachment point: segment name and (x, z) in the segment's moving frame, m."""
    segment: str
    x: float
    z: float
    source: str


@dataclass(frozen=True)
class Segment:
    name: str
    mass: Value          # kg
    inertia: Value       # kg m^2, about the CG, sagittal
    cg: Value            # [x, z] m, global, initial posture


@dataclass(frozen=True)
class Landmark:
    name: str
    point: Point


@dataclass(frozen=True)
class Ligament:
    name: str
    group: str
    level: str
    a: Point
    b: Point
    area: Value          # m^2
    option: str = ""     # optional element group ("" = always present; see [options])
    law: str = "rubber"  # "rubber" (Table 1) or "toe_linear" (needs stiffness, toe, failure)
    stiffness: Value | None = None   # N/m, linear region (toe_linear)
    toe: Value | None = None         # m, toe length x0: the linear region starts at 2 x0
    failure: Value | None = None     # m, elongation at failure


@dataclass(frozen=True)
class Muscle:
    name: str
    group: str
    a: Point
    b: Point
    area: Value          # m^2
    damping: Value       # N s/m
    option: str = ""     # optional element group ("" = always present; see [options])
    law: str = "kelvin_voigt"        # "kelvin_voigt" (Table 1) or "hill" (needs drive)
    drive: str = ""                  # activation drive of a Hill muscle (see [activation])
    via: tuple = ()                  # via points (Point) from a to b: a curved path (de Jager 1996)


@dataclass(frozen=True)
class Spring:
    name: str
    structure: str       # "disk" | "facet" | "thorax"
    level: str
    a: Point
    b: Point
    stiffness: Value     # N/m
    option: str = ""     # optional element group ("" = always present; see [options])


@dataclass(frozen=True)
class Damper:
    name: str
    structure: str       # "disk" | "facet" | "pure"
    level: str
    a: Point
    b: Point
    damping: Value       # N s/m
    option: str = ""     # optional element group ("" = always present; see [options])
    law: str = "kelvin_voigt"        # "kelvin_voigt" (Table 1) or "hill" (needs drive)
    drive: str = ""                  # activation drive of a Hill muscle (see [activation])


@dataclass(frozen=True)
class Pedicle:
    """Two round bars (Fig. 6): lengths L1, L2 (m), diameters d1, d2 (m), inclination alpha (rad)
    of the bars to the contact force, Young's modulus E (Pa)."""
    L1: float
    d1: float
    L2: float
    d2: float
    alpha: float
    E: float
    source: str


@dataclass(frozen=True)
class Facet:
    """A contact pair (Eqs. 9-13): articular facets (kind "facet"), vertebral endplates (kind
    "endplate", the same law keeping the bodies from passing through a collapsed disc) or the chin
    against the chest (kind "chin_chest")."""
    name: str            # level, e.g. "C4_C5"
    kind: str            # "facet" | "endplate" | "chin_chest"
    upper: str
    lower: str
    upper_surface: Value  # [[x1, z1], [x2, z2]] upper segment frame, m
    lower_surface: Value  # [[x1, z1], [x2, z2]] lower segment frame, m
    pedicle: Pedicle
    option: str = ""     # optional element group ("" = always present; see [options])


@dataclass(frozen=True)
class Disk:
    """Output frame of a disk level: centre (lower segment frame, m) and axis angle (rad, from
    the lower segment's z axis, positive toward +x)."""
    name: str
    upper: str
    lower: str
    center: Value
    axis_angle: Value


@dataclass(frozen=True)
class Option:
    """A named optional element group: elements beyond the paper's set (or any set's core),
    switched on or off in the file (``[options.NAME]``) and by the user."""
    name: str
    enabled: bool
    description: str


@dataclass(frozen=True)
class ParameterSet:
    """A validated parameter set. Immutable; use :func:`scale` to derive variants."""
    path: str
    meta: dict
    laws: dict                      # {"ligament": {"a": Value, ...}, "muscle": {...}}
    segments: tuple[Segment, ...]
    landmarks: tuple[Landmark, ...] = ()
    ligaments: tuple[Ligament, ...] = ()
    muscles: tuple[Muscle, ...] = ()
    springs: tuple[Spring, ...] = ()
    dampers: tuple[Damper, ...] = ()
    facets: tuple[Facet, ...] = ()
    disks: tuple[Disk, ...] = ()
    table2: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)   # optional group -> Option (all, on or off)
    solver: dict = field(default_factory=dict)    # {"dt": Value}: the set's RK4 step, s
    activation: dict = field(default_factory=dict)  # constants (Value) and "drives": {name: {base, level}}

    def enabled(self, option: str) -> bool:
        """True if elements of this optional group are part of the set."""
        return option == "" or self.options[option].enabled

    def segment_index(self, name: str) -> int:
        return [s.name for s in self.segments].index(name)


# ----------------------------------------------------------------------------------------------
# Schema: for each table kind, its fields and how to read them.
# Field readers: "str", "value:<bound>", "vec2:<bound>", "seg2:<bound>", "point", "points" (an
# array of points), "seg", "pedicle"
_SCHEMA: dict[str, dict[str, str]] = {
    "segments": {"name": "str", "mass": "value:mass", "inertia": "value:inertia",
                 "cg": "vec2:coordinate"},
    "landmarks": {"name": "str", "point": "point"},
    "ligaments": {"name": "str", "group": "str", "level": "str", "a": "point", "b": "point",
                  "area": "value:area"},
    "muscles": {"name": "str", "group": "str", "a": "point", "b": "point", "area": "value:area",
                "damping": "value:damping"},
    "springs": {"name": "str", "structure": "str", "level": "str", "a": "point", "b": "point",
                "stiffness": "value:stiffness"},
    "dampers": {"name": "str", "structure": "str", "level": "str", "a": "point", "b": "point",
                "damping": "value:damping"},
    "facets": {"name": "str", "kind": "str", "upper": "seg", "lower": "seg", "upper_surface": "seg2:coordinate",
               "lower_surface": "seg2:coordinate", "pedicle": "pedicle"},
    "disks": {"name": "str", "upper": "seg", "lower": "seg", "center": "vec2:coordinate",
              "axis_angle": "value:angle"},
}
_OPTIONAL = {"option"}   # fields an element may omit (its default applies)
_OPTIONAL_IN = {"ligaments", "muscles", "springs", "dampers", "facets"}
_LAW_FIELDS = {   # per kind: optional law-specific fields and their readers
    "ligaments": {"law": "str", "stiffness": "value:stiffness", "toe": "value:length",
                  "failure": "value:length"},
    "muscles": {"law": "str", "drive": "str", "via": "points"},
}
_ELEMENT_LAWS = {"ligaments": {"rubber": (), "toe_linear": ("stiffness", "toe", "failure")},
                 "muscles": {"kelvin_voigt": (), "hill": ("drive",)}}
_CLASSES = {"segments": Segment, "landmarks": Landmark, "ligaments": Ligament, "muscles": Muscle,
            "springs": Spring, "dampers": Damper, "facets": Facet, "disks": Disk}
_STRUCTURES = {"springs": ("disk", "facet", "thorax"), "dampers": ("disk", "facet", "pure")}
_KINDS = {"facets": ("facet", "endplate", "chin_chest", "posterior_stop")}
_LAWS = {t: keys for t, keys in LAW_TABLES.items() if t != "activation"}
_ACTIVATION = LAW_TABLES["activation"]
_LAW_TABLE_OF = {("ligaments", "rubber"): "ligament", ("muscles", "kelvin_voigt"): "muscle",
                 ("muscles", "hill"): "hill"}
_PEDICLE = {"L1": "length", "d1": "diameter", "L2": "length", "d2": "diameter",
            "alpha": "angle", "E": "modulus"}
_TOP = {"meta", "laws", "table2", "options", "solver", "activation", *_SCHEMA}
_SOLVER = {"dt": "step"}


class _Reader:
    """Reads one file; every error names file, element and field."""

    def __init__(self, path: str):
        self.path = path
        self.segments: set[str] = set()
        self.options: dict[str, Option] = {}
        self.drives: set[str] = set()

    def fail(self, where: str, fld: str, what: str) -> None:
        raise ParameterError(f"{self.path}: {where}: {fld}: {what}")

    def number(self, where: str, fld: str, x: Any, bound: str) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            self.fail(where, fld, f"expected a number, got {type(x).__name__} {x!r}")
        x = float(x)
        lo, hi = BOUNDS[bound]
        if not math.isfinite(x) or not lo <= x <= hi:
            self.fail(where, fld, f"{x!r} outside the physical bounds [{lo:g}, {hi:g}] ({bound})")
        return x

    def table(self, where: str, fld: str, x: Any, keys: Iterable[str],
              optional: Iterable[str] = ()) -> dict:
        if not isinstance(x, dict):
            self.fail(where, fld, f"expected a table, got {type(x).__name__}")
        keys, optional = set(keys), set(optional)
        unknown = set(x) - keys - optional
        if unknown:
            self.fail(where, fld, f"unknown key(s) {sorted(unknown)}; valid: {sorted(keys | optional)}")
        missing = keys - set(x)
        if missing:
            self.fail(where, fld, f"missing key(s) {sorted(missing)}")
        return x

    def source(self, where: str, fld: str, s: Any) -> str:
        if not isinstance(s, str) or not s.strip():
            self.fail(where, fld, "every value needs a non-empty 'source' string")
        return s

    def read(self, kind: str, where: str, fld: str, spec: str, x: Any) -> Any:
        rd, _, bound = spec.partition(":")
        if rd == "str":
            if not isinstance(x, str) or not x:
                self.fail(where, fld, f"expected a non-empty string, got {x!r}")
            if kind in _STRUCTURES and fld == "structure" and x not in _STRUCTURES[kind]:
                self.fail(where, fld, f"{x!r} is not one of {_STRUCTURES[kind]}")
            if kind in _KINDS and fld == "kind" and x not in _KINDS[kind]:
                self.fail(where, fld, f"{x!r} is not one of {_KINDS[kind]}")
            return x
        if rd == "seg":
            if x not in self.segments:
                self.fail(where, fld, f"segment {x!r} does not exist; segments: {sorted(self.segments)}")
            return x
        if rd == "value":
            t = self.table(where, fld, x, ("value", "source"))
            return Value(self.number(where, fld, t["value"], bound), self.source(where, fld, t["source"]))
        if rd in ("vec2", "seg2"):
            t = self.table(where, fld, x, ("value", "source"))
            v = t["value"]
            shape_ok = (isinstance(v, list) and len(v) == 2 and
                        (rd == "vec2" or all(isinstance(p, list) and len(p) == 2 for p in v)))
            if not shape_ok:
                self.fail(where, fld, f"expected {'[x, z]' if rd == 'vec2' else '[[x1, z1], [x2, z2]]'}, got {v!r}")
            if rd == "vec2":
                val = [self.number(where, fld, c, bound) for c in v]
            else:
                val = [[self.number(where, fld, c, bound) for c in p] for p in v]
            return Value(val, self.source(where, fld, t["source"]))
        if rd == "point":
            t = self.table(where, fld, x, ("segment", "point", "source"))
            seg = self.read(kind, where, f"{fld}.segment", "seg", t["segment"])
            p = t["point"]
            if not (isinstance(p, list) and len(p) == 2):
                self.fail(where, f"{fld}.point", f"expected [x, z], got {p!r}")
            px, pz = (self.number(where, f"{fld}.point", c, "coordinate") for c in p)
            return Point(seg, px, pz, self.source(where, fld, t["source"]))
        if rd == "points":
            if not isinstance(x, list) or not x:
                self.fail(where, fld, f"expected a non-empty array of {{segment, point, source}}, got {x!r}")
            return tuple(self.read(kind, where, f"{fld}[{i}]", "point", p) for i, p in enumerate(x))
        if rd == "pedicle":
            t = self.table(where, fld, x, (*_PEDICLE, "source"))
            vals = {k: self.number(where, f"{fld}.{k}", t[k], b) for k, b in _PEDICLE.items()}
            return Pedicle(**vals, source=self.source(where, fld, t["source"]))
        raise AssertionError(spec)  # pragma: no cover

    def element(self, kind: str, i: int, raw: Any) -> Any:
        if not isinstance(raw, dict):
            self.fail(f"{kind}[{i}]", "-", "expected a table")
        where = f"{kind}[{i}] {raw.get('name', '?')!s}"
        opt = (_OPTIONAL if kind in _OPTIONAL_IN else set()) | set(_LAW_FIELDS.get(kind, {}))
        t = self.table(where, "-", raw, _SCHEMA[kind], opt)
        vals = {f: self.read(kind, where, f, spec, t[f]) for f, spec in _SCHEMA[kind].items()}
        for f, spec in _LAW_FIELDS.get(kind, {}).items():
            if f in t:
                vals[f] = self.read(kind, where, f, spec, t[f])
        if kind in _ELEMENT_LAWS:
            law = vals.get("law", next(iter(_ELEMENT_LAWS[kind])))
            if law not in _ELEMENT_LAWS[kind]:
                self.fail(where, "law", f"{law!r} is not one of {sorted(_ELEMENT_LAWS[kind])}")
            need = [f for f in _ELEMENT_LAWS[kind][law] if f not in vals]
            if need:
                self.fail(where, need[0], f"law {law!r} needs {', '.join(need)}")
            if law == "hill" and vals["drive"] not in self.drives:
                self.fail(where, "drive", f"{vals['drive']!r} is not a drive of [activation.drives]; "
                                          f"drives: {sorted(self.drives) or 'none'}")
        if "option" in t:
            name = t["option"]
            if name not in self.options:
                self.fail(where, "option", f"{name!r} is not declared in [options]; declared: "
                                           f"{sorted(self.options) or 'none'}")
            vals["option"] = name
        return _CLASSES[kind](**vals)

    def read_options(self, raw: Any) -> dict[str, Option]:
        """[options.NAME] = {enabled = bool, description = "..."}."""
        if not isinstance(raw, dict):
            self.fail("options", "-", "expected a table of NAME = {enabled, description}")
        out = {}
        for name, t in raw.items():
            t = self.table(f"options.{name}", "-", t, ("enabled", "description"))
            if not isinstance(t["enabled"], bool):
                self.fail(f"options.{name}", "enabled", f"expected true or false, got {t['enabled']!r}")
            if not isinstance(t["description"], str) or not t["description"].strip():
                self.fail(f"options.{name}", "description", "expected a non-empty string")
            out[name] = Option(name, t["enabled"], t["description"])
        return out


def _validate_links(r: _Reader, ps: ParameterSet) -> None:
    """Cross-element checks: unique names, distinct segments, non-degenerate geometry."""
    seen: dict[str, str] = {}
    for kind in ("segments", "landmarks", "ligaments", "muscles", "springs", "dampers"):
        for el in getattr(ps, kind):
            key = el.name
            if key in seen:
                r.fail(f"{kind} {el.name}", "name", f"duplicate name (also in {seen[key]})")
            seen[key] = kind
    for kind in ("facets", "disks"):
        names = [f"{getattr(el, 'kind', '')}.{el.name}" for el in getattr(ps, kind)]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            r.fail(f"{kind} {sorted(dup)[0]}", "name", "duplicate name")
    cg = {s.name: s.cg.value for s in ps.segments}
    for kind in ("ligaments", "muscles", "springs", "dampers"):
        for el in getattr(ps, kind):
            if el.a.segment == el.b.segment:
                r.fail(f"{kind} {el.name}", "b.segment", "both ends on the same segment")
            pa = [cg[el.a.segment][0] + el.a.x, cg[el.a.segment][1] + el.a.z]
            pb = [cg[el.b.segment][0] + el.b.x, cg[el.b.segment][1] + el.b.z]
            if math.dist(pa, pb) < 1e-4:
                r.fail(f"{kind} {el.name}", "a/b", "attachment points coincide (rest length < 0.1 mm)")
    for f in ps.facets:
        if f.upper == f.lower:
            r.fail(f"facets {f.name}", "lower", "upper and lower are the same segment")
        for fld in ("upper_surface", "lower_surface"):
            (x1, z1), (x2, z2) = getattr(f, fld).value
            if math.hypot(x2 - x1, z2 - z1) < 1e-4:
                r.fail(f"facets {f.name}", fld, "surface shorter than 0.1 mm")
    if len(ps.segments) < 2:
        r.fail("segments", "-", "at least a base and one moving segment are needed")


def builtin_sets() -> dict[str, Path]:
    """Built-in parameter sets by name (the files in ``headneck/data``)."""
    return {p.stem: p for p in sorted(DEFAULT_FILE.parent.glob("*.toml"))}


def resolve(name_or_path: str | Path | None) -> Path:
    """The file of a built-in set name (e.g. ``reber1979``) or a path; None = the default set."""
    if name_or_path is None or name_or_path == "":
        return DEFAULT_FILE
    sets = builtin_sets()
    text = str(name_or_path)
    if text in sets:
        return sets[text]
    path = Path(text)
    if not path.suffix and not path.exists() and "/" not in text:
        raise ParameterError(f"{text}: no built-in parameter set or file of that name; "
                             f"built-in sets: {sorted(sets)}")
    return path


def _read_activation(r: _Reader, raw: Any) -> dict:
    """[activation]: the constants of headneck.laws (table "activation") as Values, and
    [activation.drives.NAME] = {base, level} (activation 0-1 before and after the reflex)."""
    if raw is None:
        return {}
    opt = {k for t_, k in OPTIONAL_CONSTANTS if t_ == "activation"}
    t = r.table("activation", "-", raw, (*(k for k in _ACTIVATION if k not in opt), "drives"), opt)
    out: dict = {k: r.read("activation", "activation", k, "value:law", t[k]) for k in _ACTIVATION
                 if k in t}
    drives = t["drives"]
    if not isinstance(drives, dict) or not drives:
        r.fail("activation", "drives", "expected a table of NAME = {base, level}")
    out["drives"] = {}
    for name, d in drives.items():
        d = r.table(f"activation.drives.{name}", "-", d, ("base", "level"), ("feedback",))
        out["drives"][name] = {k: r.read("activation", f"activation.drives.{name}", k,
                                         "value:fraction", d[k]) for k in ("base", "level")}
        if "feedback" in d:     # 1/rad: u += feedback (θ + T θ̇), θ the head-torso flexion
            out["drives"][name]["feedback"] = r.read("activation", f"activation.drives.{name}",
                                                     "feedback", "value:gain", d["feedback"])
    return out


def load_parameters(path: str | Path | None = None,
                    options: dict[str, bool] | None = None) -> ParameterSet:
    """Load and validate a parameter set: a built-in name (``reber1979``, ...), a file path,
    or None for the default. ``options`` switches optional element groups on or off
    (``{"endplate_contact": True}``), overriding the file's ``[options]``."""
    path = resolve(path)
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ParameterError(f"{name}: cannot read parameter file ({e.strerror or e})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{name}: not valid TOML: {e}") from None
    return parse_parameters(raw, name, options)


def parse_parameters(raw: dict, name: str = "<parameters>",
                     options: dict[str, bool] | None = None) -> ParameterSet:
    """Validate a parameter dictionary (as read from TOML) into a :class:`ParameterSet`.
    Elements of a disabled optional group are left out (see :func:`load_parameters`)."""
    r = _Reader(name)
    unknown = set(raw) - _TOP
    if unknown:
        r.fail("top level", "-", f"unknown table(s) {sorted(unknown)}; valid: {sorted(_TOP)}")
    for req in ("meta", "laws", "segments"):
        if req not in raw:
            r.fail("top level", req, "missing")
    laws: dict[str, dict[str, Value]] = {}
    lt = r.table("laws", "-", raw["laws"], (), _LAWS)
    for law, consts in ((k, v) for k, v in _LAWS.items() if k in lt):
        t = r.table(f"laws.{law}", "-", lt[law], consts)
        laws[law] = {c: r.read("laws", f"laws.{law}", c, "value:law", t[c]) for c in consts}
    r.options = r.read_options(raw.get("options", {}))
    activation = _read_activation(r, raw.get("activation"))
    r.drives = set(activation.get("drives", {}))
    for opt, on in (options or {}).items():
        if opt not in r.options:
            r.fail("options", opt, f"no such optional group; declared: {sorted(r.options) or 'none'}")
        if not isinstance(on, bool):
            r.fail("options", opt, f"expected true or false, got {on!r}")
        r.options[opt] = replace(r.options[opt], enabled=on)
    out: dict[str, tuple] = {}
    for kind in _SCHEMA:
        items = raw.get(kind, [])
        if not isinstance(items, list):
            r.fail(kind, "-", "expected an array of tables ([[...]])")
        if kind == "segments":
            r.segments = {it.get("name") for it in items if isinstance(it, dict)}
        els = (r.element(kind, i, it) for i, it in enumerate(items))
        out[kind] = tuple(el for el in els if getattr(el, "option", "") == ""
                          or r.options[el.option].enabled)
    meta = raw["meta"]
    if not isinstance(meta, dict):
        r.fail("meta", "-", "expected a table")
    table2 = raw.get("table2", {})
    if not isinstance(table2, dict):
        r.fail("table2", "-", "expected a table of segment = justification")
    solver = {}
    if "solver" in raw:
        st = r.table("solver", "-", raw["solver"], (), _SOLVER)
        solver = {k: r.read("solver", "solver", k, f"value:{b}", st[k]) for k, b in _SOLVER.items() if k in st}
    for kind in _ELEMENT_LAWS:
        for el in out[kind]:
            table = _LAW_TABLE_OF.get((kind, el.law))
            if table and table not in laws:
                r.fail(f"{kind} {el.name}", "law", f"law {el.law!r} needs the table [laws.{table}]")
            if el.law == "hill" and not activation:
                r.fail(f"{kind} {el.name}", "law", "a Hill muscle needs the table [activation]")
    ps = ParameterSet(path=name, meta=meta, laws=laws, table2=table2, options=r.options,
                      solver=solver, activation=activation, **out)
    _validate_links(r, ps)
    return ps


# ----------------------------------------------------------------------------------------------
_SCALABLE = {("muscles", "area"), ("muscles", "damping"), ("ligaments", "area"),
             ("springs", "stiffness"), ("dampers", "damping")}


def scale(ps: ParameterSet, kind: str, fld: str, factor: float, group: str | None = None,
          structure: str | None = None) -> ParameterSet:
    """Return a copy of ``ps`` with ``fld`` of every ``kind`` element multiplied by ``factor``.

    ``group`` restricts to elements of one group (ligaments, muscles); ``structure`` to one
    structure ("disk", "facet", "pure") for springs and dampers. Scaled values keep their source
    with `` x<factor> (user scaling)`` appended.
    """
    if (kind, fld) not in _SCALABLE:
        raise ParameterError(f"scale: {kind}.{fld} is not scalable; valid: "
                             f"{sorted(f'{k}.{f}' for k, f in _SCALABLE)}")
    if not (isinstance(factor, (int, float)) and math.isfinite(factor) and factor >= 0):
        raise ParameterError(f"scale: {kind}.{fld}: factor must be a finite number >= 0, got {factor!r}")
    bound = {"area": "area", "damping": "damping", "stiffness": "stiffness"}[fld]
    lo, hi = BOUNDS[bound]
    new = []
    hit = 0
    for el in getattr(ps, kind):
        if (group is not None and getattr(el, "group", None) != group) or \
           (structure is not None and getattr(el, "structure", None) != structure):
            new.append(el)
            continue
        v: Value = getattr(el, fld)
        x = v.value * factor
        if not (lo <= x <= hi or (fld == "damping" and x == 0) or factor == 0):
            raise ParameterError(f"scale: {kind} {el.name}: {fld}: {x:g} outside [{lo:g}, {hi:g}]")
        new.append(replace(el, **{fld: Value(x, f"{v.source} x{factor:g} (user scaling)")}))
        hit += 1
    if hit == 0:
        raise ParameterError(f"scale: no {kind} matched group={group!r} structure={structure!r}")
    return replace(ps, **{kind: tuple(new)})


def parse_options(texts: Iterable[str]) -> dict[str, bool]:
    """CLI/FMU form of option switches: ``+NAME`` or ``NAME`` (on), ``-NAME`` (off), comma or
    list separated, e.g. ``"+endplate_contact,-chin_chest_contact"``."""
    out: dict[str, bool] = {}
    for text in texts:
        for item in str(text).split(","):
            item = item.strip()
            if not item:
                continue
            on = not item.startswith("-")
            name = item.lstrip("+-").strip()
            if not name.replace("_", "").isalnum():
                raise ParameterError(f"options: {item!r}: expected +NAME or -NAME")
            out[name] = on
    return out


def parse_scale_option(ps: ParameterSet, text: str) -> ParameterSet:
    """Apply a CLI scaling option ``kind.field[@group]=factor``, e.g. ``muscles.area=1.2``,
    ``ligaments.area@ALL=0.5``, ``springs.stiffness@disk=2``."""
    try:
        lhs, rhs = text.split("=")
        target, _, sel = lhs.partition("@")
        kind, fld = target.split(".")
        factor = float(rhs)
    except ValueError:
        raise ParameterError(f"--scale {text!r}: expected kind.field[@group]=factor, "
                             "e.g. muscles.area=1.2") from None
    if kind in ("springs", "dampers"):
        return scale(ps, kind, fld, factor, structure=sel or None)
    return scale(ps, kind, fld, factor, group=sel or None)


def to_dict(ps: ParameterSet) -> dict:
    """Plain-dict view (for documentation and hashing)."""
    return dataclasses.asdict(ps)
