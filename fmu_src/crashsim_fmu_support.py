"""Support module of the crashsim slaves Sled.fmu and Seat.fmu (fmu_src/sled_fmu.py, seat_fmu.py).

Standard library only (plus pythonfmu's bundled package), so the FMUs run in a C host with only
the interpreter's standard library. It holds what both slaves share:

* the FMI 2.0 status codes (defined here once) and their pythonfmu enum;
* status and fault reporting to the FMU's binary (build/fmu_shim.c, exported with the
  ``crashsim_fmu_`` prefix): ``report_status`` makes the shim return fmi2Error/fmi2Warning
  (pythonfmu alone has only OK, Discard and Fatal); ``report_fault`` puts the instance in the
  error state (a failed initialization, an unexpected exception). The FMI 2.0 state machine
  itself is enforced by the shim, for all three FMUs of the project;
* the checks of fmi2DoStep's arguments and the bound on substeps per step;
* state (de)serialisation that never raises into pythonfmu (an exception there is fmi2Fatal).

Loading: each slave script loads the copy bundled next to it under a module name unique to that
file (``load`` below is copied into the scripts): pythonfmu FMUs share one interpreter and one
``sys.modules`` (pythonfmu #228), so Sled.fmu and Seat.fmu from different builds never share
this module.
"""
import ctypes
import json
import math
import os
import sys
import traceback

from pythonfmu import Boolean, Fmi2Causality, Integer, Real, String
from pythonfmu.enums import Fmi2Status

# FMI 2.0 status codes (fmi2Status)
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
STATUS = {OK: Fmi2Status.ok, WARNING: Fmi2Status.warning, DISCARD: Fmi2Status.discard,
          ERROR: Fmi2Status.error, FATAL: Fmi2Status.fatal}

# At most this many internal substeps in one fmi2DoStep (communicationStepSize / substep): a
# larger step is refused with fmi2Error instead of computing for minutes (documented).
MAX_SUBSTEPS = 100_000

#: The slaves' modes (what an FMU state may hold).
MODES = ("instantiated", "initialization", "step", "terminated")


def finite_numbers(values, what):
    """Why ``values`` (an iterable of numbers) are not all finite numbers, or None."""
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return f"{what} holds {str(v)[:40]!r}, not a finite number"
    return None


PREFIX = "crashsim_fmu_"  # the shim's exported helper names in Sled.fmu and Seat.fmu
_SHIMS = {}
_MESSAGE_FNS = {}


class _Shim:
    """The shim's helper functions (those the binary exports), or no-ops without the shim."""

    def __init__(self, lib):
        self.status = self.fault = self.message = None
        if lib is None:
            return
        try:
            self.status = getattr(lib, PREFIX + "report_status")
            self.status.argtypes, self.status.restype = [ctypes.c_int], None
            self.message = getattr(lib, PREFIX + "report_message")
            self.message.argtypes, self.message.restype = [ctypes.c_int, ctypes.c_char_p], None
            self.fault = getattr(lib, PREFIX + "report_fault")
            self.fault.argtypes, self.fault.restype = [], None
        except AttributeError:  # an older shim: what it has
            pass


def shim(resources, model_identifier):
    """The shim of the FMU extracted around ``resources`` (only if the host loaded it)."""
    if not resources:
        return _Shim(None)
    key = (os.path.normpath(resources), model_identifier)
    if key not in _SHIMS:
        lib = None
        path = os.path.normpath(os.path.join(resources, os.pardir, "binaries", "linux64",
                                             model_identifier + ".so"))
        if sys.platform.startswith("linux") and os.path.isfile(path):
            try:  # RTLD_NOLOAD: only the very binary the host has loaded
                lib = ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_LAZY)
            except OSError:
                lib = None
        _SHIMS[key] = _Shim(lib)
        if _SHIMS[key].message is not None:
            _MESSAGE_FNS[key] = _SHIMS[key].message
    return _SHIMS[key]


