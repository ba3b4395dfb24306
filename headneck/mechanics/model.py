"""Compile a :class:`~headneck.mechanics.params.ParameterSet` into the immutable :class:`Model`.

The model is flat numpy arrays per element type (MuJoCo's ``mjModel``): the kernels in
``headneck.mechanics.dynamics`` are pure functions of these arrays and the state vector.

Element laws (``LAW_*``) share one array layout: ends (segment, local point), rest length,
``el_k`` (stiffness of a linear spring, N/m), ``el_area`` (cross-section of a ligament or a muscle,
m²: force = area × stress, and the stress outputs divide by it), ``el_c`` (damping N·s/m) and the
per-law parameter rows ``el_p``; a value an element's law does not use is 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .params import ParameterSet, Point

from .laws import (CONSTANTS, DEFAULT_METHOD, KIND_OF_LAW, LAW_DAMPER, LAW_HILL, LAW_LIGAMENT,  # noqa: F401
                   LAW_MUSCLE, LAW_SPRING, LAW_TOE, LIGAMENT_LAWS, MUSCLE_LAWS, N_ELEMENT_PARAMS, P_SPRING_KT,
                   N_ONSET_STATES, P_HILL_FMAX, P_HILL_LOPT, P_HILL_SHARE, P_TOE_K, P_TOE_X0, P_TOE_XFAIL)

DEFAULT_DT = 1.0e-4   # s, RK4 step of a set that names none ([solver] dt; docs/model.md section 7)


class Arrays(NamedTuple):
    """Everything the kernels read. All SI; local points in segment moving frames."""
    mass: np.ndarray        # (n,) kg
    inertia: np.ndarray     # (n,) kg m^2
    p0: np.ndarray          # (n, 2) initial CG positions, m
    el_seg: np.ndarray      # (ne, 2) int64 segment of end a, end b
    el_r: np.ndarray        # (ne, 4) local points ax, az, bx, bz (m)
    el_law: np.ndarray      # (ne,) int64 LAW_*
    el_k: np.ndarray        # (ne,) N/m: stiffness of a linear spring (LAW_SPRING), else 0
    el_c: np.ndarray        # (ne,) N s/m (damper, muscle)
    el_L0: np.ndarray       # (ne,) rest length, m
    el_p: np.ndarray        # (ne, 4) per-element law parameters (headneck.mechanics.laws.P_*)
    el_drive: np.ndarray    # (ne,) int64 activation drive of a Hill muscle, else -1
    consts: np.ndarray      # law constants, by name: headneck.mechanics.laws.CONSTANTS
    fc_seg: np.ndarray      # (nf, 2) int64 upper, lower segment
    fc_up: np.ndarray       # (nf, 4) upper surface endpoints (upper frame), m
    fc_lo: np.ndarray       # (nf, 4) lower surface endpoints (lower frame), m
    fc_k: np.ndarray        # (nf,) effective pedicle stiffness, N/m (Eq. 12-13)
    fc_side: np.ndarray     # (nf, 2) rest-side signs: upper vs lower line, lower vs upper line
    act_base: np.ndarray    # (nd,) activation of each drive before the reflex (0-1)
    act_level: np.ndarray   # (nd,) activation after the reflex delay (0-1)
    el_via: np.ndarray      # (ne + 1,) int64: element e's via points are rows el_via[e]:el_via[e+1]
    via_seg: np.ndarray     # (nv,) int64 segment of each via point
    via_r: np.ndarray       # (nv, 2) via points in their segments' moving frames, m
    act_gain: np.ndarray    # (nd,) head-angle feedback gain of each drive after the reflex, 1/rad
    el_area: np.ndarray     # (ne,) m^2: cross-section of a ligament or muscle (PCSA), else 0
    act_hold: np.ndarray    # (nd,) postural-hold gain of each drive before the reflex, 1/rad


@dataclass(frozen=True)
class Cut:
    """A section through the model: the loads the parts below exert on the parts above.

    ``el_side[e]`` is +1 if end a of element e is above the cut and end b below, -1 for the
    reverse, 0 if the element does not cross. ``fc_cross[f]`` is 1 if facet f crosses (its upper
    segment above). Loads are reported at ``point`` (segment, local point) in the frame of
    ``frame_seg`` turned by ``axis_angle`` (SAE J211 signs: tension +, flexion moment +).
    """
    name: str
    el_side: np.ndarray
    fc_cross: np.ndarray
    point_seg: int
    point: tuple[float, float]
    frame_seg: int
    axis_angle: float
    seg_above: tuple = ()   # (n,) 1.0 for the segments above the section (the via points' sides)


@dataclass(frozen=True)
class Model:
    """The compiled, immutable model."""
    params: ParameterSet
    arrays: Arrays
    segment_names: tuple[str, ...]
    element_names: tuple[str, ...]
    element_kinds: tuple[str, ...]
    element_groups: tuple[str, ...]
    element_levels: tuple[str, ...]
    contact_names: tuple[str, ...]   # output prefixes, e.g. "facet.C4_C5", "endplate.C4_C5"
    cuts: tuple[Cut, ...]
    landmarks: dict = field(default_factory=dict)   # name -> (segment index, (x, z))
    drive_names: tuple[str, ...] = ()               # activation drives (state order)

    @property
    def dt(self) -> float:
        """The parameter set's step, s ([solver] dt, else DEFAULT_DT)."""
        v = getattr(self.params, "solver", {}).get("dt")
        return float(v.value) if v is not None else DEFAULT_DT

    @property
    def method(self) -> str:
        """The parameter set's integration method ([solver] method, else RK4; a name of
        headneck.mechanics.integrators.METHODS)."""
        v = getattr(self.params, "solver", {}).get("method")
        return str(v.value) if v is not None else DEFAULT_METHOD

    @property
    def n_segments(self) -> int:
        return len(self.segment_names)

    @property
    def n_activation_states(self) -> int:
        """Activation states after the 6n mechanical ones: one per drive, then the onset
        filter (m/s²) and the time since the onset (s); none without drives."""
        nd = len(self.drive_names)
        return nd + N_ONSET_STATES if nd else 0

    @property
    def n_state(self) -> int:
        return 6 * self.n_segments + self.n_activation_states   # = dynamics.state_size(arrays)

    def seg(self, name: str) -> int:
        return self.segment_names.index(name)

    def elements_of(self, kind: str) -> np.ndarray:
        return np.array([i for i, k in enumerate(self.element_kinds) if k == kind], dtype=np.int64)


