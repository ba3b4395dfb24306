"""Variants of a parameter set tried against the NBDL targets (docs/validation_notes.md, the
sessions 9-11 rows): each is a function ParameterSet -> ParameterSet with keyword arguments in SI
units; ``python tools/variants.py NAME[:key=value,...] ...`` applies them in order and counts the
32 targets of headneck.validation.volunteers on the four subjects (two processes, about 70 s).

    python tools/variants.py strut:length=0.004,levels=C4_C5
    python tools/variants.py strut:length=0.1 drives:extensors=0.7
    python tools/variants.py facet_length:length=0.002,levels=C1_C2
    python tools/variants.py hill:f_len=1.4
    python tools/variants.py paom_myklebust --balance head-C1
    python tools/variants.py stop_modulus:factor=10,levels=,kind=endplate
    python tools/variants.py drives:tau_act=0.02 --scenario cfc=20
    python tools/variants.py muscle_damping:factor=2.78
    python tools/variants.py segment:name=head,inertia=0.0178
    python tools/variants.py strut:length=0.1 muscle_scale:factor=0.6,drive=extensors,on=head
    python tools/variants.py redrive:prefix=sternocleidomastoid,drive=scm,level=0.4 drives:flexors=1.0

Nothing here is shipped: a variant that meets more targets goes into tools/make_active.py.
"""
from __future__ import annotations

import argparse
import dataclasses as dc
import sys
from multiprocessing import Pool

import numpy as np

from headneck import compile_model, load_parameters
from headneck.mechanics.params import ParameterSet, Value
from headneck.errors import ScenarioError
from headneck.nbdl import list_subjects
from headneck.scenarios import NBDL_PREFIX, get_scenario
from headneck.validation import volunteers as vol

PROBE = "tools/variants.py (a probe, not shipped)"


def _cgs(ps: ParameterSet) -> dict[str, np.ndarray]:
    """{segment: its centre of mass (m, global, reference posture)}: the origin of its points."""
    return {s.name: np.asarray(s.cg.value, float) for s in ps.segments}


def _levels(levels: str) -> set[str] | None:
    return set(levels.split("+")) if levels else None


def _disc_springs(ps: ParameterSet, change, springs: str = "K1+K2+K3", levels: str = "") -> ParameterSet:
    """The set with ``change(spring)`` applied to the disc springs ``springs`` ("K1+K2+K3": the
    axial ones; K4, K5 the diagonals) at ``levels`` ("C4_C5+C5_C6"; "" every level)."""
    want, which = _levels(levels), set(springs.split("+"))
    return dc.replace(ps, springs=tuple(
        change(sp) if sp.structure == "disk" and sp.name.rsplit(".", 1)[-1] in which
        and (want is None or sp.level in want) else sp for sp in ps.springs))


def strut(ps: ParameterSet, length: float = 0.004, levels: str = "") -> ParameterSet:
    """The disc's axial springs K1-K3 with both ends moved ``length`` (m) into the vertebral
    bodies along the spring's line: same k, rest length from the new geometry, so the axial and
    bending stiffness stay and the geometric shear stiffness -P/L of a compressed pinned strut
    (the column's shear instability) is divided by the length ratio. levels: "C4_C5+C5_C6"."""
    cg = _cgs(ps)

    def longer(sp):
        pa = cg[sp.a.segment] + (sp.a.x, sp.a.z)
        pb = cg[sp.b.segment] + (sp.b.x, sp.b.z)
        u = (pb - pa) / np.linalg.norm(pb - pa)
        return dc.replace(sp, a=dc.replace(sp.a, x=sp.a.x - length * u[0], z=sp.a.z - length * u[1]),
                          b=dc.replace(sp.b, x=sp.b.x + length * u[0], z=sp.b.z + length * u[1]))
    return _disc_springs(ps, longer, levels=levels)


