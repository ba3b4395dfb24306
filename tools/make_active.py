"""Generate ``headneck/data/active.toml``: the active, biofidelic neck.

It is ``reber1979`` (geometry, segments, element set) plus what a living neck has, each value
with its source (docs/model.md section 11):

- Hill-type muscles (Thelen 2003) with first-order activation dynamics and a reflex that steps the
  flexor and extensor drives to their levels a delay after the onset of the torso's motion;
- toe-and-linear ligaments (Mattucci & Cronin 2015 medians per ligament type);
- the optional groups switched on: endplate contact, chin-chest contact, thorax springs;
- disk and facet dashpots at 2500 N s/m (bushing damping of Mortensen et al. 2018).

The calibrated values (the four NBDL subjects of ../shared/data, one set for all; docs/validation.md
section 2) are the constants in CALIBRATED, each inside the published range given with it.

    python tools/make_active.py > headneck/data/active.toml
"""
from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
MATT = "Mattucci & Cronin 2015 (ARCGen data, quasi-static medians; literature.md section 6)"
THELEN = "Thelen 2003, J Biomech Eng 125:70 (OpenSim Thelen2003Muscle defaults)"
YOG = "Yoganandan, Kumaresan & Pintar 2000, J Biomech Eng 122:623 [U: recalled, not re-read]"
ASSUMED = "assumed (no public value; docs/model.md section 11)"

#: Calibrated on the four NBDL subjects (one set for all), each inside its published range.
CALIBRATED = {
    "delay": (0.025, "s", "reflex delay from the onset of the torso's motion", "25-100 ms: neck EMG onset 50-80 ms after T1 motion plus the electromechanical delay; Wittek 2001 (25-50 ms effective, >= 100 ms negligible); ~74 ms in de Jager 1996 / van der Horst 2002 [U]"),
    "level.flexors": (0.8, "1", "flexor activation after the reflex", "0-1; Correia et al. 2020 (level rises with severity, optimised separately for flexors and extensors)"),
    "level.extensors": (1.0, "1", "extensor activation after the reflex", "0-1; maximal activation in de Jager 1996, van der Horst 2002 [U]; Correia et al. 2020"),
    "contact.alpha": (0.3, "s/m", "Hunt-Crossley damping of every contact (facets, endplates, stops, chin-chest)", "0.1-1 s/m: alpha = 3(1 - e)/(2 v) (Hunt & Crossley 1975, J Appl Mech 42:440) for restitution e 0.3-0.9 at impact speeds v 1-3 m/s (the chin meets the chest at about 2 m/s here; e = 0.6 at 2 m/s is alpha 0.3)"),
    "base": (0.005, "1", "baseline tone of the flexors before the reflex", "0-0.05: resting neck EMG a few % of maximal [U]"),
    "tau_act": (0.015, "s", "activation time constant", "10-20 ms (Thelen 2003, J Biomech Eng 125:70: 15 ms default; literature.md section 6)"),
    "hill.v_max": (10.0, "1/s", "maximum shortening velocity of the Hill muscles, optimal lengths per s", "6-12: 6 for the slow soleus and 12 for the other muscles in Geyer & Herr 2010, IEEE Trans Neural Syst Rehabil Eng 18:263; 10 the usual default (OpenSim; van den Bogert et al. 2011, Procedia IUTAM 2:297), 8 for older adults (Thelen 2003); neck muscles are 48-72 % type I fibres (Cornwall & Kennedy 2015, Eur Spine J 24:1986: scalenus anterior 72 %, longus capitis 49 %; splenius capitis 51 %, Biomol Biomed 2025;25:1351), which puts them toward the slow end; no neck model found that uses less than 10 (docs/validation_notes.md)"),
}
#: The extensors' base tone is not fitted to the subjects' responses: it is the tone at which the
#: head settles under gravity at the file's posture without the postural hold (head-T1 rotation
#: -0.6 deg after the settle, against +12.8 deg of sag at the flexors' 0.005; docs/validation_notes.md,
#: session 14), inside the resting range. Without the hold the neck's soft neutral zone makes that
#: posture sensitive to it (+7.0 deg at 0.0175, -10.5 deg at 0.0225); with it the start is -0.02 deg.
EXTENSOR_BASE = (0.02, "derived: the extensors' tone before the reflex at which the head settles "
                 "under gravity at the file's posture without the postural hold (head-T1 rotation "
                 "-0.6 deg after the settle, +12.8 deg of sag at 0.005; docs/validation_notes.md, "
                 "session 14; -0.02 deg with the hold); range 0-0.05: resting neck EMG a few % of "
                 "maximal [U]")
