"""pythonfmu slave script of Sled.fmu: the sled acceleration pulse (built by build/build_crashsim_fmus.py).

The module name is unique (``sled_fmu``) and the script is self-contained (standard library only,
no helper package): pythonfmu FMUs share one interpreter and one ``sys.modules`` (pythonfmu #228),
so nothing here may clash with the HeadNeck or Seat FMU; and without numpy the FMU runs in a C
host with only the interpreter's standard library.

Frame and sign (docs/architecture.md): global inertial frame, x anterior. The inertial frame is
the one in which the sled is at rest before the pulse (for a frontal crash it moves with the
vehicle's pre-impact speed), so every pulse starts from rest and the outputs are the change of
velocity and the displacement from t = 0:

- a rear impact (struck from behind) pushes the sled forward: ``peak`` > 0 (+x);
- a frontal impact decelerates it: ``peak`` < 0 (the sled's velocity change is towards -x).

Pulse shapes (``shape``; t' = t - ``delay``, zero acceleration for t' < 0 and t' > duration):

=====  ==========  ===========================================================================
shape  name        a(t')
=====  ==========  ===========================================================================
0      half-sine   peak·sin(π t'/duration)
1      triangle    linear 0 -> peak at ``rise``, linear peak -> 0 at ``duration``
2      trapezoid   linear 0 -> peak over ``rise``, held, linear peak -> 0 over ``fall`` ending
                   at ``duration`` (``fall`` <= 0 means fall = rise)
3      table       linear interpolation of ``table_file`` (CSV: time s, acceleration m/s²; a
                   header row is allowed), times shifted by ``delay``, values times
                   ``table_scale``; zero before the first and after the last row
=====  ==========  ===========================================================================

Velocity and displacement are the exact integrals of that piecewise definition (no numerical
integration), so they are independent of the communication step. ``ax_mean`` is the mean
acceleration over the last communication step, (v(t) - v(t - h))/h: a zero-order-hold consumer
that integrates it over the same step (Gauss-Seidel) follows the sled's velocity exactly.

Statuses: invalid parameters are reported at fmi2ExitInitializationMode as fmi2Error with a
message naming the parameter (through the FMU's shim binary, see build/build_crashsim_fmus.py),
and the instance enters the FMI error state (sticky: stepping and outputs are refused). No
Python exception reaches pythonfmu (it would become fmi2Fatal).
"""
import ctypes as _ctypes

# pythonfmu 0.7.0 re-executes this file at every fmi2Instantiate with this module's dict as
# globals and then drops a borrowed reference to that dict (see fmu_src/headneck_fmu.py): each
# execution of this line takes the reference that pythonfmu will drop.
_ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))

import bisect  # noqa: E402
import csv  # noqa: E402
import io  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String  # noqa: E402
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

SHAPES = ("half-sine", "triangle", "trapezoid", "table")
G0 = 9.80665  # m/s² per g


# ------------------------------------------------------------------------------------------
# pulse (pure functions)
# ------------------------------------------------------------------------------------------
#: Largest table_file read (bytes): a pulse table of 100,000 rows is about 3 MB.
MAX_TABLE_BYTES = 16 * 1024 * 1024


def _table_text(path):
    """The text of table_file: at most MAX_TABLE_BYTES, strict UTF-8 (a bad byte is named by
    line and column); ValueError naming the file otherwise. (headneck.schema.read_text's rules;
    written again here because this FMU bundles no headneck: standard library only.)"""
    shown = _clip(path, 200)
    if os.path.isdir(path):
        raise ValueError(f"table_file {shown}: is a folder, not a CSV file")
    if not os.path.isfile(path):
        raise ValueError(f"table_file {shown}: no such file")
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_TABLE_BYTES + 1)
    except (OSError, ValueError) as e:
        raise ValueError(f"table_file {shown}: cannot read it ({getattr(e, 'strerror', None) or e})") from None
    if len(data) > MAX_TABLE_BYTES:
        raise ValueError(f"table_file {shown}: larger than the limit of {MAX_TABLE_BYTES:,} bytes")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise ValueError(f"table_file {shown}: line {line}, column {col}: not UTF-8 text "
                         f"(byte 0x{data[e.start]:02x})") from None