def report_static(status, msg):
    """Report from code without an instance (pythonfmu calls the state (de)serialisation on the
    class): the shim logs the message on the instance whose call is in progress."""
    for fn in _MESSAGE_FNS.values():
        fn(status, msg.encode("utf-8", "replace"))


def where(exc):
    """' (file.py:line)' of the innermost frame of an exception."""
    tb = traceback.extract_tb(exc.__traceback__)
    return f" ({os.path.basename(tb[-1].filename)}:{tb[-1].lineno})" if tb else ""


def start_time_ok(slave, start_time):
    """True for a finite fmi2SetupExperiment startTime; else fmi2Error naming it (not stored)."""
    if isinstance(start_time, (int, float)) and math.isfinite(start_time):
        return True
    slave._report(ERROR, f"fmi2SetupExperiment: startTime {start_time!r} is not finite")
    return False


def step_error(t, h, t_now):
    """Why fmi2DoStep(t, h) is refused at FMU time t_now, or None."""
    if not (math.isfinite(h) and h > 0.0):
        return f"fmi2DoStep at t={t!r}: communicationStepSize {h!r} s must be positive and finite"
    if not math.isfinite(t) or abs(t - t_now) > 1e-9 * max(1.0, abs(t)):
        return (f"fmi2DoStep: currentCommunicationPoint {t!r} s does not match the FMU time "
                f"{t_now!r} s")
    if not math.isfinite(t + h):
        return (f"fmi2DoStep at t={t!r}: currentCommunicationPoint + communicationStepSize "
                f"({h!r} s) is not a finite time")
    return None


def substeps(h, substep):
    """(number of substeps of at most ``substep`` for a step h, None) or (0, why refused)."""
    n = h / substep
    if not n <= MAX_SUBSTEPS:
        return 0, (f"fmi2DoStep: communicationStepSize {h!r} s is {n:.3g} substeps of {substep!r} "
                   f"s, more than the {MAX_SUBSTEPS} allowed in one step; use smaller "
                   f"communication steps")
    return max(1, math.ceil(n - 1e-9)), None