#: The postural hold before the reflex (1/rad of head flexion relative to T1; docs/model.md
#: section 11): the drives' tone follows the head's angle, extensors up and flexors down as the
#: head flexes, as the head-stabilizing neck reflexes do at rest (vestibulocollic and
#: cervicocollic, Happee et al. 2017; a head-angle controller as in Olafsdottir et al. 2015 and
#: Correia et al. 2021, Ann Biomed Eng 49:1645). The gain is derived, not fitted to the responses:
#: the least of 0.25 / 0.5 / 1 / 2 / 4 at which the settled posture stays within 2 deg of the
#: file's over the whole resting tone 0-0.05 of the extensors (+1.0 ... -1.2 deg at 1, against
#: +13.9 ... -25.9 deg without; docs/validation_notes.md, session 15).
HOLD_SRC = ("derived: the least postural-hold gain (0.25 / 0.5 / 1 / 2 / 4 tried) at which the head "
            "settles within 2 deg of the file's posture over the whole resting extensor tone 0-0.05 "
            "(+1.0 ... -1.2 deg, against +13.9 ... -25.9 deg without; docs/validation_notes.md, "
            "session 15), reciprocal for the two drives; a head-angle feedback at rest as in the "
            "vestibulocollic and cervicocollic reflexes (Happee et al. 2017 [U]; Correia et al. 2021, "
            "Ann Biomed Eng 49:1645 [V abstract]); no published gain of this form found")
HOLD = {"flexors": -1.0, "extensors": 1.0}
#: Cervical segment masses (kg, the vertebra with the soft tissue of its level) of the OpenSim neck
#: of Mortensen et al. instead of Reber & Goldsmith's Table 3 (0.772 kg for C3-C7 and 2.189 kg for
#: C1 and C2: 8.2 kg of neck between T1 and the head against that model's 3.1 kg; the sagittal
#: inertias stay the paper's). T1 (driven in the NBDL runs, thoracic) keeps the paper's.
MORTENSEN_MASS = {"C7": 0.523, "C6": 0.454, "C5": 0.384, "C4": 0.379, "C3": 0.376, "C2": 0.526, "C1": 0.418}
MASS_SRC = ("Mortensen, Vasavada & Merryweather 2018, PLOS ONE 13:e0199912 (OpenSim model "
            "Mortensen2014_rigidTorso.osim, mjhmilla/kinematicPassengerModel: body mass; literature.md "
            "section 1b) instead of Reber & Goldsmith 1979 Table 3 (0.772 kg C3-C7, 2.189 kg C1-C2: "
            "8.2 kg of neck between T1 and the head against 3.1 kg; docs/validation_notes.md, session 13)")
