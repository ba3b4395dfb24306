"""pythonfmu slave script of Seat.fmu: seat back, belt/harness, hip, torso and head restraint.

Built by build/build_crashsim_fmus.py. The module name is unique (``seat_fmu``) and the script is
self-contained (standard library only): pythonfmu FMUs share one interpreter and ``sys.modules``
(pythonfmu #228), and without numpy the FMU also runs in a C host.

Model (docs: crashsim/README.md, "Seat.fmu"). Planar, global inertial frame of HeadNeck.fmu
(x anterior, z superior, rotations about +y flexion positive, SI); the sled moves along x with
the acceleration input ``sled.ax`` held over each communication step (its velocity and
displacement are integrated here exactly for that held value). Gravity is not modelled (as in
HeadNeck's default).

* Upper torso: one rigid body (thorax, abdomen and arms above the hips; the head and neck are
  HeadNeck.fmu's). Its T3 point starts at HeadNeck's T3 centre of gravity (``t3.x0``,
  ``t3.z0``). The torso line runs from the hip (H-point) up to T3, reclined by ``recline``
  from the vertical (top rearward); the centre of gravity lies ``torso.cg_below_t3`` below T3
  on it. State: CG position relative to the sled, rotation (flexion +) and their rates,
  integrated with RK4 at ``substep``.
* Hip: the pelvis is held by the seat pan and lap belt, modelled as a linear spring-damper in x
  and z at the hip point (anchored to the sled) and a rotational spring-damper (lumbar spine).
* Seat back: compression-only contact at a back point (``back.below_t3`` below T3 on the torso
  line, ``back.offset`` behind it), normal to the seat back (the recline direction):
  F = max(0, k·δ + c·δ̇) for penetration δ > 0, else 0 (a damper that cannot pull).
* Shoulder belt / harness (frontal): tension-only spring-damper at a chest point
  (``belt.below_t3`` below T3, ``belt.offset`` in front), horizontal, anchored to the sled,
  with ``belt.slack``: F = max(0, k·δ + c·δ̇) for elongation δ = Δx - slack > 0.
* Head restraint: compression-only contact on the back of the head. The contact point is the
  head-frame point (``hr.x``, ``hr.z``) from the head CG - the same point as HeadNeck's
  ``impact.x``/``impact.z`` - placed with the inputs head.x/z/theta (and its velocity from
  head.vx/vz/omega). The restraint face is a line fixed to the sled, inclined by ``hr.angle``
  from the vertical, ``hr.backset`` behind the initial contact point (horizontally) with its
  top ``hr.height`` above it (vertically), ``hr.length`` long (along the face). Contact while the point is
  behind the face and within its length: F = max(0, k·δ + c·δ̇) along the face normal. The
  force on the head is the output impact.Fx/impact.Fz (global).

Outputs torso.ax/az/alpha are the T3 accelerations *averaged over the last communication step*
(Δv/h, Δω/h): a zero-order-hold consumer (HeadNeck.fmu) that integrates them over the same step
follows the seat's T3 velocity exactly at every communication point (FMI 2 has no input
derivatives). The head-restraint outputs have direct feedthrough from the head inputs (declared
in the model description); everything else depends on the state only.

Defaults and sources: see PARAMS below (each description ends with its source).
"""
import ctypes as _ctypes

# pythonfmu 0.7.0 re-executes this file at every fmi2Instantiate and drops a borrowed reference
# to this module's dict (see fmu_src/headneck_fmu.py): this line takes the reference it drops.
_ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))

import math  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real  # noqa: E402
from pythonfmu.default_experiment import DefaultExperiment  # noqa: E402

def _load_support():
    """fmu_src/crashsim_fmu_support.py (bundled next to this script), under a module name unique
    to this file: pythonfmu FMUs share one sys.modules (pythonfmu #228), so Sled.fmu and
    Seat.fmu of different builds must not share it."""
    import importlib.util
    import zlib
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "crashsim_fmu_support.py")
    name = f"crashsim_fmu_support_{zlib.crc32(path.encode('utf-8', 'replace')):08x}"
    mod = sys.modules.get(name)
    if mod is None:
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return mod


