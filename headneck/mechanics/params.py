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
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable, Mapping, NoReturn

from .. import schema as S
from ..errors import ParameterError
from .laws import METHOD_NAMES, OPTIONAL_CONSTANTS
from .laws import TABLES as LAW_TABLES

DEFAULT_FILE = Path(__file__).resolve().parents[1] / "data" / "reber1979.toml"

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
    "positive": (0.0, 1e9),           # law constants the laws divide by (lower end excluded)
    "plateau": (1.0, 10.0),           # eccentric force plateau, x F_max (Thelen 2003: 1.4-1.8)
    "time_constant": (0.0, 10.0),     # s, activation and filter time constants (lower end excluded)
    "delay": (0.0, 10.0),             # s, reflex delay
    "fibre": (0.0, 1.0),              # optimal fibre length / muscle rest length (lower end excluded)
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
    share: Value | None = None       # a Hill muscle's share of its drive's activation (0-1; default 1)
    fibre: Value | None = None       # a Hill muscle's optimal fibre length / its rest length (0-1]; default 1: no tendon


@dataclass(frozen=True)
class Spring:
    name: str
    structure: str       # "disk" | "facet" | "thorax"
    level: str
    a: Point
    b: Point
    stiffness: Value     # N/m (in compression too, if tension is given)
    option: str = ""     # optional element group ("" = always present; see [options])
    tension: Value | None = None   # N/m, stiffness while stretched (default: stiffness)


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
    solver: dict = field(default_factory=dict)    # {"dt": Value (s), "method": Value (name)}: the set's step and method
    activation: dict = field(default_factory=dict)  # constants (Value) and "drives": {name: {base, level}}

    def enabled(self, option: str) -> bool:
        """True if elements of this optional group are part of the set."""
        return option == "" or self.options[option].enabled

    def segment_index(self, name: str) -> int:
        return [s.name for s in self.segments].index(name)


# ----------------------------------------------------------------------------------------------
# The schema of a parameter file: every table, key, type and bound, in one place
# (headneck.schema checks a parsed file against it; cross-references are checked after).
#: Bounds whose lower end is excluded: quantities the laws divide by or need strictly positive.
OPEN_BELOW = frozenset({"positive", "time_constant", "fibre"})

#: Bound of each law constant ([laws.<table>] and [activation]); "law" unless named here.
CONSTANT_BOUNDS: dict[tuple[str, str], str] = {
    ("hill", "gamma"): "positive", ("hill", "k_pe"): "positive", ("hill", "eps0"): "positive",
    ("hill", "a_f"): "positive", ("hill", "f_len"): "plateau", ("hill", "v_max"): "positive",
    ("hill", "sigma_max"): "positive", ("activation", "tau_act"): "time_constant",
    ("activation", "tau_deact"): "time_constant", ("activation", "onset_filter"): "time_constant",
    ("activation", "delay"): "delay", ("toe_rate", "ref"): "positive",
}

#: Landmarks every set needs: the upper- and lower-neck loads (neck.upper.*, neck.lower.*) and
#: the injury criteria computed from them are reported at these points.
REQUIRED_LANDMARKS: tuple[str, ...] = ("occipital_condyle", "c7_t1")

_LAWS = {t: keys for t, keys in LAW_TABLES.items() if t != "activation"}
_ACTIVATION = LAW_TABLES["activation"]
_ELEMENT_LAWS = {"ligaments": {"rubber": (), "toe_linear": ("stiffness", "toe", "failure")},
                 "muscles": {"kelvin_voigt": (), "hill": ("drive",)}}
_LAW_TABLE_OF = {("ligaments", "rubber"): "ligament", ("muscles", "kelvin_voigt"): "muscle",
                 ("muscles", "hill"): "hill"}
_PEDICLE = {"L1": "length", "d1": "diameter", "L2": "length", "d2": "diameter",
            "alpha": "angle", "E": "modulus"}
_ELEMENT_KINDS = ("segments", "landmarks", "ligaments", "muscles", "springs", "dampers",
                  "facets", "disks")