#: Per ligament group: (k N/mm, toe x0 mm, failure elongation mm, x2 for both sides, source).
LIGAMENTS = {
    "ALL": (117.0, 0.75, 3.8, 1, MATT),
    "PLL": (181.0, 0.18, 2.4, 1, MATT),
    "LF": (75.0, 2.9, 6.1, 1, MATT),
    "ISL": (11.0, 0.84, 6.3, 1, MATT),
    "SSL": (11.0, 0.84, 6.3, 1, f"{MATT}: interspinous values (no public supraspinous/nuchal value)"),
    "CL": (59.0, 0.36, 4.2, 2, f"{MATT}: capsular, x2 for the two sides in one sagittal element"),
    "C0C1": (117.0, 0.75, 3.8, 1, f"{MATT}: ALL values for the atlanto-occipital membranes (no public value)"),
    "TM": (220.1, 0.5, 3.8, 1, f"k: Barrett cspinemodel ILS collagen stiffness (tectorial membrane); toe 0.5 mm and failure 3.8 mm (ALL) {ASSUMED}"),
    "TL": (186.1, 0.5, 3.8, 1, f"k: Barrett cspinemodel ILS stiffness (transverse); toe 0.5 mm and failure 3.8 mm (ALL) {ASSUMED}"),
    "ALAR": (186.1, 0.5, 1.5, 2, "k: Barrett cspinemodel ILS stiffness (alar), x2 sides; failure 187 N (Tubbs et al., alar ligament strength) at 0.5 + 187/186 mm; toe 0.5 mm assumed"),
    "APL": (186.1, 0.5, 3.8, 1, f"k: Barrett cspinemodel ILS stiffness (apical); toe 0.5 mm and failure 3.8 mm (ALL) {ASSUMED}"),
}
#: Anatomical cross-sections (mm^2) for the stress outputs T/A of the toe-and-linear ligaments.
AREAS = {"ALL": 11.1, "PLL": 11.3, "LF": 46.0, "ISL": 13.1, "SSL": 13.1, "CL": 2 * 42.2,
         "C0C1": 11.1, "TM": 20.0, "TL": 20.0, "ALAR": 2 * 20.0, "APL": 20.0}
FLEXORS = {"longus_colli", "longus_capitis", "scalenus_anterior", "scalenus_medius",
           "scalenus_posterior", "sternocleidomastoid", "rectus_capitis_anterior",
           "rectus_capitis_lateralis"}
FLEXOR_SRC = ("flexor: anterior of the cervical joints (Vasavada, Li & Delp 1998 moment arms; "
              "Correia et al. 2020 flexor/extensor groups)")
EXTENSOR_SRC = "extensor: posterior of the cervical joints (Vasavada, Li & Delp 1998; Correia et al. 2020)"
VIA_SRC = ("derived: curved muscle path (de Jager 1996, SAE 962430; van der Horst 2002, thesis TU "
           "Eindhoven: via points fixed to the vertebrae so that a muscle follows the neck's "
           "curvature): one via point per vertebra the muscle passes, at the point of its initial "
           "straight line nearest that vertebra's CG, fixed in the vertebra's frame (tools/make_active.py)")
#: The muscle groups whose reber1979 cross-sections come from Barrett's PCSAs split evenly over
#: the model's fascicles, given instead the F0 of their counterparts in Mortensen et al.'s model
#: (literature.md section 1c [V]; F0 scaled there to measured static neck strength), as the set's
#: other groups already are: {fascicle name prefix: (F0 per side N, Mortensen muscle, fascicles
#: sharing it)}. The upper trapezius is the case that matters: Barrett's nine fascicles split over
#: five gave the two occipital ones 2/5 of it (275 N each); Mortensen's occipital part (trap_cl)
#: is 109 N a side and the acromial part from the spinous processes (trap_acr) 528 N.
MORTENSEN_F0 = {
    "trapezius.occipital": (108.6, "trap_cl", 2), "trapezius.C": (527.7, "trap_acr", 3),
    "trapezius.T": (527.7, "trap_acr", 3),
    "semispinalis_capitis.": (2 * 89.7, "semispinalis capitis (2 slips)", 6),
    "splenius_capitis.": (2 * 69.3, "splenius capitis (2 slips)", 4),
    "levator_scapulae.": (106.8, "levator scapulae", 4),
    "sternocleidomastoid.sternal": (186.2, "stern_mast", 1),
    "sternocleidomastoid.clavicular": (93.1, "cleido_mastoid", 1),
    "sternocleidomastoid.cleido_occipital": (93.1, "cleido_occipital", 1),
    "scalenus_anterior.": (138.9, "scalenus anterior", 4),
    "rectus_capitis_posterior_major": (45.7, "rectus capitis posterior major", 1),
    "obliquus_capitis_inferior": (63.4, "obliquus capitis inferior", 1),
}