_fmu = _load_support()
OK, WARNING, DISCARD, ERROR, FATAL = _fmu.OK, _fmu.WARNING, _fmu.DISCARD, _fmu.ERROR, _fmu.FATAL


# name, unit, default, description (with source), check ("pos", "nonneg", "finite")
PARAMS = (
    ("torso.mass", "kg", 35.5, "Upper-torso mass (thorax + abdomen + both arms = 45.5 % of body "
     "mass, Dempster 1955 segment fractions as tabulated by Winter 2009 Table 4.1, for the 78 kg "
     "Hybrid III 50th male); head and neck are HeadNeck.fmu's", "pos"),
    ("torso.inertia", "kg.m2", 1.03, "Upper-torso moment of inertia about its CG (m·ρ² with "
     "ρ = 0.17 m, about a third of the 0.5 m hip-to-T3 length; estimate)", "pos"),
    ("torso.length", "m", 0.50, "Hip (H-point) to T3 distance along the torso line (seated 50th "
     "male, estimate from sitting height 0.91 m less head-neck and H-point height)", "pos"),
    ("torso.cg_below_t3", "m", 0.22, "Torso CG distance below T3 along the torso line "
     "(thorax-abdomen CG near T9-T10; estimate)", "nonneg"),
    ("recline", "rad", 0.349, "Seat-back (and torso line) angle from the vertical, top "
     "rearward (20 deg; Euro NCAP whiplash set-up uses a 25 deg torso angle)", "finite"),
    ("t3.x0", "m", -0.0525, "Initial x of the T3 CG (HeadNeck's global frame: T3 at "
     "(-52.5, 7.5) mm)", "finite"),
    ("t3.z0", "m", 0.0075, "Initial z of the T3 CG", "finite"),
    ("hip.k", "N/m", 1.5e5, "Hip (seat pan, lap belt, pelvis) translational stiffness, x and z "
     "(10 Hz with the torso mass; estimate)", "nonneg"),
    ("hip.c", "N.s/m", 1500.0, "Hip translational damping (damping ratio ~0.3)", "nonneg"),
    ("lumbar.k", "N.m/rad", 500.0, "Lumbar rotational stiffness of the torso about the hip "
     "(estimate; small, the torso pivots)", "nonneg"),
    ("lumbar.c", "N.m.s/rad", 20.0, "Lumbar rotational damping", "nonneg"),
    ("back.k", "N/m", 4.0e4, "Seat-back contact stiffness (foam and frame, 40 N/mm; "
     "estimate for a production seat back)", "nonneg"),
    ("back.c", "N.s/m", 800.0, "Seat-back contact damping (compression only)", "nonneg"),
    ("back.below_t3", "m", 0.10, "Seat-back contact point: distance below T3 on the torso line",
     "finite"),
    ("back.offset", "m", 0.08, "Seat-back contact point: distance behind the torso line (T3 "
     "vertebral body to the skin of the back, estimate)", "finite"),
    ("belt.k", "N/m", 8.0e4, "Shoulder belt / harness stiffness, tension only (webbing ~8 % "
     "elongation at 10 kN over 1.2 m in series with the chest; estimate)", "nonneg"),
    ("belt.c", "N.s/m", 500.0, "Shoulder belt damping", "nonneg"),
    ("belt.slack", "m", 0.0, "Belt slack before it takes load", "nonneg"),
    ("belt.below_t3", "m", 0.05, "Belt point on the chest: distance below T3 on the torso line",
     "finite"),
    ("belt.offset", "m", 0.15, "Belt point on the chest: distance in front of the torso line "
     "(T3 body to sternum, estimate)", "finite"),
    ("hr.k", "N/m", 2.5e4, "Head-restraint contact stiffness (25 N/mm; FMVSS 202a S4.2 static "
     "test allows <= 102 mm head-form displacement under 373 N.m, i.e. >= ~9 N/mm; foam-covered "
     "production restraints are stiffer, estimate)", "nonneg"),
    ("hr.c", "N.s/m", 250.0, "Head-restraint contact damping (compression only)", "nonneg"),
    ("hr.backset", "m", 0.05, "Horizontal distance from the head contact point to the "
     "restraint face at t = 0 (RCAR/IIWPG rate backset <= 70 mm as good)", "finite"),
    ("hr.height", "m", 0.06, "Top of the restraint above the initial head contact point "
     "(vertical distance; negative = top below the contact point)", "finite"),
    ("hr.length", "m", 0.20, "Length of the restraint face below its top", "pos"),
    ("hr.angle", "rad", 0.0, "Restraint face angle from the vertical, top rearward (vertical: the fixed contact point then gives no moment about the head CG at hr.z = 0)",
     "finite"),
    ("hr.x", "m", -0.095, "Head-frame contact point on the back of the head, x from the head CG "
     "(= HeadNeck impact.x; half the 196 mm head length of the 50th male, estimate)", "finite"),
    ("hr.z", "m", 0.02, "Head-frame contact point, z from the head CG (= HeadNeck impact.z)",
     "finite"),
    ("head0.x", "m", -0.00135, "Initial head CG x (HeadNeck.fmu's initial posture, reber1979)",
     "finite"),
    ("head0.z", "m", 0.238176, "Initial head CG z (HeadNeck.fmu's initial posture)", "finite"),
    ("substep", "s", 2.5e-4, "Internal RK4 step of the torso; a communication step is split into "
     "equal substeps of at most this size", "pos"),
)