def _num(bound: str) -> S.Num:
    lo, hi = BOUNDS[bound]
    return S.Num(lo, hi, bound, bound in OPEN_BELOW)


def _value(bound: str) -> S.Table:
    """``{value = <number>, source = "..."}``."""
    return S.Table({"value": _num(bound), "source": _SOURCE},
                   build=lambda d: Value(d["value"], d["source"]))


def _vector(bound: str, pairs: bool = False) -> S.Table:
    """``{value = [x, z], ...}`` or, with pairs, ``{value = [[x1, z1], [x2, z2]], ...}``."""
    xz = S.Vec(2, _num(bound), "[x, z]")
    v = S.Vec(2, xz, "[[x1, z1], [x2, z2]]") if pairs else xz
    return S.Table({"value": v, "source": _SOURCE}, build=lambda d: Value(d["value"], d["source"]))


_SOURCE = S.Str()
_NAME = S.Str()
_POINT = S.Table({"segment": S.Str(), "point": S.Vec(2, _num("coordinate"), "[x, z]"),
                  "source": _SOURCE},
                 build=lambda d: Point(d["segment"], d["point"][0], d["point"][1], d["source"]))
_PEDICLE_SPEC = S.Table({**{k: _num(b) for k, b in _PEDICLE.items()}, "source": _SOURCE},
                        build=lambda d: Pedicle(**d))
_OPTION = {"option": S.Str()}   # an element of an optional group names it
_ENDS = {"a": _POINT, "b": _POINT}


def _element(cls: type, fields: dict, optional: dict | None = None) -> S.Array:
    return S.Array(S.Table(fields, optional or {}, build=lambda d: cls(**d), label="name"))


def _constants(table: str, keys: Iterable[str], extra: dict | None = None) -> S.Table:
    """A table of law constants (``[laws.<table>]``, ``[activation]``): each a value in its
    bound (CONSTANT_BOUNDS, else "law"); those of laws.OPTIONAL_CONSTANTS may be left out."""
    spec = {c: _value(CONSTANT_BOUNDS.get((table, c), "law")) for c in keys}
    optional = {c: v for c, v in spec.items() if (table, c) in OPTIONAL_CONSTANTS}
    required = {c: v for c, v in spec.items() if c not in optional}
    return S.Table({**required, **(extra or {})}, optional, section=True)


#: Every element table: required and optional keys with their types and bounds.
ELEMENT_SCHEMA: dict[str, S.Array] = {
    "segments": _element(Segment, {"name": _NAME, "mass": _value("mass"),
                                   "inertia": _value("inertia"), "cg": _vector("coordinate")}),
    "landmarks": _element(Landmark, {"name": _NAME, "point": _POINT}),
    "ligaments": _element(Ligament, {"name": _NAME, "group": S.Str(), "level": S.Str(), **_ENDS,
                                     "area": _value("area")},
                          {**_OPTION, "law": S.Str(tuple(_ELEMENT_LAWS["ligaments"])),
                           "stiffness": _value("stiffness"), "toe": _value("length"),
                           "failure": _value("length")}),
    "muscles": _element(Muscle, {"name": _NAME, "group": S.Str(), **_ENDS, "area": _value("area"),
                                 "damping": _value("damping")},
                        {**_OPTION, "law": S.Str(tuple(_ELEMENT_LAWS["muscles"])),
                         "drive": S.Str(), "via": S.Array(_POINT, min_items=1, build=tuple),
                         "share": _value("fraction"), "fibre": _value("fibre")}),
    "springs": _element(Spring, {"name": _NAME, "structure": S.Str(("disk", "facet", "thorax")),
                                 "level": S.Str(), **_ENDS, "stiffness": _value("stiffness")},
                        {**_OPTION, "tension": _value("stiffness")}),
    "dampers": _element(Damper, {"name": _NAME, "structure": S.Str(("disk", "facet", "pure")),
                                 "level": S.Str(), **_ENDS, "damping": _value("damping")},
                        _OPTION),
    "facets": _element(Facet, {"name": _NAME,
                               "kind": S.Str(("facet", "endplate", "chin_chest", "posterior_stop")),
                               "upper": S.Str(), "lower": S.Str(),
                               "upper_surface": _vector("coordinate", pairs=True),
                               "lower_surface": _vector("coordinate", pairs=True),
                               "pedicle": _PEDICLE_SPEC}, _OPTION),
    "disks": _element(Disk, {"name": _NAME, "upper": S.Str(), "lower": S.Str(),
                             "center": _vector("coordinate"), "axis_angle": _value("angle")}),
}