def mortensen_area(mus: dict, sigma_max: float) -> None:
    """A muscle of MORTENSEN_F0: cross-section 2 F0 / (sigma_max n) (both sides, n fascicles),
    its damping C = eta A / L0 scaled with it."""
    key = next((k for k in MORTENSEN_F0 if mus["name"].startswith(k)), None)
    if key is None:
        return
    f0, who, nf = MORTENSEN_F0[key]
    area = 2 * f0 / sigma_max / nf
    mus["damping"] = v(round(mus["damping"]["value"] * area / mus["area"]["value"], 6), mus["damping"]["source"])
    mus["area"] = v(round(area, 9), f"derived: {MORTENSEN_HYOID.split(' (')[0]} F0 of {who} {f0:g} N per side x2 sides / sigma_max, over {nf} model fascicle(s) (instead of Barrett's PCSA split evenly: docs/validation_notes.md, session 7)")


MORTENSEN_HYOID = ("Mortensen, Vasavada & Merryweather 2018, PLOS ONE 13:e0199912 (OpenSim model "
                   "Mortensen2018_rigidTorso.osim: max_isometric_force per side x2 sides; path points "
                   "at the default pose, spine axes, mapped onto this column by the similarity that "
                   "takes its C7-T1 and C1-skull joint centres onto this set's c7_t1 and "
                   "occipital_condyle landmarks)")
#: The hyoid muscles of Mortensen et al. 2018 (not in Reber & Goldsmith's 76): straight lines
#: with that model's F0 and path points. That model fixes the hyoid ends of the suprahyoid
#: muscles to C1 and those of the infrahyoid ones to C3, one bone on two bodies; here every hyoid
#: end rides with C3, the vertebra at the hyoid's level (its points lie 56-88 mm above C7-T1,
#: at the C3-C4 level), so the suprahyoid pull reaches C1-C2 and C2-C3 as the
#: floating bone passes it on (docs/validation_notes.md: with the ends on C1 no hyoid muscle
#: crossed C1-C3, whose flexors could give 1-3 N·m against 58-62 N·m of the extensors).
#: Ribcage points ride with T3. name: (F0 per side N, (segment, x, z mm from the C7-T1 joint
#: centre, spine axes), (segment, x, z)); the stylohyoid's two slips are one here.
HYOID = {
    "digastric_anterior": (109.62, ("head", 44.9, 74.1), ("C3", 48.4, 55.7)),
    "geniohyoid": (91.665, ("C3", 47.2, 59.9), ("head", 81.6, 71.2)),
    "mylohyoid_posterior": (50.085, ("C3", 51.0, 57.6), ("head", 55.3, 98.1)),
    "mylohyoid_anterior": (150.255, ("C3", 75.0, 56.7), ("head", 71.0, 78.5)),
    "stylohyoid": (2 * 18.4179, ("head", 27.1, 133.6), ("C3", 38.5, 66.9)),
    "digastric_posterior": (109.62, ("head", 10.4, 138.2), ("C3", 33.2, 88.0)),
    "sternohyoid": (54.81, ("C3", 70.6, 56.2), ("T3", 29.8, -43.5)),
    "sternothyroid": (61.425, ("C3", 52.0, 34.3), ("T3", 29.3, -49.5)),
    "omohyoid": (70.875, ("C3", 64.8, 66.3), ("T3", 23.6, 8.5)),
}
MORTENSEN_OC = (16.1, 134.9)    # mm: C1-skull joint centre from the C7-T1 joint centre (spine axes)
MUSCLE_ETA = 3e3                # Pa s, the muscle damping coefficient of the reber1979 muscles (C = eta A / L0)