INPUTS = (
    ("sled.ax", "m/s2", 0.0, "Sled acceleration along x (connect Sled.ax_mean), held over the step"),
    ("head.x", "m", -0.00135, "Head CG x, global frame (from HeadNeck.fmu)"),
    ("head.z", "m", 0.238176, "Head CG z, global frame"),
    ("head.theta", "rad", 0.0, "Head rotation from the initial posture, flexion +"),
    ("head.vx", "m/s", 0.0, "Head CG velocity x"),
    ("head.vz", "m/s", 0.0, "Head CG velocity z"),
    ("head.omega", "rad/s", 0.0, "Head angular velocity, flexion +"),
)

OUTPUTS = (  # name, unit, description, feedthrough (depends directly on the head inputs)
    ("torso.ax", "m/s2", "T3 CG acceleration x, global, averaged over the last step", False),
    ("torso.az", "m/s2", "T3 CG acceleration z, global, averaged over the last step", False),
    ("torso.alpha", "rad/s2", "Torso angular acceleration (flexion +), averaged over the last step", False),
    ("torso.x", "m", "T3 CG x, global frame", False),
    ("torso.z", "m", "T3 CG z, global frame", False),
    ("torso.theta", "rad", "Torso rotation from the initial posture, flexion +", False),
    ("torso.vx", "m/s", "T3 CG velocity x, global", False),
    ("torso.vz", "m/s", "T3 CG velocity z, global", False),
    ("torso.omega", "rad/s", "Torso angular velocity, flexion +", False),
    ("cg.vx", "m/s", "Torso CG velocity x, global", False),
    ("cg.vz", "m/s", "Torso CG velocity z, global", False),
    ("torso.Fx", "N", "Total seat force on the torso (hip + back + belt), x, global", False),
    ("torso.Fz", "N", "Total seat force on the torso, z, global", False),
    ("hip.Fx", "N", "Hip (seat pan / lap belt) force on the torso, x", False),
    ("hip.Fz", "N", "Hip force on the torso, z", False),
    ("back.force", "N", "Seat-back contact force on the torso (>= 0, along the seat-back normal)", False),
    ("belt.force", "N", "Shoulder-belt tension (>= 0)", False),
    ("seat.x", "m", "Sled displacement integrated by the seat from sled.ax", False),
    ("seat.vx", "m/s", "Sled velocity integrated by the seat from sled.ax", False),
    ("seat.energy", "J", "Torso kinetic energy relative to the sled plus the elastic energy of "
     "hip, lumbar, seat back and belt", False),
    ("seat.work", "J", "Work of the sled's inertial (pseudo) force on the torso in the sled "
     "frame, -m·∫ a_sled·d(x_cg - x_sled); equals seat.energy plus the damping losses", False),
    ("impact.Fx", "N", "Head-restraint force on the head, x, global (to HeadNeck impact.Fx)", True),
    ("impact.Fz", "N", "Head-restraint force on the head, z, global (to HeadNeck impact.Fz)", True),
    ("hr.force", "N", "Head-restraint contact force magnitude (>= 0)", True),
    ("hr.contact", "1", "1 while the head touches the restraint, else 0", True),
    ("hr.gap", "m", "Distance of the head contact point in front of the restraint face "
     "(negative = penetration)", True),
    ("hr.px", "m", "Head contact point x, global", True),
    ("hr.pz", "m", "Head contact point z, global", True),
)