def _clip(x, n=80):
    r = repr(x)
    return r if len(r) <= n else r[:n - 4] + " ..."


def read_table(path):
    """(times, accelerations) from a CSV file; raises ValueError (one line naming the file and
    line) for anything else: missing, a folder, too large, not UTF-8, not CSV, not numbers."""
    text = _table_text(path)
    name = _clip(path, 200)
    ts, As = [], []
    header_allowed = True
    reader = csv.reader(io.StringIO(text, newline=""))
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as e:  # a field over csv's limit (131,072 characters), a NUL, ...
            raise ValueError(f"table_file {name}: line {reader.line_num}: not a CSV table "
                             f"({e})") from None
        i = reader.line_num
        cells = [c.strip() for c in row if c.strip()]
        if not cells or cells[0].startswith("#"):
            continue
        try:
            t, a = float(cells[0]), float(cells[1])
        except (ValueError, IndexError):
            if header_allowed:
                header_allowed = False
                continue  # one header row before the data
            raise ValueError(f"table_file {name}: row {i}: expected 'time,acceleration' "
                             f"numbers, got {_clip(row)}") from None
        if not (math.isfinite(t) and math.isfinite(a)):
            raise ValueError(f"table_file {name}: row {i}: non-finite value")
        header_allowed = False
        if ts and t < ts[-1]:
            raise ValueError(f"table_file {name}: row {i}: time {t} decreases")
        ts.append(t)
        As.append(a)
    if len(ts) < 2:
        raise ValueError(f"table_file {name}: needs at least two rows of time,acceleration")
    return ts, As