def hyoid_muscles(raw: dict, cg: dict, sigma: float) -> list[dict]:
    """The HYOID muscles placed on this column: p = c7_t1 + s R (p_M) with the scale s and the
    rotation R that take Mortensen's C1-skull centre (from C7-T1) onto this set's
    occipital_condyle (from c7_t1); PCSA = 2 F0 / sigma_max; damping eta A / L0."""
    lm = {m["name"]: m["point"] for m in raw["landmarks"]}

    def glob(name):
        seg, (x, z) = lm[name]["segment"], lm[name]["point"]
        return cg[seg][0] + x, cg[seg][1] + z
    c7, oc = glob("c7_t1"), glob("occipital_condyle")
    d = (oc[0] - c7[0], oc[1] - c7[1])
    s = math.hypot(*d) / math.hypot(*MORTENSEN_OC)             # m per mm
    rot = math.atan2(d[0], d[1]) - math.atan2(*MORTENSEN_OC)     # about -y: x toward z
    cr, sr = math.cos(rot), math.sin(rot)

    def place(seg, x, z):
        gx, gz = c7[0] + s * (cr * x + sr * z), c7[1] + s * (-sr * x + cr * z)
        src = MORTENSEN_HYOID + ("; every hyoid end rides with C3, the vertebra at the hyoid's level "
                                 "(that model puts the suprahyoid ends on C1; docs/model.md section 11)"
                                 if seg == "C3" else "")
        return {"segment": seg, "point": [round(gx - cg[seg][0], 6), round(gz - cg[seg][1], 6)],
                "source": src}
    out = []
    for name, (f0, a, b) in HYOID.items():
        pa, pb = place(*a), place(*b)
        ga = [cg[a[0]][k] + pa["point"][k] for k in (0, 1)]
        gb = [cg[b[0]][k] + pb["point"][k] for k in (0, 1)]
        area = 2 * f0 / sigma
        L0 = math.dist(ga, gb)
        out.append({"name": f"hyoid.{name}", "group": "hyoid", "a": pa, "b": pb,
                    "area": v(round(area, 9), f"derived: {MORTENSEN_HYOID}: F0 {f0:g} N per side x2 / sigma_max"),
                    "damping": v(round(MUSCLE_ETA * area / L0, 4), "derived: C = eta*A/L0 with the reber1979 muscles' eta = 3e3 Pa s (docs/model.md)"),
                    "law": "hill", "drive": "flexors"})
    return out


DAMPING = (2500.0, "derived: Mortensen, Vasavada & Merryweather 2018 bushing damping, 10% of the rotational stiffness (0.8-2.8 N m s/rad per level); 2500 N s/m per dashpot gives 1.25-2.5 N m s/rad per level, inside it (the full value; 1000 N s/m, at or below it, fitted the NBDL subjects worse: docs/validation_notes.md); taken implicitly by the set's ARK4 (docs/model.md section 7)")


def via_points(mus: dict, cg: dict, order: list[str]) -> list[dict]:
    """The via points of a muscle's curved path (VIA_SRC): for each segment strictly between its
    two ends in the column, the point of the initial line a-b nearest that segment's CG, in the
    segment's frame (the initial posture's frames are the global axes), ordered from a to b.
    The path is straight in the initial posture, so the rest length does not change."""
    sa, sb = mus["a"]["segment"], mus["b"]["segment"]
    ia, ib = order.index(sa), order.index(sb)
    pa = [cg[sa][k] + mus["a"]["point"][k] for k in (0, 1)]
    pb = [cg[sb][k] + mus["b"]["point"][k] for k in (0, 1)]
    d = [pb[0] - pa[0], pb[1] - pa[1]]
    d2 = d[0] ** 2 + d[1] ** 2
    step = 1 if ib > ia else -1
    out, last = [], 0.0
    for i in range(ia + step, ib, step):
        c = cg[order[i]]
        t = ((c[0] - pa[0]) * d[0] + (c[1] - pa[1]) * d[1]) / d2
        t = min(max(t, last + 0.02), 0.98)          # strictly along the path, a to b
        last = t
        p = [pa[0] + t * d[0] - c[0], pa[1] + t * d[1] - c[1]]
        out.append({"segment": order[i], "point": [round(p[0], 6), round(p[1], 6)], "source": VIA_SRC})
    return out


#: Ligaments whose per-level (FSU specimen) values stand for a ligament spanning several levels.
SERIES_GROUPS = {"NUCH"}
SERIES_SRC = ("the per-level curve of the {n} levels it spans in series (k / {n}, toe and failure "
              "elongations x {n}): the nuchal ligament runs from the occiput over {n} levels")


def series_levels(lig: dict, order: list[str]) -> int:
    """How many levels a ligament of SERIES_GROUPS spans (its name's group, ends a and b in
    the column order); 1 for every other ligament."""
    if lig["name"].split(".")[0] not in SERIES_GROUPS:
        return 1
    return abs(order.index(lig["a"]["segment"]) - order.index(lig["b"]["segment"]))