def pedicle_stiffness(L1: float, d1: float, L2: float, d2: float, alpha: float, E: float) -> float:
    """Effective contact stiffness of the two pedicle bars, N/m (Eqs. 11-13, Castigliano).

    Each bar (length L, round section of diameter d) is a cantilever loaded at its tip by the
    contact force F at angle alpha to its axis: axial part F cos(alpha), bending part F sin(alpha).
    Strain energy U = F² cos²α L / (2EA) + F² sin²α L³ / (6EI) (Eq. 11, per bar), so by
    Castigliano delta = dU/dF = F [cos²α L/(EA) + sin²α L³/(3EI)] (Eq. 12). The two bars are in
    series: K_eff = 1 / (c1 + c2) (Eq. 13).
    """
    def compliance(L: float, d: float) -> float:
        A = math.pi * d * d / 4.0
        I = math.pi * d ** 4 / 64.0
        return math.cos(alpha) ** 2 * L / (E * A) + math.sin(alpha) ** 2 * L ** 3 / (3.0 * E * I)
    return 1.0 / (compliance(L1, d1) + compliance(L2, d2))


def _global(ps: ParameterSet, p: Point) -> np.ndarray:
    cg = next(s.cg.value for s in ps.segments if s.name == p.segment)
    return np.array([cg[0] + p.x, cg[1] + p.z])