#: The whole file.
FILE_SCHEMA = S.Table(
    {"meta": S.Map(S.Str(), what='key = "text"'),
     "laws": S.Table({}, {t: _constants(t, keys) for t, keys in _LAWS.items()}, section=True),
     "segments": ELEMENT_SCHEMA["segments"]},
    {**{k: v for k, v in ELEMENT_SCHEMA.items() if k != "segments"},
     "table2": S.Map(S.Str(), what="segment = justification"),
     "options": S.Map(S.Table({"enabled": S.Bool(), "description": S.Str()}, section=True),
                      what="NAME = {enabled, description}"),
     "solver": S.Table({}, {"dt": _value("step"),
                            "method": S.Table({"value": S.Str(METHOD_NAMES), "source": _SOURCE},
                                              build=lambda d: Value(d["value"], d["source"]))},
                       section=True),
     "activation": _constants("activation", _ACTIVATION, {
         "drives": S.Map(S.Table({"base": _value("fraction"), "level": _value("fraction")},
                                 {"feedback": _value("gain"), "hold": _value("gain")},   # 1/rad
                                 section=True),
                         min_items=1, what="NAME = {base, level[, feedback, hold]}")})},
    section=True)


class _Fail:
    """Raises ParameterError ``file: element: field: what`` (one line)."""

    def __init__(self, path: str):
        self.path = path

    def __call__(self, where: str, fld: str, what: str) -> NoReturn:
        raise ParameterError(f"{self.path}: {where}: {fld}: {what}")


def _segment_refs(el: Any, flds: Iterable[str]) -> Iterable[tuple[str, str]]:
    """(field, segment name) of every segment an element names in flds: a name, a Point or a
    tuple of Points (via points)."""
    for f in flds:
        v = getattr(el, f)
        if isinstance(v, tuple):
            yield from ((f"{f}[{i}].segment", p.segment) for i, p in enumerate(v))
        elif isinstance(v, Point):
            yield f"{f}.segment", v.segment
        else:
            yield f, v


def _check_references(fail: _Fail, doc: dict) -> None:
    """What the schema cannot see: segment, drive and option names each element refers to, and
    the fields its law needs."""
    segments = {s.name for s in doc["segments"]}
    drives = set(doc.get("activation", {}).get("drives", {}))
    options = set(doc.get("options", {}))
    refs = {"ligaments": ("a", "b"), "muscles": ("a", "b", "via"), "springs": ("a", "b"),
            "dampers": ("a", "b"), "landmarks": ("point",), "facets": ("upper", "lower"),
            "disks": ("upper", "lower")}
    for kind, flds in refs.items():
        for i, el in enumerate(doc.get(kind, ())):
            where = f"{kind}[{i}] {el.name}"
            for f, seg in _segment_refs(el, flds):
                if seg not in segments:
                    fail(where, f, f"segment {S.short(seg)} does not exist; segments: "
                                   f"{sorted(segments)}")
            opt = getattr(el, "option", "")
            if opt and opt not in options:
                fail(where, "option", f"{S.short(opt)} is not declared in [options]; declared: "
                                      f"{sorted(options) or 'none'}")
            if kind in _ELEMENT_LAWS:
                need = [f for f in _ELEMENT_LAWS[kind][el.law] if getattr(el, f) in (None, "")]
                if need:
                    fail(where, need[0], f"law {el.law!r} needs {', '.join(need)}")
                if kind == "muscles" and el.share is not None and el.law != "hill":
                    fail(where, "share", f"only a Hill muscle has a share of a drive (law {el.law!r})")
                if kind == "muscles" and el.fibre is not None and el.law != "hill":
                    fail(where, "fibre", f"only a Hill muscle has a fibre length (law {el.law!r})")
                if el.law == "hill" and el.drive not in drives:
                    fail(where, "drive", f"{S.short(el.drive)} is not a drive of [activation.drives]; "
                                         f"drives: {sorted(drives) or 'none'}")


