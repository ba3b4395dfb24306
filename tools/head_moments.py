"""Moments (N m, flexion +) on the head about the C0-C1 joint centre (the occipital_condyle
landmark), by element group, at 60-160 ms of an NBDL run: which muscles, ligaments and contacts
hold the head on C1 (docs/validation_notes.md, session 12). A probe, not shipped.

    python tools/head_moments.py 1637 [VARIANT ...]      (tools/variants.py specs)
    python tools/head_moments.py --level=C1_C2 1637     (head and C1 about the C1-C2 pivot)
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import variants as V  # noqa: E402  (tools/ is not a package)

from headneck import Simulator, compile_model, simulate  # noqa: E402
from headneck.mechanics.dynamics import rhs  # noqa: E402
from headneck.mechanics.elements import path_node  # noqa: E402
from headneck.mechanics.kinematics import rotate, segment_trig, torque  # noqa: E402
from headneck.mechanics.simulator import pad_inputs  # noqa: E402
from headneck.scenarios import NBDL_PREFIX, get_scenario  # noqa: E402

G0 = 9.80665
TIMES_MS = (60, 80, 100, 120, 140, 160, 180)


def point(y: np.ndarray, seg: int, rx: float, rz: float) -> np.ndarray:
    """Global position (m) of the local point (rx, rz) of segment seg (Eq. 1)."""
    ox, oz = rotate(y[3 * seg + 2], rx, rz)
    return np.array([y[3 * seg] + ox, y[3 * seg + 1] + oz])


def moment(r: np.ndarray, f: np.ndarray) -> float:
    """Moment (N m, flexion +) of force f (N) at arm r (m): torque()'s convention (Eq. 7)."""
    return torque(r[0], r[1], f[0], f[1])


def head_moments(model, S, y: np.ndarray, c: np.ndarray, body: frozenset[int] | None = None
                 ) -> dict[str, float]:
    """{group: moment on the body (segment indices; default the head) about c}, the element
    tensions and contact forces in S (an rhs evaluation at y); elements by drive and name
    prefix, contacts by name, and gravity. Forces between two segments of the body cancel."""
    A, names = model.arrays, model.element_names
    n = A.mass.shape[0]
    body = frozenset({n - 1}) if body is None else body
    cs = np.zeros((n, 2))
    segment_trig(y, n, cs)
    out: dict[str, float] = {}
    for e, name in enumerate(names):
        F = S.tension[e]
        if F == 0.0:
            continue
        last = A.el_via[e + 1] - A.el_via[e] + 1          # nodes 0 .. last of its path
        nodes = [path_node(y, n, A, e, j, last, cs) for j in range(last + 1)]
        P = [np.array([nd[1], nd[2]]) for nd in nodes]
        m = 0.0
        for j in range(last):             # each piece pulls its two nodes together
            d = P[j + 1] - P[j]
            L = float(np.hypot(*d))
            if L == 0.0:
                continue
            if nodes[j][0] in body:
                m += moment(P[j] - c, F * d / L)
            if nodes[j + 1][0] in body:
                m += moment(P[j + 1] - c, -F * d / L)
        if m != 0.0:
            d = A.el_drive[e]
            key = (model.drive_names[d] + ":" if d >= 0 else "") + name.split(".")[0]
            out[key] = out.get(key, 0.0) + m
    for f, cn in enumerate(model.contact_names):
        if A.fc_seg[f, 0] in body and A.fc_seg[f, 1] not in body and S.fc_force[f] > 0.0:
            # fc_app: the force on the upper segment
            fx, fz, px, pz = S.fc_app[f]
            out["contact:" + cn] = out.get("contact:" + cn, 0.0) + moment(np.array([px, pz]) - c,
                                                                          np.array([fx, fz]))
    out["gravity"] = sum(moment(point(y, i, 0.0, 0.0) - c, np.array([0.0, -A.mass[i] * G0]))
                         for i in body)
    return out


def main(argv: list[str]) -> int:
    level = "C0_C1"
    if argv and argv[0].startswith("--level="):
        level, argv = argv[0].split("=", 1)[1], argv[1:]
    sid, specs = argv[0], argv[1:]
    sc = get_scenario(f"{NBDL_PREFIX}{sid}")
    model = compile_model(V.apply("active", specs))
    kw = dict(impact_point=sc.impact_point, gravity=sc.gravity, rigid_base=sc.rigid_base)
    r = simulate(model, sc.inputs, 0.2, record_dt=1e-3, **kw)
    sim = Simulator(model, **kw)
    n = model.arrays.mass.shape[0]
    names = list(model.segment_names)
    lo = names.index(level.split("_")[1])             # the level's lower segment
    body = frozenset(range(lo + 1, n))
    lm = next(l for l in model.params.landmarks if l.name == "occipital_condyle")
    ang0 = r.states[0, 3 * (lo + 1) + 2] - r.states[0, 3 * lo + 2]
    for tms in TIMES_MS:
        y = np.ascontiguousarray(r.states[tms])
        u = np.ascontiguousarray(pad_inputs(sc.inputs(np.array([r.time[tms]]))[0]))
        yd = np.zeros(model.n_state)
        rhs(y, u, sim.options, model.arrays, sim._scratch, yd)
        # the pivot: the condyles for C0-C1, else the midpoint of the two centres of mass
        c = (point(y, n - 1, lm.point.x, lm.point.z) if level == "C0_C1"
             else 0.5 * (point(y, lo, 0.0, 0.0) + point(y, lo + 1, 0.0, 0.0)))
        M = head_moments(model, sim._scratch, y, c, body)
        dH = 0.0                                  # the check: Σ M = Σ I α + (r_G − c) × m a_G
        for i in body:
            a_g = np.array([yd[3 * n + 3 * i], yd[3 * n + 3 * i + 1]])
            dH += (model.arrays.inertia[i] * yd[3 * n + 3 * i + 2]
                   + moment(point(y, i, 0.0, 0.0) - c, model.arrays.mass[i] * a_g))
        ext = [kv for kv in sorted(M.items(), key=lambda kv: kv[1])[:5] if kv[1] < 0]
        flx = [kv for kv in sorted(M.items(), key=lambda kv: -kv[1])[:5] if kv[1] > 0]
        ang = np.degrees(y[3 * (lo + 1) + 2] - y[3 * lo + 2] - ang0)
        print(f"{tms} ms {level} {ang:+.1f} deg, sum {sum(M.values()):+.1f} N m (I α + r × m a "
              f"{dH:+.1f}) | extending: "
              + ", ".join(f"{k} {v:+.1f}" for k, v in ext) + " | flexing: "
              + ", ".join(f"{k} {v:+.1f}" for k, v in flx))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