def compile_model(ps: ParameterSet) -> Model:
    """Flatten a validated parameter set into kernel arrays (no physics is evaluated here)."""
    names = tuple(s.name for s in ps.segments)
    idx = {n: i for i, n in enumerate(names)}
    mass = np.array([s.mass.value for s in ps.segments], dtype=float)
    inertia = np.array([s.inertia.value for s in ps.segments], dtype=float)
    p0 = np.array([s.cg.value for s in ps.segments], dtype=float)

    drives = tuple(ps.activation.get("drives", {}))
    sigma_max = ps.laws["hill"]["sigma_max"].value if "hill" in ps.laws else 0.0
    rows = []   # (name, kind, group, level, law, a, b, k, area, c, drive, element)
    for el in ps.ligaments:
        rows.append((el.name, "ligament", el.group, el.level, LIGAMENT_LAWS[el.law], el.a, el.b,
                     0.0, el.area.value, 0.0, -1, el))
    for el in ps.muscles:
        rows.append((el.name, "muscle", el.group, "", MUSCLE_LAWS[el.law], el.a, el.b, 0.0,
                     el.area.value, el.damping.value,
                     drives.index(el.drive) if el.law == "hill" else -1, el))
    for el in ps.springs:
        rows.append((el.name, "spring", el.structure, el.level, LAW_SPRING, el.a, el.b,
                     el.stiffness.value, 0.0, 0.0, -1, el))
    for el in ps.dampers:
        rows.append((el.name, "damper", el.structure, el.level, LAW_DAMPER, el.a, el.b, 0.0, 0.0,
                     el.damping.value, -1, el))
    ne = len(rows)
    el_seg = np.zeros((ne, 2), dtype=np.int64)
    el_r = np.zeros((ne, 4))
    el_law = np.zeros(ne, dtype=np.int64)
    el_k = np.zeros(ne)
    el_area = np.zeros(ne)
    el_c = np.zeros(ne)
    el_L0 = np.zeros(ne)
    el_p = np.zeros((ne, N_ELEMENT_PARAMS))
    el_drive = np.full(ne, -1, dtype=np.int64)
    el_via = np.zeros(ne + 1, dtype=np.int64)
    via: list[Point] = []
    for e, (_, _, _, _, law, a, b, k, area, c, d, el) in enumerate(rows):
        el_seg[e] = idx[a.segment], idx[b.segment]
        el_r[e] = a.x, a.z, b.x, b.z
        el_law[e], el_k[e], el_area[e], el_c[e], el_drive[e] = law, k, area, c, d
        path = [a, *getattr(el, "via", ()), b]      # a curved muscle's path runs through its via points
        el_L0[e] = float(sum(np.linalg.norm(_global(ps, q) - _global(ps, p))
                             for p, q in zip(path, path[1:])))      # unloaded initial state
        el_via[e + 1] = el_via[e] + len(path) - 2
        via += path[1:-1]
        if law == LAW_HILL:        # F_max = σ_max PCSA; the fibre at its optimal length at rest
            fibre = el.fibre.value if el.fibre is not None else 1.0   # its share of the rest length
            el_p[e, P_HILL_FMAX], el_p[e, P_HILL_LOPT] = sigma_max * area, fibre * el_L0[e]
            el_p[e, P_HILL_SHARE] = el.share.value if el.share is not None else 1.0
        elif law == LAW_SPRING:    # bimodular: k in compression, k_t stretched (default k)
            el_p[e, P_SPRING_KT] = el.tension.value if el.tension is not None else k
        elif law == LAW_TOE:
            el_p[e, P_TOE_K], el_p[e, P_TOE_X0] = el.stiffness.value, el.toe.value
            el_p[e, P_TOE_XFAIL] = el.failure.value

    tables = {**ps.laws, "activation": ps.activation}
    consts = np.array([tables[t][k].value if t in tables and k in tables[t] else 0.0
                       for t, k in CONSTANTS])
    act = ps.activation.get("drives", {})
    act_base = np.array([act[d]["base"].value for d in drives], dtype=float)
    act_level = np.array([act[d]["level"].value for d in drives], dtype=float)
    act_gain, act_hold = (np.array([act[d][g].value if g in act[d] else 0.0 for d in drives],
                                   dtype=float) for g in ("feedback", "hold"))

    nf = len(ps.facets)
    fc_seg = np.zeros((nf, 2), dtype=np.int64)
    fc_up = np.zeros((nf, 4))
    fc_lo = np.zeros((nf, 4))
    fc_k = np.zeros(nf)
    fc_side = np.zeros((nf, 2))
    for f, fa in enumerate(ps.facets):
        iu, il = idx[fa.upper], idx[fa.lower]
        fc_seg[f] = iu, il
        fc_up[f] = np.ravel(fa.upper_surface.value)
        fc_lo[f] = np.ravel(fa.lower_surface.value)
        pd = fa.pedicle
        fc_k[f] = pedicle_stiffness(pd.L1, pd.d1, pd.L2, pd.d2, pd.alpha, pd.E)
        U = p0[iu] + fc_up[f].reshape(2, 2)
        L = p0[il] + fc_lo[f].reshape(2, 2)
        fc_side[f, 0] = _side(L[0], L[1], U.mean(axis=0))   # upper surface lies on this side of lower line
        fc_side[f, 1] = _side(U[0], U[1], L.mean(axis=0))
        if _segments_intersect(U, L):
            from ..errors import ParameterError
            raise ParameterError(f"{ps.path}: facets {fa.kind}.{fa.name}: upper_surface/lower_surface: "
                                 "surfaces intersect in the initial posture (it must be unloaded)")

    arrays = Arrays(mass, inertia, p0, el_seg, el_r, el_law, el_k, el_c, el_L0, el_p, el_drive,
                    consts, fc_seg, fc_up, fc_lo, fc_k, fc_side, act_base, act_level, el_via,
                    np.array([idx[p.segment] for p in via], dtype=np.int64),
                    np.array([(p.x, p.z) for p in via], dtype=float).reshape(len(via), 2),
                    act_gain, el_area, act_hold)
    landmarks = {lm.name: (idx[lm.point.segment], (lm.point.x, lm.point.z)) for lm in ps.landmarks}
    model = Model(ps, arrays, names, tuple(r[0] for r in rows), tuple(r[1] for r in rows),
                  tuple(r[2] for r in rows), tuple(r[3] for r in rows),
                  tuple(f"{f.kind}.{f.name}" for f in ps.facets), (), landmarks, drives)
    object.__setattr__(model, "cuts", tuple(_cuts(model, ps)))
    return model