def v(value, source: str) -> dict:
    return {"value": value, "source": source}


def build() -> dict:
    raw = tomllib.loads((ROOT / "headneck" / "data" / "reber1979.toml").read_text())
    raw["meta"] = {
        "name": "active",
        "title": "Active, biofidelic head-neck: reber1979's structure with Hill muscles, reflex activation, toe-and-linear ligaments and contact stops",
        "frame": raw["meta"]["frame"],
        "differs_from_paper": ("Hill-type muscles (Thelen 2003) with reflex activation instead of the passive Kelvin-Voigt muscles; "
                               "toe-and-linear ligaments (Mattucci & Cronin 2015) instead of the rubber-replica law; "
                               "endplate, chin-chest and thorax groups on; dashpots 2500 N s/m and C1-C7 masses (Mortensen 2018); "
                               "calibrated on the four NBDL subjects of ../shared/data (docs/validation.md)"),
        "generated_by": "tools/make_active.py",
    }
    raw["solver"] = {
        "dt": v(1.0e-4, "convergence study of the active set with its method (docs/performance.md section 1; tests/test_integration.py)"),
        "method": v("ARK4", "the additive Runge-Kutta pair ARK4(3)6L (Kennedy & Carpenter 2003) with the damping implicit: RK4 at 1e-4 s leaves its stability region when the C1-C2 contact and the activated short muscles load (about -5e4 1/s at 104 ms of nbdl-15g-1635) and needs 2.5e-5 s for the same accuracy (docs/performance.md section 1)"),
    }
    for name in raw["options"]:
        raw["options"][name]["enabled"] = True
    raw["laws"] = {"hill": {
        "sigma_max": v(0.5e6, "0.5 MPa, the usual neck-model value (range 0.3-1.0 MPa; literature.md section 6 [U]); with the reber1979 PCSAs it reproduces Mortensen et al.'s F0"),
        "gamma": v(0.45, THELEN), "k_pe": v(5.0, THELEN), "eps0": v(0.6, THELEN),
        "a_f": v(0.25, THELEN), "f_len": v(1.8, "eccentric plateau 1.8 F_max, the top of the published 1.4-1.8 (literature.md section 6): Thelen 2003's older-adult value and OpenSim's former Thelen default (1.4 since); measured 1.5-1.9 in isolated muscle and 1.4-1.7 in electrically stimulated human knee muscles (Pain et al. 2013, J Biomech 46); chosen over 1.4 on the four NBDL subjects (docs/validation_notes.md: it brakes the flexors' lengthening in the rebound)"),
    }}
    cal = {k: c[0] for k, c in CALIBRATED.items()}
    csrc = {k: f"calibrated on the four NBDL subjects (docs/validation.md section 2): {c[2]}; range {c[3]}"
            for k, c in CALIBRATED.items()}
    raw["laws"]["hill"]["v_max"] = v(cal["hill.v_max"], csrc["hill.v_max"])
    raw["laws"]["contact"] = {"alpha": v(cal["contact.alpha"], csrc["contact.alpha"])}
    raw["laws"]["toe_rate"] = {
        "gain": v(0.125, "Mattucci et al. 2012 rate effect [U] (literature.md section 6: failure forces 1.5-2x from quasi-static to 150-250 /s at about the same elongation): 1 + g ln(1 + 200/0.5) = 1.75 at 200 /s, the middle of 1.5-2 (g 0.083-0.167); not calibrated"),
        "ref": v(0.5, "quasi-static reference strain rate of the Mattucci & Cronin 2015 curves, 0.5 /s (assumed: the usual quasi-static ligament test rate)"),
    }
    raw["activation"] = {
        "tau_act": v(cal["tau_act"], csrc["tau_act"]),
        "tau_deact": v(0.050, f"{THELEN}: 50 ms (range 40-60 ms)"),
        "onset_accel": v(9.80665, "1 g of filtered torso acceleration marks the onset of the motion (an FMU user does not know the onset time); assumed, docs/model.md section 11"),
        "onset_filter": v(0.005, "5 ms first-order filter of the torso acceleration against single-sample noise; assumed"),
        "delay": v(cal["delay"], csrc["delay"]),
        "drives": {
            "flexors": {"base": v(cal["base"], csrc["base"]), "level": v(cal["level.flexors"], csrc["level.flexors"]),
                        "hold": v(HOLD["flexors"], HOLD_SRC)},
            "extensors": {"base": v(*EXTENSOR_BASE), "level": v(cal["level.extensors"], csrc["level.extensors"]),
                          "hold": v(HOLD["extensors"], HOLD_SRC)},
        },
    }
    for seg in raw["segments"]:
        if seg["name"] in MORTENSEN_MASS:
            seg["mass"] = v(MORTENSEN_MASS[seg["name"]], MASS_SRC)
    order = [seg["name"] for seg in raw["segments"]]
    for lig in raw["ligaments"]:
        k, x0, xf, sides, src = LIGAMENTS[lig["group"]]
        n = series_levels(lig, order)
        if n > 1:   # per-level values, n levels in series: k / n, elongations x n
            src = f"{src}; {SERIES_SRC.format(n=n)}"
        lig["law"] = "toe_linear"
        lig["stiffness"] = v(k * sides * 1e3 / n, src)
        lig["toe"] = v(x0 * n * 1e-3, src)
        lig["failure"] = v(xf * n * 1e-3, src)
        lig["area"] = v(AREAS[lig["group"]] * 1e-6, f"{YOG} anatomical cross-section (stress outputs only)"
                        if lig["group"] in ("ALL", "PLL", "LF", "ISL", "CL") else
                        f"{ASSUMED}: cross-section for the stress outputs only (interspinous / 20 mm^2)")
    cg = {seg["name"]: seg["cg"]["value"] for seg in raw["segments"]}
    order = [seg["name"] for seg in raw["segments"]]
    for mus in raw["muscles"]:
        mus["law"] = "hill"
        flex = mus["group"] in FLEXORS
        mus["drive"] = "flexors" if flex else "extensors"
        via = via_points(mus, cg, order)
        if via:
            mus["via"] = via
        mortensen_area(mus, raw["laws"]["hill"]["sigma_max"]["value"])
    raw["muscles"] += hyoid_muscles(raw, cg, raw["laws"]["hill"]["sigma_max"]["value"])
    for d in raw["dampers"]:
        d["damping"] = v(*DAMPING)
    order = ["meta", "solver", "options", "laws", "activation", "segments", "landmarks",
             "ligaments", "muscles", "springs", "dampers", "facets", "disks", "table2"]
    return {k: raw[k] for k in order if k in raw}