def _check_laws(fail: _Fail, out: dict, laws: dict, activation: dict) -> None:
    """Every law an element in the set uses has its constants."""
    for kind in _ELEMENT_LAWS:
        for el in out[kind]:
            table = _LAW_TABLE_OF.get((kind, el.law))
            if table and table not in laws:
                fail(f"{kind} {el.name}", "law", f"law {el.law!r} needs the table [laws.{table}]")
            if el.law == "hill" and not activation:
                fail(f"{kind} {el.name}", "law", "a Hill muscle needs the table [activation]")


def _check_landmarks(fail: _Fail, ps: "ParameterSet") -> None:
    """The landmarks of the neck load outputs are there (else the run would end without them)."""
    missing = [n for n in REQUIRED_LANDMARKS if n not in {lm.name for lm in ps.landmarks}]
    if missing:
        fail("landmarks", "-", f"missing [[landmarks]] {', '.join(missing)}: the upper- and "
                               "lower-neck loads (neck.upper.*, neck.lower.*) and the neck criteria "
                               "are reported at them")


def _validate_links(fail: _Fail, ps: ParameterSet) -> None:
    """Cross-element checks: unique names, distinct segments, non-degenerate geometry."""
    seen: dict[str, str] = {}
    for kind in ("segments", "landmarks", "ligaments", "muscles", "springs", "dampers"):
        for el in getattr(ps, kind):
            key = el.name
            if key in seen:
                fail(f"{kind} {el.name}", "name", f"duplicate name (also in {seen[key]})")
            seen[key] = kind
    for kind in ("facets", "disks"):
        names = [f"{getattr(el, 'kind', '')}.{el.name}" for el in getattr(ps, kind)]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            fail(f"{kind} {sorted(dup)[0]}", "name", "duplicate name")
    cg = {s.name: s.cg.value for s in ps.segments}
    for kind in ("ligaments", "muscles", "springs", "dampers"):
        for el in getattr(ps, kind):
            if el.a.segment == el.b.segment:
                fail(f"{kind} {el.name}", "b.segment", "both ends on the same segment")
            path = [el.a, *getattr(el, "via", ()), el.b]    # a, via points, b
            xz = [(cg[p.segment][0] + p.x, cg[p.segment][1] + p.z) for p in path]
            if sum(math.dist(p, q) for p, q in zip(xz, xz[1:])) < 1e-4:
                fail(f"{kind} {el.name}", "a/b" if len(path) == 2 else "a/via/b",
                     "attachment points coincide (rest length < 0.1 mm)")
    for f in ps.facets:
        if f.upper == f.lower:
            fail(f"facets {f.name}", "lower", "upper and lower are the same segment")
        for fld in ("upper_surface", "lower_surface"):
            (x1, z1), (x2, z2) = getattr(f, fld).value
            if math.hypot(x2 - x1, z2 - z1) < 1e-4:
                fail(f"facets {f.name}", fld, "surface shorter than 0.1 mm")
    if len(ps.segments) < 2:
        fail("segments", "-", "at least a base and one moving segment are needed")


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
    if "\x00" in text:
        raise ParameterError(f"{S.clip(text)}: a file name cannot contain a NUL character")
    path = Path(text)
    try:
        exists = path.exists()
    except (OSError, ValueError) as e:
        raise ParameterError(f"{S.clip(text)}: cannot read parameter file "
                             f"({getattr(e, 'strerror', None) or e})") from None
    if not path.suffix and not exists and "/" not in text:
        raise ParameterError(f"{text}: no built-in parameter set or file of that name; "
                             f"built-in sets: {sorted(sets)}")
    return path