def facet_length(ps: ParameterSet, length: float = 0.002, levels: str = "C0_C1") -> ParameterSet:
    """The articular facet surfaces of ``levels`` shortened to ``length`` (m) about their
    midpoints: a compressed flat contact holds at most F x half its length of moment."""
    def short(v: Value) -> Value:
        p = np.asarray(v.value, float)
        m, u = p.mean(0), (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
        return dc.replace(v, value=[list(m - u * length / 2), list(m + u * length / 2)])
    want = _levels(levels)
    return dc.replace(ps, facets=tuple(
        dc.replace(f, upper_surface=short(f.upper_surface), lower_surface=short(f.lower_surface))
        if f.kind == "facet" and f.name in want else f for f in ps.facets))


def stop_modulus(ps: ParameterSet, factor: float = 0.01, levels: str = "C0_C1",
                 kind: str = "posterior_stop") -> ParameterSet:
    """The contacts of ``kind`` (posterior_stop, endplate, facet) at ``levels`` with the
    Young's modulus of their bars (Fig. 6 pedicle law) times ``factor``: a softer stop, as if
    soft tissue lay between the bones. levels: "C0_C1+C1_C2" or "" for every level."""
    want = _levels(levels)
    return dc.replace(ps, facets=tuple(
        dc.replace(f, pedicle=dc.replace(f.pedicle, E=f.pedicle.E * factor))
        if f.kind == kind and (want is None or f.name in want) else f for f in ps.facets))


def muscle_damping(ps: ParameterSet, factor: float = 1.0) -> ParameterSet:
    """Every muscle's parallel damping C = eta A / L0 times ``factor``. With F_max = sigma_max A
    and the Hill law's v_max (L_opt/s), eta = beta sigma_max / v_max for a normalized fibre
    damping beta: the published 0.01 (OpenSim DeGrooteFregly2016Muscle default) to 0.1 (sympy's
    MusculotendonDeGroote2016 default; OpenSim's Rajagopal free-fall benchmark) is eta 0.83-8.3 kPa s at 0.5 MPa and
    v_max 6, i.e. factor 0.28-2.78 on the set's 3 kPa s."""
    return dc.replace(ps, muscles=tuple(dc.replace(m, damping=dc.replace(m.damping, value=m.damping.value * factor))
                                        for m in ps.muscles))


def segment(ps: ParameterSet, name: str = "head", mass: float | None = None,
            inertia: float | None = None) -> ParameterSet:
    """One segment's mass (kg) and/or sagittal inertia about its CG (kg m^2) replaced."""
    def new(sg):
        if sg.name != name:
            return sg
        return dc.replace(sg, mass=sg.mass if mass is None else Value(mass, PROBE),
                          inertia=sg.inertia if inertia is None else Value(inertia, PROBE))
    if name not in {sg.name for sg in ps.segments}:
        raise ValueError(f"segment: no segment {name!r}")
    return dc.replace(ps, segments=tuple(new(sg) for sg in ps.segments))


def hill(ps: ParameterSet, **constants: float) -> ParameterSet:
    """Constants of the Hill law ([laws.hill]: f_len, v_max, sigma_max, ...)."""
    laws = {k: dict(v) for k, v in ps.laws.items()}
    for key, value in constants.items():
        if key not in laws["hill"]:
            raise ValueError(f"hill: no constant {key!r} in [laws.hill] (has {', '.join(laws['hill'])})")
        laws["hill"][key] = Value(value, PROBE)
    return dc.replace(ps, laws=laws)


def drives(ps: ParameterSet, delay: float | None = None, onset_accel: float | None = None,
           tau_act: float | None = None, **levels: float) -> ParameterSet:
    """Drive levels after the reflex (flexors=, extensors=), the reflex delay (s), the
    torso acceleration that marks the onset (m/s^2) and the activation time constant (s)."""
    act = dict(_drive_values(ps, "level", levels).activation)
    if tau_act is not None:
        act["tau_act"] = Value(tau_act, PROBE)
    if delay is not None:
        act["delay"] = Value(delay, PROBE)
    if onset_accel is not None:
        act["onset_accel"] = Value(onset_accel, PROBE)
    return dc.replace(ps, activation=act)


def paom_myklebust(ps: ParameterSet, failure_force: float = 83.0, failure: float = 0.018,
                   toe_ratio: float = 0.2) -> ParameterSet:
    """The posterior atlanto-occipital membrane on a curve of its own length scale: failure at
    about 83 N and 18 mm (Myklebust et al. 1988 [U]), toe ``toe_ratio`` x failure (the ALL's)."""
    toe = toe_ratio * failure
    k = failure_force / (failure - toe)      # F = k (x - x0) at failure (toe-linear law)
    return dc.replace(ps, ligaments=tuple(
        dc.replace(g, stiffness=Value(k, PROBE), toe=Value(toe, PROBE), failure=Value(failure, PROBE))
        if g.name == "PAOM.C0_C1" else g for g in ps.ligaments))


def disc_tension(ps: ParameterSet, factor: float = 0.25, levels: str = "") -> ParameterSet:
    """The disc's axial springs (K1-K3) at ``levels`` ("" every level) bimodular: their
    stiffness while stretched ``factor`` times the compressive one (Spring.tension)."""
    return _disc_springs(ps, lambda sp: dc.replace(sp, tension=Value(sp.stiffness.value * factor, PROBE)),
                         levels=levels)


def disc_stiffness(ps: ParameterSet, factor: float = 1.0, springs: str = "K1+K2+K3",
                   levels: str = "") -> ParameterSet:
    """The stiffness of the disc springs ``springs`` ("K1+K2+K3": the axial ones; K4, K5 the
    diagonals) at ``levels`` ("" every level) times ``factor``."""
    return _disc_springs(ps, lambda sp: dc.replace(sp, stiffness=Value(sp.stiffness.value * factor, PROBE)),
                         springs, levels)


def _drive_values(ps: ParameterSet, key: str, values: dict[str, float]) -> ParameterSet:
    """The drives' ``key`` (base, level, feedback, hold) set per drive name."""
    act = dict(ps.activation)
    dr = {k: dict(v) for k, v in act["drives"].items()}
    for name, value in values.items():
        dr[name][key] = Value(value, PROBE)
    act["drives"] = dr
    return dc.replace(ps, activation=act)


def drive_base(ps: ParameterSet, **bases: float) -> ParameterSet:
    """The base tone (before the reflex) of the named drives (flexors=, extensors=)."""
    return _drive_values(ps, "base", bases)


def drive_feedback(ps: ParameterSet, rate: float | None = None, **gains: float) -> ParameterSet:
    """The head-angle feedback gain (1/rad, after the reflex) of the named drives, and its rate
    time T (s) of u = level + g (theta + T theta_dot)."""
    ps = _drive_values(ps, "feedback", gains)
    if rate is not None:
        ps = dc.replace(ps, activation={**ps.activation, "feedback_rate": Value(rate, PROBE)})
    return ps


def drive_hold(ps: ParameterSet, **gains: float) -> ParameterSet:
    """The postural-hold gain (1/rad, before the reflex) of the named drives."""
    return _drive_values(ps, "hold", gains)


def redrive(ps: ParameterSet, prefix: str = "hyoid.", drive: str = "hyoid", like: str = "flexors",
            **values: float) -> ParameterSet:
    """The Hill muscles whose names start with ``prefix`` ("a+b": either) moved to a drive of
    their own, ``drive``, a copy of drive ``like`` with ``values`` (base=, level=, hold=, ...)
    set: level-specific or group-specific activation (one more activation state)."""
    pre = tuple(prefix.split("+"))
    act = ps.activation
    ps = dc.replace(ps, activation={**act, "drives": {**act["drives"], drive: dict(act["drives"][like])}})
    for key, value in values.items():
        ps = _drive_values(ps, key, {drive: value})
    return dc.replace(ps, muscles=tuple(
        dc.replace(mu, drive=drive) if mu.law == "hill" and mu.name.startswith(pre) else mu
        for mu in ps.muscles))


def ligament_length(ps: ParameterSet, factor: float = 1.0,
                    names: str = "AAOM.C0_C1+PAOM.C0_C1+TM.C0_C2+ALAR.C0_C2+APL.C0_C2") -> ParameterSet:
    """The toe-and-linear curves of the ligaments ``names`` ("A+B"; "" every one) stretched
    along the elongation axis: toe and failure elongation times ``factor``, linear stiffness
    divided by it, so the failure force stays and the curve is ``factor`` times longer."""
    want = _levels(names)
    return dc.replace(ps, ligaments=tuple(
        dc.replace(g, stiffness=Value(g.stiffness.value / factor, PROBE),
                   toe=Value(g.toe.value * factor, PROBE), failure=Value(g.failure.value * factor, PROBE))
        if (want is None or g.name in want) and g.law == "toe_linear" else g for g in ps.ligaments))


def muscle_scale(ps: ParameterSet, factor: float = 1.0, drive: str = "extensors",
                 on: str = "head", prefix: str = "", off: str = "") -> ParameterSet:
    """The cross-section (so F_max = sigma_max A) of every Hill muscle of ``drive`` with an end
    on segment ``on`` (on "": any) and none on segment ``off`` ("": no such condition) whose
    name starts with ``prefix`` times ``factor``; its parallel damping C = eta A / L0 with it."""
    out = []
    for mu in ps.muscles:
        if (mu.drive == drive and (not on or on in (mu.a.segment, mu.b.segment))
                and not (off and off in (mu.a.segment, mu.b.segment))
                and mu.name.startswith(prefix)):
            mu = dc.replace(mu, area=Value(mu.area.value * factor, PROBE),
                            damping=Value(mu.damping.value * factor, PROBE))
        out.append(mu)
    return dc.replace(ps, muscles=tuple(out))


def dashpots(ps: ParameterSet, factor: float = 1.0, levels: str = "C0_C1+C1_C2",
             structure: str = "") -> ParameterSet:
    """The disk and facet dashpots (N s/m) at ``levels`` ("" every level) of ``structure``
    ("disk", "facet"; "" both) times ``factor``."""
    want = _levels(levels)
    return dc.replace(ps, dampers=tuple(
        dc.replace(d, damping=Value(d.damping.value * factor, PROBE))
        if (want is None or d.level in want) and (not structure or d.structure == structure) else d
        for d in ps.dampers))


#: Optimal fibre length / (optimal fibre length + tendon slack length) per muscle of the OpenSim
#: neck of Vasavada, Li & Delp 1998 as updated by Mortensen et al. (Mortensen2014_rigidTorso.osim,
#: mjhmilla/kinematicPassengerModel: optimal_fiber_length, tendon_slack_length), by name prefix
#: of this set's muscles (first match); muscles it does not have (interspinalis, multifidus,
#: rectus capitis anterior and lateralis) keep 1.
FIBRE = (("hyoid.digastric_anterior", 0.74), ("hyoid.geniohyoid", 0.86),
         ("hyoid.mylohyoid_posterior", 0.67), ("hyoid.mylohyoid_anterior", 0.88),
         ("hyoid.stylohyoid", 0.28), ("hyoid.digastric_posterior", 0.38),
         ("hyoid.sternohyoid", 0.70), ("hyoid.sternothyroid", 0.70), ("hyoid.omohyoid", 0.70),
         ("iliocostalis_cervicis", 0.76), ("levator_scapulae", 0.84),
         ("longissimus_capitis", 0.75), ("longissimus_cervicis", 0.76),
         ("longus_capitis", 0.48), ("longus_colli", 0.50),
         ("obliquus_capitis_superior", 0.55), ("obliquus_capitis_inferior", 0.71),
         ("rectus_capitis_posterior_major", 0.62), ("rectus_capitis_posterior_minor", 0.53),
         ("scalenus_anterior", 0.44), ("scalenus_medius", 0.45), ("scalenus_posterior", 0.46),
         ("semispinalis_capitis.C", 0.59), ("semispinalis_capitis.T", 0.50),
         ("semispinalis_cervicis", 0.71),
         ("splenius_capitis.C", 0.79), ("splenius_capitis.T", 0.54), ("splenius_cervicis", 0.47),
         ("sternocleidomastoid.sternal", 0.66), ("sternocleidomastoid.clavicular", 0.75),
         ("sternocleidomastoid.cleido_occipital", 0.61),
         ("trapezius.occipital", 0.41), ("trapezius.", 0.55))


def fibre(ps: ParameterSet, scale: float = 1.0) -> ParameterSet:
    """Every Hill muscle's optimal fibre length a fraction of its rest length (FIBRE, times
    ``scale``, at most 1), the rest a rigid tendon: the fibre's strain and rate per metre of
    muscle rise by 1/fraction."""
    out = []
    for mu in ps.muscles:
        r = next((f for pre, f in FIBRE if mu.name.startswith(pre)), None)
        if mu.law == "hill" and r is not None:
            mu = dc.replace(mu, fibre=Value(min(1.0, r * scale), PROBE))
        out.append(mu)
    return dc.replace(ps, muscles=tuple(out))


def hyoid_on(ps: ParameterSet, segment: str = "head") -> ParameterSet:
    """Every hyoid-muscle end that rides with C3 moved onto ``segment`` at the same place of
    the reference posture (the hyoid bone carried by the mandible: the limit of stiff
    suprahyoids, whose ends then share one segment, against the shipped C3 limit)."""
    cg = _cgs(ps)

    def move(p):
        if p.segment != "C3":
            return p
        g = cg["C3"] + (p.x, p.z) - cg[segment]
        return dc.replace(p, segment=segment, x=float(g[0]), z=float(g[1]))
    return dc.replace(ps, muscles=tuple(
        dc.replace(mu, a=move(mu.a), b=move(mu.b)) if mu.name.startswith("hyoid.") else mu
        for mu in ps.muscles))


def chin_gap(ps: ParameterSet, offset: float = 0.01) -> ParameterSet:
    """The chest line of the chin-chest contact moved ``offset`` (m) toward the chin along its
    normal (the posture at rest): thicker soft tissue over the sternum, or a chin that meets the
    chest earlier in flexion."""
    cg = _cgs(ps)
    out = []
    for f in ps.facets:
        if f.kind == "chin_chest":
            lo = np.asarray(f.lower_surface.value, float)
            up = np.asarray(f.upper_surface.value, float) + cg[f.upper] - cg[f.lower]
            t = (lo[1] - lo[0]) / np.linalg.norm(lo[1] - lo[0])
            n = np.array([-t[1], t[0]])
            n = n if (up.mean(0) - lo.mean(0)) @ n > 0 else -n
            f = dc.replace(f, lower_surface=dc.replace(f.lower_surface, value=(lo + offset * n).tolist()))
        out.append(f)
    return dc.replace(ps, facets=tuple(out))


VARIANTS = {f.__name__: f for f in (strut, ligament_length, disc_tension, drive_base, drive_hold, facet_length, stop_modulus, muscle_damping, segment, hill, drives,
                                      paom_myklebust, muscle_scale, fibre, dashpots, hyoid_on, drive_feedback, redrive,
                                      disc_stiffness, chin_gap)}


def _pairs(items) -> dict[str, float | str]:
    """["key=value", ...] -> {key: value}; numbers as float, the rest as str."""
    kw: dict[str, float | str] = {}
    for item in items:
        key, _, val = item.partition("=")
        try:
            kw[key] = float(val)
        except ValueError:
            kw[key] = val
    return kw


def parse(spec: str):
    """"name:key=value,key=value" -> (function, kwargs); numbers as float, the rest as str."""
    name, _, args = spec.partition(":")
    if name not in VARIANTS:
        raise SystemExit(f"unknown variant {name!r}; known: {', '.join(VARIANTS)}")
    return VARIANTS[name], _pairs(filter(None, args.split(",")))


def apply(set_name: str, specs: list[str]) -> ParameterSet:
    """The parameter set with the variants applied in order."""
    ps = load_parameters(set_name)
    for spec in specs:
        f, kw = parse(spec)
        try:
            ps = f(ps, **kw)
        except (TypeError, ValueError, KeyError) as e:
            raise SystemExit(f"variant {spec!r}: {e}") from None
    return ps


def build(set_name: str, specs: list[str], balance: str = ""):
    """The compiled variant; balance: levels (e.g. head-C1) whose co-contraction is balanced
    with tools/level_balance.py's shares."""
    model = compile_model(apply(set_name, specs))
    if balance:
        import level_balance as lb
        from headneck.mechanics.laws import P_HILL_SHARE
        R, levels, mus = lb.moment_matrix(model)
        names = list(model.segment_names)
        label = [f"{names[names.index(lo) + 1]}-{lo}" for lo in levels]
        rows = np.array([label.index(x) for x in balance.split(",")])
        s = lb.balance(R[rows], model.arrays.el_drive[mus], model.arrays.act_level, np.zeros(len(rows)))
        model.arrays.el_p[mus, P_HILL_SHARE] = s
    return model


def _one(job):
    set_name, specs, balance, sid, scenario = job
    run = vol.run_subjects(build(set_name, specs, balance), [sid], **scenario)[0]
    angles = {k[6:]: ((run.result[k] - run.result[k][0]) * 180 / np.pi) for k in run.result.names
              if k.startswith("angle.")}
    return run, {k: (float(a.max()), float(a.min())) for k, a in angles.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("variants", nargs="*", help="NAME[:key=value,...], applied in order")
    ap.add_argument("--set", default="active")
    ap.add_argument("--balance", default="", help="balance the co-contraction at these levels (head-C1,...)")
    ap.add_argument("--scenario", action="append", default=[], metavar="KEY=VALUE",
                    help="an NBDL scenario parameter (numbers as float), e.g. cfc=20")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    apply(a.set, a.variants)                          # fail before the runs start
    scenario = _pairs(a.scenario)
    try:                                              # a bad parameter fails here, named
        get_scenario(f"{NBDL_PREFIX}{list_subjects()[0]}", **scenario)
    except ScenarioError as e:
        raise SystemExit(f"--scenario: {e}") from None
    jobs = [(a.set, a.variants, a.balance, sid, scenario) for sid in list_subjects()]
    with Pool(a.jobs) as pool:
        out = pool.map(_one, jobs)
    low = vol.lowest_extension([run for run, _ in out])
    met = total = 0
    for run, lv in out:
        print(f"== {run.subject} {run.error}")
        for name, ok, txt in vol.targets(run, low):
            met, total = met + ok, total + 1
            print(f"  {'OK' if ok else '--'}  {name}: {txt}")
        print("  level max / min (deg): " + " ".join(f"{k} {hi:.0f}/{lo:.0f}" for k, (hi, lo) in lv.items()))
    print(f"met {met} of {total}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