class ShimReporting:
    """Mixin of the crashsim slaves (before Fmi2Slave in the bases): status plumbing and safe
    state (de)serialisation. No method lets an exception reach pythonfmu."""

    def _connect_shim(self):
        self._shim = shim(self.resources, self.__class__.__name__)
        self._fault = None

    def _report(self, status, msg):
        """Log msg and make the current call return (at least) status."""
        self.log(msg, STATUS.get(status, Fmi2Status.error))
        if self._shim.status is not None:
            self._shim.status(status)

    def _fail(self, msg):
        """The model cannot be used any more: fmi2Error, and the shim enters the error state."""
        self._fault = msg
        self._report(ERROR, msg)
        if self._shim.fault is not None:
            self._shim.fault()

    def _unexpected(self, where_, exc):
        self._fail(f"{where_}: unexpected {type(exc).__name__}: {exc}{where(exc)}")

    # ---- getters and setters: pythonfmu's raise (KeyError, TypeError) on an unknown value
    # reference, a variable of another type or an output set, which would be fmi2Fatal.
    def _variable(self, call, vr, kind, setting=False):
        var = self.vars.get(vr)
        if var is None:
            why = f"valueReference {vr} does not exist"
        elif not isinstance(var, kind):
            why = f"valueReference {vr} ({var.name}) is not a {kind.__name__}"
        elif setting and (var.setter is None or var.causality == Fmi2Causality.output):
            why = f"valueReference {vr} ({var.name}) is an output: it cannot be set"
        else:
            return var
        self._report(ERROR, f"{call}: {why}")
        return None

    def _get(self, call, vrs, kind, conv, default):
        # a master asks for the same list every step: its getters are looked up and checked once
        cache = self.__dict__.setdefault("_getters", {})
        key = (kind, tuple(vrs))
        getters = cache.get(key)
        if getters is not None and self._fault is None:
            try:
                return [conv(g()) for g in getters]
            except Exception as e:  # noqa: BLE001
                self._unexpected(call, e)
                return [default] * len(vrs)
        out = []
        try:
            undefined = False
            for vr in vrs:
                var = self._variable(call, vr, kind)
                if var is not None and self._fault is not None and \
                        var.causality == Fmi2Causality.output:
                    var, undefined = None, True  # never report outputs of a failed model
                out.append(default if var is None else conv(var.getter()))
            if undefined:
                self._report(ERROR, f"{call}: the outputs are undefined: {self._fault}")
            elif self._fault is None and len(cache) < 64 and \
                    all(isinstance(self.vars.get(vr), kind) for vr in vrs):
                cache[key] = tuple(self.vars[vr].getter for vr in vrs)
        except Exception as e:  # noqa: BLE001
            self._unexpected(call, e)
            out += [default] * (len(vrs) - len(out))
        return out

    def _set(self, call, vrs, values, kind, conv):
        try:
            for vr, value in zip(vrs, values):
                var = self._variable(call, vr, kind, setting=True)
                if var is not None:
                    var.setter(conv(value))
        except Exception as e:  # noqa: BLE001
            self._unexpected(call, e)

    def get_real(self, vrs):
        return self._get("fmi2GetReal", vrs, Real, float, math.nan)

    def get_integer(self, vrs):
        return self._get("fmi2GetInteger", vrs, Integer, int, 0)

    def get_boolean(self, vrs):
        return self._get("fmi2GetBoolean", vrs, Boolean, bool, False)

    def get_string(self, vrs):
        return self._get("fmi2GetString", vrs, String, str, "")

    def set_real(self, vrs, values):
        self._set("fmi2SetReal", vrs, values, Real, float)

    def set_integer(self, vrs, values):
        self._set("fmi2SetInteger", vrs, values, Integer, int)

    def set_boolean(self, vrs, values):
        self._set("fmi2SetBoolean", vrs, values, Boolean, bool)

    def set_string(self, vrs, values):
        self._set("fmi2SetString", vrs, values, String, str)

    @staticmethod
    def _fmu_state_to_bytes(state):
        try:
            return json.dumps(state).encode("utf-8")
        except Exception as e:  # noqa: BLE001
            report_static(ERROR, f"fmi2SerializeFMUstate: {type(e).__name__}: {e}")
            return b'{"invalid": "serialization failed"}'

    @staticmethod
    def _fmu_state_from_bytes(data):
        try:
            state = json.loads(bytes(data).decode("utf-8"))
            if not isinstance(state, dict) or "mode" not in state:
                raise ValueError("not a state this FMU wrote")
            return state
        except Exception as e:  # noqa: BLE001 - RecursionError, UnicodeDecodeError, ...
            msg = f"fmi2DeSerializeFMUstate: not a serialized state of this FMU ({type(e).__name__}: {e})"
            report_static(ERROR, msg)
            return {"invalid": msg}

    def _state_is_invalid(self, state, check=None):
        """True (and fmi2Error, nothing changed) for a state this FMU did not write, or whose
        values this FMU would not accept (``check(state)``: why not, or None; a serialized
        state is bytes from the host, checked like the values it holds)."""
        why = None
        if not (isinstance(state, dict) and "invalid" not in state and "mode" in state):
            why = state.get("invalid") if isinstance(state, dict) else "not a state of this FMU"
        elif state["mode"] not in MODES:
            why = f"mode {str(state['mode'])[:40]!r} is not one of {', '.join(MODES)}"
        elif check is not None:
            try:
                why = check(state)
            except Exception as e:  # noqa: BLE001 - a missing key, a value of the wrong type
                why = f"malformed ({type(e).__name__}: {str(e)[:80]})"
        if why is None:
            return False
        self._report(ERROR, f"fmi2SetFMUstate: invalid state: {why}; nothing restored")
        return True