def _side(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    """+1 if p lies left of the directed line a->b (z-x plane cross product), else -1."""
    d, r = b - a, p - a
    return 1.0 if d[0] * r[1] - d[1] * r[0] > 0 else -1.0


def _segments_intersect(U: np.ndarray, L: np.ndarray) -> bool:
    d1, d2, w = U[1] - U[0], L[1] - L[0], L[0] - U[0]
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) < 1e-18:
        return False
    s = (w[0] * d2[1] - w[1] * d2[0]) / den
    t = (w[0] * d1[1] - w[1] * d1[0]) / den
    return 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0


def _cut(model: Model, name: str, above: set[int], point_seg: int, point, frame_seg: int,
         axis_angle: float, only: np.ndarray | None = None, only_contact: str = "") -> Cut:
    A = model.arrays
    side = np.zeros(len(A.el_law))
    for e, (a, b) in enumerate(A.el_seg):
        if only is not None and not only[e]:
            continue
        if a in above and b not in above:
            side[e] = 1.0
        elif b in above and a not in above:
            side[e] = -1.0
    # the chin-chest contact loads the head from the chest directly: never part of a neck section
    fc = np.array([1.0 if (u in above and l not in above and not c.startswith("chin_chest")) else 0.0
                   for (u, l), c in zip(A.fc_seg, model.contact_names)])
    if only is not None:
        fc *= np.array([c == only_contact for c in model.contact_names], dtype=float)
    return Cut(name, side, fc, point_seg, tuple(point), frame_seg, axis_angle,
               tuple(1.0 if i in above else 0.0 for i in range(model.n_segments)))


def _cuts(model: Model, ps: ParameterSet) -> list[Cut]:
    """Upper neck (head | rest, at the occipital condyles), lower neck (C7 and above | T1 and
    below, at the C7-T1 disc centre, T1 frame) and one cut per disk (its springs and dampers
    and its endplate contact)."""
    n = model.n_segments
    cuts = []
    lm = model.landmarks
    head = n - 1
    if "occipital_condyle" in lm:
        s, p = lm["occipital_condyle"]
        cuts.append(_cut(model, "neck.upper", {head}, s, p, head, 0.0))
    if "c7_t1" in lm and "T1" in model.segment_names:
        s, p = lm["c7_t1"]
        t1 = model.seg("T1")
        ang = next((d.axis_angle.value for d in ps.disks if d.name == "C7_T1"), 0.0)
        cuts.append(_cut(model, "neck.lower", set(range(t1 + 1, n)), s, p, t1, ang))
    for d in ps.disks:
        up, lo = model.seg(d.upper), model.seg(d.lower)
        only = np.array([k in ("spring", "damper") and g == "disk" and lv == d.name
                         for k, g, lv in zip(model.element_kinds, model.element_groups,
                                             model.element_levels)])
        cuts.append(_cut(model, f"disk.{d.name}", {up}, lo, tuple(d.center.value), lo,
                         d.axis_angle.value, only, f"endplate.{d.name}"))
    return cuts