def _rot(th, rx, rz):
    """R(θ) r of docs/architecture.md (flexion +)."""
    c, s = math.cos(th), math.sin(th)
    return rx * c + rz * s, -rx * s + rz * c


class SeatModel:
    """The seat/torso mechanics (pure Python; used by the slave, testable on its own)."""

    def __init__(self, p):
        self.p = p
        b = p["recline"]
        ex, ez = -math.sin(b), math.cos(b)          # torso line, hip -> T3 (up, rearward)
        nx, nz = math.cos(b), math.sin(b)           # anterior normal of the seat back
        d = p["torso.cg_below_t3"]
        self.r_t3 = (d * ex, d * ez)
        L = p["torso.length"]
        self.r_hip = (-(L - d) * ex, -(L - d) * ez)
        bb, bo = d - p["back.below_t3"], p["back.offset"]
        self.r_back = (bb * ex - bo * nx, bb * ez - bo * nz)
        sb, so = d - p["belt.below_t3"], p["belt.offset"]
        self.r_belt = (sb * ex + so * nx, sb * ez + so * nz)
        self.n_back = (nx, nz)
        self.cg0 = (p["t3.x0"] - self.r_t3[0], p["t3.z0"] - self.r_t3[1])
        self.hip0 = (self.cg0[0] + self.r_hip[0], self.cg0[1] + self.r_hip[1])
        self.back0 = (self.cg0[0] + self.r_back[0], self.cg0[1] + self.r_back[1])
        self.belt0 = (self.cg0[0] + self.r_belt[0], self.cg0[1] + self.r_belt[1])
        g = p["hr.angle"]
        self.n_hr = (math.cos(g), math.sin(g))      # restraint face normal (towards the head)
        self.u_hr = (-math.sin(g), math.cos(g))     # along the face, upward
        qx, qz = _rot(0.0, p["hr.x"], p["hr.z"])
        P0 = (p["head0.x"] + qx, p["head0.z"] + qz)
        self.hr_q0 = (P0[0] - p["hr.backset"], P0[1])  # on the face, level with P0 at t = 0

    def initial_state(self):
        return [self.cg0[0], self.cg0[1], 0.0, 0.0, 0.0, 0.0]

    def _point(self, y, r):
        cx, cz, th, vx, vz, w = y
        qx, qz = _rot(th, r[0], r[1])
        return cx + qx, cz + qz, vx + w * qz, vz - w * qx, qx, qz

    def forces(self, y):
        """Forces of the seat on the torso: (Fx, Fz, M about CG, hip Fx, hip Fz, back, belt)."""
        p = self.p
        Fx = Fz = 0.0
        M = -p["lumbar.k"] * y[2] - p["lumbar.c"] * y[5]
        px, pz, vx, vz, qx, qz = self._point(y, self.r_hip)
        hfx = -p["hip.k"] * (px - self.hip0[0]) - p["hip.c"] * vx
        hfz = -p["hip.k"] * (pz - self.hip0[1]) - p["hip.c"] * vz
        Fx += hfx
        Fz += hfz
        M += qz * hfx - qx * hfz
        back = 0.0
        px, pz, vx, vz, qx, qz = self._point(y, self.r_back)
        nx, nz = self.n_back
        dlt = -((px - self.back0[0]) * nx + (pz - self.back0[1]) * nz)
        if dlt > 0.0:
            back = max(0.0, p["back.k"] * dlt - p["back.c"] * (vx * nx + vz * nz))
            fx, fz = back * nx, back * nz
            Fx += fx
            Fz += fz
            M += qz * fx - qx * fz
        belt = 0.0
        px, pz, vx, vz, qx, qz = self._point(y, self.r_belt)
        dlt = (px - self.belt0[0]) - p["belt.slack"]
        if dlt > 0.0:
            belt = max(0.0, p["belt.k"] * dlt + p["belt.c"] * vx)
            Fx -= belt
            M += qz * (-belt)
        return Fx, Fz, M, hfx, hfz, back, belt

    def rhs(self, y, a_s):
        Fx, Fz, M = self.forces(y)[:3]
        p = self.p
        return (y[3], y[4], y[5], Fx / p["torso.mass"] - a_s, Fz / p["torso.mass"],
                M / p["torso.inertia"])

    def step(self, y, a_s, h, nsub):
        """RK4 over h in nsub equal substeps with a_s held; returns the new state (list)."""
        hs = h / nsub
        y = list(y)
        for _ in range(nsub):
            k1 = self.rhs(y, a_s)
            y2 = [a + 0.5 * hs * b for a, b in zip(y, k1)]
            k2 = self.rhs(y2, a_s)
            y3 = [a + 0.5 * hs * b for a, b in zip(y, k2)]
            k3 = self.rhs(y3, a_s)
            y4 = [a + hs * b for a, b in zip(y, k3)]
            k4 = self.rhs(y4, a_s)
            y = [a + hs / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(y, k1, k2, k3, k4)]
        return y

    def energy(self, y):
        """Relative kinetic + elastic energy, J."""
        p = self.p
        E = 0.5 * p["torso.mass"] * (y[3] ** 2 + y[4] ** 2) + 0.5 * p["torso.inertia"] * y[5] ** 2
        E += 0.5 * p["lumbar.k"] * y[2] ** 2
        px, pz = self._point(y, self.r_hip)[:2]
        E += 0.5 * p["hip.k"] * ((px - self.hip0[0]) ** 2 + (pz - self.hip0[1]) ** 2)
        px, pz = self._point(y, self.r_back)[:2]
        dlt = -((px - self.back0[0]) * self.n_back[0] + (pz - self.back0[1]) * self.n_back[1])
        if dlt > 0.0:
            E += 0.5 * p["back.k"] * dlt * dlt
        px = self._point(y, self.r_belt)[0]
        dlt = (px - self.belt0[0]) - p["belt.slack"]
        if dlt > 0.0:
            E += 0.5 * p["belt.k"] * dlt * dlt
        return E

    def t3(self, y, xs, vs):
        """T3 global (x, z, theta, vx, vz, omega)."""
        px, pz, vx, vz = self._point(y, self.r_t3)[:4]
        return px + xs, pz, y[2], vx + vs, vz, y[5]

    def contact(self, head, xs, vs):
        """Head-restraint force: (Fx, Fz, F, contact, gap, px, pz) for head = (x, z, θ, vx, vz, ω)."""
        p = self.p
        hx, hz, th, hvx, hvz, w = head
        qx, qz = _rot(th, p["hr.x"], p["hr.z"])
        px, pz = hx + qx, hz + qz
        pvx, pvz = hvx + w * qz, hvz - w * qx
        nx, nz = self.n_hr
        ux, uz = self.u_hr
        dx, dz = px - (self.hr_q0[0] + xs), pz - self.hr_q0[1]
        gap = dx * nx + dz * nz
        # s: position along the face from hr_q0; its top is hr.height above hr_q0 vertically
        s = dx * ux + dz * uz
        top = p["hr.height"] / uz if uz > 1e-9 else p["hr.height"]
        within = top - p["hr.length"] <= s <= top
        F = 0.0
        if gap < 0.0 and within:
            rate = -((pvx - vs) * nx + pvz * nz)
            F = max(0.0, p["hr.k"] * (-gap) + p["hr.c"] * rate)
        return F * nx, F * nz, F, 1.0 if F > 0.0 else 0.0, gap, px, pz