def _val(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, float)):
        return repr(float(x)) if isinstance(x, float) else str(x)
    if isinstance(x, str):
        return json.dumps(x, ensure_ascii=False)
    if isinstance(x, list):
        return "[" + ", ".join(_val(i) for i in x) + "]"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{_key(k)} = {_val(i)}" for k, i in x.items()) + "}"
    raise TypeError(type(x))


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def dumps(doc: dict) -> str:
    """TOML of this file's shape: tables of values / inline tables, arrays of tables."""
    out = ["# Active head-neck parameter set 'active'. Generated by tools/make_active.py from",
           "# reber1979.toml (the derivation of every change); SI units. Do not edit by hand.", ""]

    def table(prefix: str, t: dict) -> None:
        scalars = {k: x for k, x in t.items() if not (isinstance(x, dict) and not _is_value(x))}
        subs = {k: x for k, x in t.items() if k not in scalars}
        if scalars or not subs:
            out.append(f"[{prefix}]")
            out.extend(f"{_key(k)} = {_val(x)}" for k, x in scalars.items())
            out.append("")
        for k, x in subs.items():
            table(f"{prefix}.{_key(k)}", x)

    for name, body in doc.items():
        if isinstance(body, list):
            for item in body:
                out.append(f"[[{name}]]")
                out.extend(f"{_key(k)} = {_val(x)}" for k, x in item.items())
                out.append("")
        else:
            table(name, body)
    return "\n".join(out)


def _is_value(x: dict) -> bool:
    """An inline value table ({value, source}, a point, a pedicle, a drive level)."""
    return "source" in x or "segment" in x


if __name__ == "__main__":
    print(dumps(build()))