class Pulse:
    """Exact a(t), v(t), x(t) of a pulse, piecewise linear (or a half sine), from rest at t = 0."""

    def __init__(self, shape, peak, rise, duration, fall, delay, table=None, scale=1.0):
        self.shape = shape
        self.sine = shape == 0
        self.peak, self.duration, self.delay = peak, duration, delay
        if self.sine:
            return
        if shape == 1:
            pts = [(0.0, 0.0), (rise, peak), (duration, 0.0)]
        elif shape == 2:
            f = rise if fall <= 0.0 else fall
            pts = [(0.0, 0.0), (rise, peak), (duration - f, peak), (duration, 0.0)]
        else:
            ts, As = table
            pts = [(t, a * scale) for t, a in zip(ts, As)]
            # zero outside the table: drop to zero at its ends (a vertical step if non-zero)
            if pts[0][1] != 0.0:
                pts.insert(0, (pts[0][0], 0.0))
            if pts[-1][1] != 0.0:
                pts.append((pts[-1][0], 0.0))
        pts = [(t + delay, a) for t, a in pts]
        if pts[0][0] > 0.0:
            pts.insert(0, (0.0, 0.0))
        elif pts[0][0] < 0.0:  # a table starting before t = 0: start the integration at 0
            a0 = self._interp(pts, 0.0)
            pts = [(0.0, a0)] + [p for p in pts if p[0] > 0.0]
        self.t = [p[0] for p in pts]
        self.a = [p[1] for p in pts]
        # cumulative v, x at the breakpoints (exact for piecewise-linear a)
        self.v, self.x = [0.0], [0.0]
        for i in range(len(pts) - 1):
            h = self.t[i + 1] - self.t[i]
            s = (self.a[i + 1] - self.a[i]) / h if h > 0.0 else 0.0
            v0, x0, a0 = self.v[-1], self.x[-1], self.a[i]
            self.v.append(v0 + a0 * h + 0.5 * s * h * h)
            self.x.append(x0 + v0 * h + 0.5 * a0 * h * h + s * h ** 3 / 6.0)

    def finite(self):
        """True if a, v and x stay finite at every breakpoint and after the pulse (extreme
        peak/duration/table values can overflow the exact integrals)."""
        if self.sine:
            w = math.pi / self.duration
            return all(math.isfinite(v) for v in (self.peak / w, 2.0 * self.peak / w,
                                                    self.peak / w * self.duration))
        return all(math.isfinite(v) for v in (*self.a, *self.v, *self.x))

    @staticmethod
    def _interp(pts, t):
        for (t0, a0), (t1, a1) in zip(pts, pts[1:]):
            if t0 <= t <= t1:
                return a0 if t1 == t0 else a0 + (a1 - a0) * (t - t0) / (t1 - t0)
        return 0.0

    def __call__(self, t):
        """(a, v, x) at time t (s): m/s², m/s, m."""
        if self.sine:
            D, p = self.duration, self.peak
            tp = t - self.delay
            if tp <= 0.0:
                return 0.0, 0.0, 0.0
            w = math.pi / D
            if tp >= D:
                v_end = 2.0 * p / w
                return 0.0, v_end, p / w * D + v_end * (tp - D)
            return p * math.sin(w * tp), p / w * (1.0 - math.cos(w * tp)), p / w * (tp - math.sin(w * tp) / w)
        ts = self.t
        i = bisect.bisect_right(ts, t) - 1
        if i < 0:
            return 0.0, 0.0, 0.0
        if i >= len(ts) - 1:  # after the last breakpoint: a = 0, coasting
            tau = t - ts[-1]
            return 0.0, self.v[-1], self.x[-1] + self.v[-1] * tau
        h = ts[i + 1] - ts[i]
        s = (self.a[i + 1] - self.a[i]) / h if h > 0.0 else 0.0
        tau = t - ts[i]
        a0, v0, x0 = self.a[i], self.v[i], self.x[i]
        return (a0 + s * tau, v0 + a0 * tau + 0.5 * s * tau * tau,
                x0 + v0 * tau + 0.5 * a0 * tau * tau + s * tau ** 3 / 6.0)


def check_parameters(p, table_file):
    """An error message naming the first invalid parameter, or None."""
    shape = p["shape"]
    if shape not in (0, 1, 2, 3):
        return f"parameter shape = {shape!r}: must be 0 (half-sine), 1 (triangle), 2 (trapezoid) or 3 (table)"
    for k in ("peak", "rise", "duration", "fall", "delay", "table_scale"):
        if not math.isfinite(p[k]):
            return f"parameter {k} = {p[k]!r} is not finite"
    if p["delay"] < 0.0:
        return f"parameter delay = {p['delay']!r} s must be >= 0"
    if shape == 3:
        if not table_file:
            return "parameter table_file is empty but shape = 3 (table)"
        return None
    if not p["duration"] > 0.0:
        return f"parameter duration = {p['duration']!r} s must be positive"
    if shape in (1, 2) and not 0.0 < p["rise"] <= p["duration"]:
        return f"parameter rise = {p['rise']!r} s must be in (0, duration = {p['duration']!r} s]"
    if shape == 2:
        fall = p["rise"] if p["fall"] <= 0.0 else p["fall"]
        if p["rise"] + fall > p["duration"] * (1.0 + 1e-12):
            return (f"parameters rise + fall = {p['rise'] + fall!r} s exceed duration = "
                    f"{p['duration']!r} s (trapezoid)")
    return None