def check_parameters(p):
    for name, _u, _d, _desc, rule in PARAMS:
        v = p[name]
        if not math.isfinite(v):
            return f"parameter {name} = {v!r} is not finite"
        if rule == "pos" and not v > 0.0:
            return f"parameter {name} = {v!r} must be positive"
        if rule == "nonneg" and v < 0.0:
            return f"parameter {name} = {v!r} must be >= 0"
    if p["torso.cg_below_t3"] > p["torso.length"]:
        return "parameter torso.cg_below_t3 must not exceed torso.length (the CG lies above the hip)"
    if abs(p["recline"]) >= math.pi / 2 or abs(p["hr.angle"]) >= math.pi / 2:
        return "parameters recline and hr.angle must be within (-pi/2, pi/2) rad"
    return None


class Seat(_fmu.ShimReporting, Fmi2Slave):
    """Seat.fmu: torso on the seat (hip, seat back, shoulder belt) and head restraint."""

    author = "headneck project (crashsim)"
    description = ("Seat, restraint and head restraint: rigid upper torso coupled to the sled by "
                   "hip, compression-only seat back and tension-only shoulder belt; outputs T3 "
                   "kinematics for HeadNeck.fmu and the compression-only head-restraint force")
    license = "MIT"
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.2, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._connect_shim()
        self._p = {name: float(d) for name, _u, d, _desc, _r in PARAMS}
        self._u = {name: float(d) for name, _u, d, _desc in INPUTS}
        self._mode = "instantiated"
        self._t = 0.0
        self._model = None
        self._y = None
        self._xs = self._vs = 0.0
        self._work = 0.0
        self._acc = (0.0, 0.0, 0.0)
        self._out = {name: 0.0 for name, *_ in OUTPUTS}
        self._dirty = True
        C, V = Fmi2Causality, Fmi2Variability
        for name, _u, _d, desc, _r in PARAMS:
            self.register_variable(Real(
                name, causality=C.parameter, variability=V.fixed, description=desc,
                getter=(lambda n=name: self._p[n]), setter=(lambda v, n=name: self._set_param(n, v))),
                nested=False)
        for name, _u, _d, desc in INPUTS:
            self.register_variable(Real(
                name, causality=C.input, variability=V.continuous, description=desc,
                getter=(lambda n=name: self._u[n]), setter=(lambda v, n=name: self._set_input(n, v))),
                nested=False)
        for name, _u, desc, _ft in OUTPUTS:
            self.register_variable(Real(
                name, causality=C.output, variability=V.continuous, description=desc,
                getter=(lambda n=name: self._get_out(n))), nested=False)

    def _set_param(self, name, v):
        if self._mode in ("step", "terminated"):
            self._report(ERROR, f"parameter {name} is fixed: it cannot be set after initialization")
            return
        self._p[name] = float(v)

    def _set_input(self, name, v):
        v = float(v)
        if not math.isfinite(v):
            self._report(ERROR, f"input {name} = {v!r} at t={self._t!r} s is not finite; value rejected")
            return
        self._u[name] = v
        self._dirty = True

    def _get_out(self, name):
        if self._dirty and self._model is not None:
            self._update_contact()
        return self._out[name]

    # ---- outputs
    def _update_outputs(self):
        m, y = self._model, self._y
        x, z, th, vx, vz, w = m.t3(y, self._xs, self._vs)
        o = self._out
        o["torso.ax"], o["torso.az"], o["torso.alpha"] = self._acc
        o["torso.x"], o["torso.z"], o["torso.theta"] = x, z, th
        o["torso.vx"], o["torso.vz"], o["torso.omega"] = vx, vz, w
        o["cg.vx"], o["cg.vz"] = y[3] + self._vs, y[4]
        Fx, Fz, _M, hfx, hfz, back, belt = m.forces(y)
        o["torso.Fx"], o["torso.Fz"], o["hip.Fx"], o["hip.Fz"] = Fx, Fz, hfx, hfz
        o["back.force"], o["belt.force"] = back, belt
        o["seat.x"], o["seat.vx"] = self._xs, self._vs
        o["seat.energy"], o["seat.work"] = m.energy(y), self._work
        self._update_contact()

    def _update_contact(self):
        u = self._u
        head = (u["head.x"], u["head.z"], u["head.theta"], u["head.vx"], u["head.vz"], u["head.omega"])
        Fx, Fz, F, c, gap, px, pz = self._model.contact(head, self._xs, self._vs)
        o = self._out
        o["impact.Fx"], o["impact.Fz"], o["hr.force"], o["hr.contact"] = Fx, Fz, F, c
        o["hr.gap"], o["hr.px"], o["hr.pz"] = gap, px, pz
        self._dirty = False

    # ---- lifecycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if _fmu.start_time_ok(self, start_time):
            self._t = float(start_time)

    def enter_initialization_mode(self):
        self._mode = "initialization"

    def exit_initialization_mode(self):
        try:
            err = check_parameters(self._p)
            if err is not None:
                self._fail(f"initialization failed: {err}")
            else:
                self._model = SeatModel(dict(self._p))
                self._y = self._model.initial_state()
                self._xs = self._vs = self._work = 0.0
                self._acc = (0.0, 0.0, 0.0)
                self._update_outputs()
        except Exception as e:  # noqa: BLE001 - reported, never raised into pythonfmu
            self._unexpected("fmi2ExitInitializationMode: initialization failed", e)
        self._mode = "step"

    def terminate(self):
        self._mode = "terminated"

    def do_step(self, current_time, step_size):
        try:
            if self._fault is not None or self._model is None:
                self._report(ERROR, f"fmi2DoStep at t={current_time!r} refused: "
                                    f"{self._fault or 'not initialized'}")
                return False
            h = step_size
            why = _fmu.step_error(current_time, h, self._t)
            nsub = 0
            if why is None:
                nsub, why = _fmu.substeps(h, self._p["substep"])
            if why is not None:
                self._report(ERROR, why)
                return False
            m, a_s = self._model, self._u["sled.ax"]
            before = m.t3(self._y, self._xs, self._vs)
            cx0 = self._y[0]
            y = m.step(self._y, a_s, h, nsub)
            if not all(math.isfinite(v) for v in y) or abs(y[3]) + abs(y[4]) > 1e3:
                self._report(DISCARD, f"fmi2DoStep from t={current_time!r} s over {h!r} s "
                                      f"discarded: the torso state diverged; try a smaller substep")
                return False
            self._y = y
            self._work += -self._p["torso.mass"] * a_s * (y[0] - cx0)  # exact for a_s held
            self._xs += self._vs * h + 0.5 * a_s * h * h
            self._vs += a_s * h
            after = m.t3(self._y, self._xs, self._vs)
            self._acc = ((after[3] - before[3]) / h, (after[4] - before[4]) / h,
                         (after[5] - before[5]) / h)
            self._t = current_time + h
            self._update_outputs()
            return True
        except Exception as e:  # noqa: BLE001
            self._unexpected(f"fmi2DoStep at t={current_time!r}", e)
            return False

    # ---- FMU state: every internal (JSON-serialisable floats/lists/str)
    def _get_fmu_state(self):
        return {"p": dict(self._p), "u": dict(self._u), "mode": self._mode, "t": self._t,
                "y": None if self._y is None else list(self._y), "xs": self._xs, "vs": self._vs,
                "work": self._work, "acc": list(self._acc), "fault": self._fault}

    def _check_state(self, s):
        if set(s["p"]) != set(self._p) or set(s["u"]) != set(self._u):
            return "its parameters or inputs are not this FMU's"
        why = _fmu.finite_numbers([*s["p"].values(), *s["u"].values(), s["t"], s["xs"], s["vs"],
                                   s["work"], *s["acc"], *(s["y"] or ())], "a value")
        if why is None and s["y"] is not None:
            why = f"{len(s['y'])} state values, expected 6" if len(s["y"]) != 6 else \
                check_parameters(s["p"])
        return why

    def _set_fmu_state(self, s):
        if self._state_is_invalid(s, self._check_state):
            return
        try:
            self._p = {k: float(v) for k, v in s["p"].items()}
            self._u = {k: float(v) for k, v in s["u"].items()}
            self._mode, self._t, self._fault = s["mode"], float(s["t"]), s["fault"]
            self._xs, self._vs, self._work = float(s["xs"]), float(s["vs"]), float(s["work"])
            self._acc = tuple(float(v) for v in s["acc"])
            if s["y"] is None:
                self._y = None
                self._model = None
            else:
                if self._model is None or self._model.p != self._p:
                    self._model = SeatModel(dict(self._p))
                self._y = [float(v) for v in s["y"]]
                self._update_outputs()
        except Exception as e:  # noqa: BLE001
            self._unexpected("fmi2SetFMUstate", e)