def load_parameters(path: str | Path | None = None,
                    options: dict[str, bool] | None = None) -> ParameterSet:
    """Load and validate a parameter set: a built-in name (``reber1979``, ...), a file path,
    or None for the default. ``options`` switches optional element groups on or off
    (``{"endplate_contact": True}``), overriding the file's ``[options]``. Every problem of the
    file (size, encoding, TOML syntax, nesting, keys, types, bounds, references) is one
    ParameterError line naming the file (see :mod:`headneck.schema`)."""
    path = resolve(path)
    name = str(path)
    text = S.read_text(path, ParameterError, "parameter file")
    return parse_parameters(S.parse_toml(text, name, ParameterError), name, options)


def parse_parameters(raw: dict, name: str = "<parameters>",
                     options: dict[str, bool] | None = None) -> ParameterSet:
    """Validate a parameter dictionary (as read from TOML) into a :class:`ParameterSet`:
    the schema (:data:`FILE_SCHEMA`: keys, types, bounds), then the references between
    elements, the laws they need, the neck landmarks and the geometry. Elements of a disabled
    optional group are left out (see :func:`load_parameters`)."""
    fail = _Fail(name)
    doc = S.validate(FILE_SCHEMA, raw, name, ParameterError)
    _check_references(fail, doc)
    opts = {k: Option(k, o["enabled"], o["description"]) for k, o in doc.get("options", {}).items()}
    for opt, on in (options or {}).items():
        if opt not in opts:
            fail("options", S.short(opt), f"no such optional group; declared: {sorted(opts) or 'none'}")
        if not isinstance(on, bool):
            fail("options", opt, f"expected true or false, got {S.short(on)}")
        opts[opt] = replace(opts[opt], enabled=on)
    out = {kind: tuple(el for el in doc.get(kind, ()) if getattr(el, "option", "") == ""
                       or opts[el.option].enabled) for kind in _ELEMENT_KINDS}
    activation = doc.get("activation", {})
    _check_laws(fail, out, doc["laws"], activation)
    ps = ParameterSet(path=name, meta=doc["meta"], laws=doc["laws"], table2=doc.get("table2", {}),
                      options=opts, solver=doc.get("solver", {}), activation=activation, **out)
    _validate_links(fail, ps)
    _check_landmarks(fail, ps)
    return ps


# ----------------------------------------------------------------------------------------------
# Scaling: the one table of what may be scaled. ``--scale kind.field[@group]=factor`` (CLI),
# the FMU's ``scale.*`` parameters and crashsim's ``[headneck] scale.*`` keys all go through it.
#: Fields a user may scale -> the bound (BOUNDS) every scaled value must stay inside.
SCALABLE: dict[tuple[str, str], str] = {
    ("muscles", "area"): "area", ("muscles", "damping"): "damping",
    ("ligaments", "area"): "area", ("springs", "stiffness"): "stiffness",
    ("dampers", "damping"): "damping",
}


@dataclass(frozen=True)
class ScaleFactor:
    """A named scale factor (FMU parameter, crashsim ``[headneck]`` key): it multiplies the
    (kind, field) of every target, restricted to one structure (springs, dampers) where given."""
    name: str
    description: str
    targets: tuple[tuple[str, str, str | None], ...]


#: The named scale factors, in the FMU's order (1 = the parameter file's values).
SCALE_FACTORS: tuple[ScaleFactor, ...] = (
    ScaleFactor("scale.muscle_area", "Factor on every muscle cross-sectional area (1 = parameter "
                "file)", (("muscles", "area", None),)),
    ScaleFactor("scale.ligament_area", "Factor on every ligament cross-sectional area (1 = "
                "parameter file)", (("ligaments", "area", None),)),
    ScaleFactor("scale.disk_stiffness", "Factor on the stiffness of every intervertebral-disk "
                "spring (1 = parameter file)", (("springs", "stiffness", "disk"),)),
    ScaleFactor("scale.damping", "Factor on every damping coefficient: dampers and muscle damping "
                "(1 = parameter file)", (("dampers", "damping", None), ("muscles", "damping", None))),
)