# ------------------------------------------------------------------------------------------
class Sled(_fmu.ShimReporting, Fmi2Slave):
    """Sled.fmu: sled acceleration pulse (half-sine, triangle, trapezoid or table); outputs
    acceleration, velocity change and displacement along x, global inertial frame, SI."""

    author = "headneck project (crashsim)"
    description = ("Sled acceleration pulse along x (global inertial frame, sled at rest before "
                   "the pulse): half-sine, triangle, trapezoid or tabulated CSV; exact velocity "
                   "and displacement")
    license = "MIT"
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.2, step_size=1e-3)

    PARAMS = (  # name, unit, default, description
        ("peak", "m/s2", -15.0 * G0, "Peak acceleration along x, signed: > 0 rear impact (sled "
                                      "pushed forward), < 0 frontal (sled decelerated)"),
        ("rise", "s", 0.02, "Rise time to the peak (triangle, trapezoid)"),
        ("duration", "s", 0.1, "Pulse duration from onset to zero acceleration"),
        ("fall", "s", 0.0, "Fall time from the peak to zero (trapezoid; <= 0 means = rise)"),
        ("delay", "s", 0.0, "Onset time of the pulse"),
        ("table_scale", "1", 1.0, "Factor on the tabulated accelerations (shape 3)"),
    )
    OUTPUTS = (
        ("ax", "m/s2", "Sled acceleration along x at the current time"),
        ("ax_mean", "m/s2", "Sled acceleration along x averaged over the last communication "
                            "step (v(t) - v(t-h))/h; equals ax at initialization"),
        ("vx", "m/s", "Sled velocity along x (change from rest)"),
        ("x", "m", "Sled displacement along x from its position at t = 0"),
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._connect_shim()
        self._p = {name: float(default) for name, _, default, _ in self.PARAMS}
        self._p["shape"] = 1
        self._table_file = ""
        self._mode = "instantiated"
        self._t = 0.0
        self._out = [0.0, 0.0, 0.0, 0.0]
        self._pulse = None
        C, V = Fmi2Causality, Fmi2Variability
        self.register_variable(Integer(
            "shape", causality=C.parameter, variability=V.fixed,
            description="Pulse shape: 0 half-sine, 1 triangle, 2 trapezoid, 3 table (table_file)",
            getter=lambda: self._p["shape"], setter=lambda v: self._set_param("shape", int(v))))
        for name, _unit, _d, desc in self.PARAMS:
            self.register_variable(Real(
                name, causality=C.parameter, variability=V.fixed, description=desc,
                getter=(lambda n=name: self._p[n]),
                setter=(lambda v, n=name: self._set_param(n, float(v)))))
        self.register_variable(String(
            "table_file", causality=C.parameter, variability=V.fixed,
            description="CSV file of the tabulated pulse (time s, acceleration m/s2) for shape 3; "
                        "a relative path is taken from the current directory",
            getter=lambda: self._table_file, setter=self._set_table_file))
        for j, (name, _unit, desc) in enumerate(self.OUTPUTS):
            self.register_variable(Real(name, causality=C.output, variability=V.continuous,
                                        description=desc, getter=(lambda j=j: self._out[j])))

    def _set_param(self, name, value):
        if self._mode in ("step", "terminated"):
            self._report(ERROR, f"parameter {name} is fixed: it cannot be set after initialization")
            return
        self._p[name] = value

    def _set_table_file(self, value):
        if self._mode in ("step", "terminated"):
            self._report(ERROR, "parameter table_file is fixed: it cannot be set after initialization")
            return
        self._table_file = str(value)

    # ---- lifecycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if _fmu.start_time_ok(self, start_time):
            self._t = float(start_time)

    def enter_initialization_mode(self):
        self._mode = "initialization"

    def exit_initialization_mode(self):
        try:
            err = check_parameters(self._p, self._table_file)
            table = None
            if err is None and self._p["shape"] == 3:
                try:
                    table = read_table(self._table_file)
                except (ValueError, OSError) as e:
                    err = str(e)
            if err is not None:
                self._fail(f"initialization failed: {err}")
            else:
                p = self._p
                self._pulse = Pulse(p["shape"], p["peak"], p["rise"], p["duration"], p["fall"],
                                    p["delay"], table, p["table_scale"])
                a, v, x = self._pulse(self._t)
                if not self._pulse.finite():
                    self._pulse = None
                    self._fail(f"initialization failed: parameters peak = {p['peak']!r} m/s2, "
                               f"duration = {p['duration']!r} s, rise = {p['rise']!r} s"
                               f"{', table_scale = ' + repr(p['table_scale']) if p['shape'] == 3 else ''}"
                               " give a non-finite sled velocity or displacement")
                elif not all(math.isfinite(u) for u in (a, v, x)):
                    self._pulse = None
                    self._fail(f"initialization failed: at startTime = {self._t!r} s the sled "
                               "displacement is not finite (a start time too large)")
                else:
                    self._out = [a, a, v, x]
        except Exception as e:  # noqa: BLE001 - reported, never raised into pythonfmu
            self._unexpected("fmi2ExitInitializationMode: initialization failed", e)
        self._mode = "step"

    def terminate(self):
        self._mode = "terminated"

    def do_step(self, current_time, step_size):
        try:
            if self._fault is not None or self._pulse is None:
                self._report(ERROR, f"fmi2DoStep at t={current_time!r} refused: "
                                    f"{self._fault or 'not initialized'}")
                return False
            why = _fmu.step_error(current_time, step_size, self._t)
            if why is not None:
                self._report(ERROR, why)
                return False
            t1 = current_time + step_size
            v0 = self._pulse(current_time)[1]
            a, v, x = self._pulse(t1)
            out = [a, (v - v0) / step_size, v, x]
            if not all(math.isfinite(u) for u in out):  # x after coasting for ~1e300 s
                bad = [n for (n, _u, _d), u in zip(self.OUTPUTS, out) if not math.isfinite(u)]
                self._report(ERROR, f"fmi2DoStep at t={current_time!r} over {step_size!r} s "
                                    f"refused: output {bad[0]} would not be finite at t={t1!r} s")
                return False
            self._out = out
            self._t = t1
            return True
        except Exception as e:  # noqa: BLE001
            self._unexpected(f"fmi2DoStep at t={current_time!r}", e)
            return False

    # ---- FMU state (every internal, JSON-serialisable)
    def _get_fmu_state(self):
        return {"p": dict(self._p), "table_file": self._table_file, "mode": self._mode,
                "t": self._t, "out": list(self._out), "fault": self._fault}

    def _check_state(self, state):
        p = state["p"]
        if set(p) != set(self._p):
            return f"parameters {sorted(p)[:8]} are not this FMU's"
        # parameters as set (a NaN one is refused at initialization, not when set)
        why = _fmu.finite_numbers([state["t"], *state["out"]], "the time or the outputs")
        if why is None and len(state["out"]) != len(self.OUTPUTS):
            why = f"{len(state['out'])} outputs, expected {len(self.OUTPUTS)}"
        if why is None and not isinstance(state["table_file"], str):
            why = "table_file is not a string"
        if why is None and state["mode"] in ("step", "terminated") and state["fault"] is None:
            pp = dict(p, shape=int(p["shape"]))
            why = check_parameters(pp, state["table_file"])
        return why

    def _set_fmu_state(self, state):
        if self._state_is_invalid(state, self._check_state):
            return
        try:
            self._p = dict(state["p"])
            self._p["shape"] = int(self._p["shape"])
            self._table_file = state["table_file"]
            self._mode = state["mode"]
            self._t = float(state["t"])
            self._out = [float(v) for v in state["out"]]
            self._fault = state["fault"]
            self._pulse = None
            if self._mode in ("step", "terminated") and self._fault is None:
                p = self._p
                table = read_table(self._table_file) if p["shape"] == 3 else None
                self._pulse = Pulse(p["shape"], p["peak"], p["rise"], p["duration"], p["fall"],
                                    p["delay"], table, p["table_scale"])
        except Exception as e:  # noqa: BLE001
            self._unexpected("fmi2SetFMUstate", e)