def check_factor(what: str, factor: Any) -> float:
    """A scale factor as a float: a finite number > 0 (0 would make stresses tension / 0)."""
    if isinstance(factor, bool) or not isinstance(factor, (int, float)):
        raise ParameterError(f"{what}: scale factor must be a number, got {S.short(factor)}")
    try:
        f = float(factor)
    except OverflowError:
        f = math.inf
    if not (math.isfinite(f) and f > 0.0):
        raise ParameterError(f"{what}: scale factor must be a finite number > 0, got {S.short(factor)}")
    return f


def scale(ps: ParameterSet, kind: str, fld: str, factor: float, group: str | None = None,
          structure: str | None = None) -> ParameterSet:
    """Return a copy of ``ps`` with ``fld`` of every ``kind`` element multiplied by ``factor``
    (finite, > 0; every scaled value must stay inside the field's physical bounds).

    ``group`` restricts to elements of one group (ligaments, muscles); ``structure`` to one
    structure ("disk", "facet", "pure") for springs and dampers. Scaled values keep their source
    with `` x<factor> (user scaling)`` appended.
    """
    if (kind, fld) not in SCALABLE:
        raise ParameterError(f"scale: {S.short(kind)}.{S.short(fld)} is not scalable; valid: "
                             f"{sorted(f'{k}.{f}' for k, f in SCALABLE)}")
    factor = check_factor(f"scale: {kind}.{fld}", factor)
    bound = SCALABLE[(kind, fld)]
    lo, hi = BOUNDS[bound]
    new = []
    hit = 0
    for el in getattr(ps, kind):
        if (group is not None and getattr(el, "group", None) != group) or \
           (structure is not None and getattr(el, "structure", None) != structure):
            new.append(el)
            continue
        # a spring's stiffness scales with its stretched stiffness (a bimodular spring keeps its ratio)
        fields = (fld, "tension") if kind == "springs" and fld == "stiffness" else (fld,)
        changes = {}
        for f in fields:
            v: Value | None = getattr(el, f)
            if v is None:
                continue
            x = v.value * factor
            if not (math.isfinite(x) and (lo < x if bound in OPEN_BELOW else lo <= x) and x <= hi):
                raise ParameterError(f"scale: {kind} {el.name}: {f}: {v.value:g} x {factor:g} = {x:g} "
                                     f"outside the physical bounds [{lo:g}, {hi:g}] ({bound})")
            changes[f] = Value(x, f"{v.source} x{factor:g} (user scaling)")
        new.append(replace(el, **changes))
        hit += 1
    if hit == 0:
        raise ParameterError(f"scale: no {kind} matched group={S.short(group)} "
                             f"structure={S.short(structure)}")
    return replace(ps, **{kind: tuple(new)})


def apply_scale_factors(ps: ParameterSet, factors: Mapping[str, Any]) -> ParameterSet:
    """Apply named factors of :data:`SCALE_FACTORS` (``{"scale.muscle_area": 1.2, ...}``).
    Every factor is checked (finite, > 0); 1 changes nothing; a target the set does not have
    (e.g. no disk springs) is skipped. Errors name the factor."""
    known = {f.name: f for f in SCALE_FACTORS}
    for name, value in factors.items():
        if name not in known:
            raise ParameterError(f"{S.short(name)}: no such scale factor; valid: {sorted(known)}")
        factor = check_factor(name, value)
        if factor == 1.0:
            continue
        for kind, fld, structure in known[name].targets:
            if not any(structure in (None, getattr(el, "structure", None)) for el in getattr(ps, kind)):
                continue
            try:
                ps = scale(ps, kind, fld, factor, structure=structure)
            except ParameterError as e:
                raise ParameterError(f"{name}={factor!r}: {e}") from None
    return ps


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
    except (ValueError, OverflowError):
        raise ParameterError(f"--scale {text!r}: expected kind.field[@group]=factor, "
                             "e.g. muscles.area=1.2") from None
    if kind in ("springs", "dampers"):
        return scale(ps, kind, fld, factor, structure=sel or None)
    return scale(ps, kind, fld, factor, group=sel or None)


def to_dict(ps: ParameterSet) -> dict:
    """Plain-dict view (for documentation and hashing)."""
    return dataclasses.asdict(ps)
