"""A fixed-step co-simulation master on fmpy's low-level FMI 2.0 API.

Time is computed as t_n = t0 + n·h (never accumulated). Two algorithms:

``gauss-seidel`` (default)
    The components step in dependency order within each communication step: a component's
    inputs are set from the outputs its sources already have at t_{n+1} when they come earlier
    in the order (no delay along a feed-forward chain such as Sled -> Seat -> HeadNeck).
    Outputs with *direct feedthrough* (ModelStructure/Outputs dependencies naming inputs; an
    absent attribute means "depends on every input", FMI 2.0 section 2.2.8) are evaluated once
    per communication point, after every component has reached it, from inputs at that same
    point ("refresh"). A consumer of such an output holds that value over the next step. This is
    the documented one-step delay that breaks the head <-> head-restraint loop: HeadNeck
    integrates [t_n, t_{n+1}] with the restraint force F(t_n), computed from the head state and
    the restraint position at t_n. With ``loop="iterate"`` the step is instead repeated with
    get/set FMU state: the components from the first consumer of a feedthrough value onwards are
    rolled back to t_n and re-stepped with the feedthrough values held at the trapezoidal mean
    (y(t_n) + y(t_{n+1}))/2 of the latest estimate, until they change by less than
    ``iter_tol`` (relative, with an absolute floor of 1e-6) or ``max_iter`` passes.
``jacobi``
    Every component steps from t_n with inputs from the outputs read after the previous step,
    then all outputs are read (what fmpy.ssp.simulate_ssp and libcosim's fixed-step algorithm do;
    every coupling gets a one-step delay).

Initial connections (``System.initial``): a parameter of one component set from a value of another
in its Initialization Mode (FMI 2.0 lets a master read the InitialUnknowns there), e.g. the seat's
geometry from HeadNeck.fmu's initial posture. Their sources enter Initialization Mode first;
their destinations' parameters are set while those are still Instantiated. The values taken
are in ``stats["initial"]``.

Master inputs (``Signal``): tabulated time series set on FMU inputs at every communication point
(linear interpolation at t_n, held over the step), e.g. the NBDL T1 drive of HeadNeck.

FMU errors: any FMI call that returns fmi2Discard, fmi2Error or fmi2Fatal stops the run with a
one-line message naming the instance, the FMI function and the time, plus the FMU's last logged
message; the rows recorded until then are kept (``Result.error`` and ``Result.error_time``;
the record is headneck's one result type, :class:`headneck.analysis.report.Result`).
"""
from __future__ import annotations

import collections
import math
import os
import shutil
import tempfile
import time as _time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from headneck.analysis.report import Result

ALGORITHMS = ("gauss-seidel", "jacobi")
LOOP_MODES = ("delay", "iterate")
_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]


class MasterError(Exception):
    """A failed FMI call (instance, function, time) or an invalid system."""

    def __init__(self, message: str, instance: str | None = None, function: str | None = None,
                 time: float | None = None):
        super().__init__(message)
        self.instance, self.function, self.time = instance, function, time


@dataclass
class Component:
    """An FMU instance: its name, the FMU file and parameter/start values (name -> value)."""
    name: str
    fmu: str
    parameters: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    src: str
    src_var: str
    dst: str
    dst_var: str


@dataclass
class Signal:
    """A tabulated master input: dst.dst_var = interp(t, time, values) at each t_n."""
    dst: str
    dst_var: str
    time: np.ndarray
    values: np.ndarray
    unit: str = ""


@dataclass
class System:
    """Components, their connections (outputs to inputs, every step), master inputs and initial
    connections (``initial``: src.src_var read in src's Initialization Mode sets the parameter
    dst.dst_var before dst is initialised)."""
    components: list[Component]
    connections: list[Connection]
    start: float = 0.0
    stop: float = 0.1
    step: float = 1e-3
    signals: list[Signal] = field(default_factory=list)
    initial: list[Connection] = field(default_factory=list)

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)


# ----------------------------------------------------------------------------------------------
_MD_CACHE: dict[tuple, Any] = {}


def model_description(fmu: str):
    """fmpy's model description of an FMU file, parsed once per file version in a process (the
    scenario check, the master and the SSP writer all read it; read-only)."""
    from fmpy import read_model_description
    st = os.stat(fmu)
    key = (os.path.abspath(fmu), st.st_mtime_ns, st.st_size)
    md = _MD_CACHE.get(key)
    if md is None:
        md = _MD_CACHE[key] = read_model_description(fmu, validate=False)
    return md


class _Instance:
    """One instantiated FMU with its value references, feedthrough and recorded variables."""

    def __init__(self, comp: Component, workdir: str, call_logger=None):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave
        self.name = comp.name
        self.comp = comp
        self.messages: collections.deque = collections.deque(maxlen=8)
        if not (os.path.isfile(comp.fmu) or os.path.isdir(comp.fmu)):
            raise MasterError(f"{comp.name}: FMU file {comp.fmu} not found (run `make fmu`)",
                              comp.name, "load")
        try:
            self.md = model_description(comp.fmu)
        except Exception as e:  # noqa: BLE001
            raise MasterError(f"{comp.name}: cannot read {comp.fmu}: {e}", comp.name, "load") from None
        if self.md.coSimulation is None:
            raise MasterError(f"{comp.name}: {comp.fmu} is not a co-simulation FMU", comp.name, "load")
        # an extracted FMU (a folder, e.g. crashsim.sweep's per-process copy) is used in place
        self.unzipdir = comp.fmu if os.path.isdir(comp.fmu) else \
            extract(comp.fmu, unzipdir=os.path.join(workdir, comp.name))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=comp.name, fmiCallLogger=call_logger)
        self.can_state = bool(self.md.coSimulation.canGetAndSetFMUstate)
        outs = [v for v in self.md.modelVariables if v.causality == "output"
                and v.type in ("Real", "Integer", "Boolean", "Enumeration")]
        self.out_names = [v.name for v in outs]
        self.out_index = {n: i for i, n in enumerate(self.out_names)}
        self.out_real_vrs = [v.valueReference for v in outs if v.type == "Real"]
        self.out_real_pos = [i for i, v in enumerate(outs) if v.type == "Real"]
        self.out_other = [(i, v) for i, v in enumerate(outs) if v.type != "Real"]
        self.out_units = [v.unit or (v.declaredType.unit if v.declaredType is not None else "") or ""
                          for v in outs]
        inputs = [v for v in self.md.modelVariables if v.causality == "input"]
        self.in_names = [v.name for v in inputs]
        # feedthrough: output name -> set of input names it depends on directly
        self.feedthrough: dict[str, set[str]] = {}
        in_set = set(self.in_names)
        for u in self.md.outputs:
            name = u.variable.name
            if u.dependencies is None:
                deps = set(in_set)  # FMI 2.0: no attribute = depends on all knowns
            else:
                deps = {d.name for d in u.dependencies if d.name in in_set}
            if deps:
                self.feedthrough[name] = deps
        self.y = np.zeros(len(self.out_names))
        # direct calls into the FMU's binary for the per-step exchange (see _raw); not with a
        # call logger, which must see every call through fmpy
        self._raw_ok = call_logger is None
        self._raw = None
        self._in_key = None

    # ---- the per-step calls without fmpy's wrappers
    def _raw_calls(self):
        """(component, fmi2GetReal, fmi2SetReal, fmi2DoStep, output vr array, output buffer and
        its numpy view) of the instantiated FMU: fmpy builds ctypes arrays and checks statuses in
        Python on every call (about 0.1 ms a call here); these are the same C functions, with
        the value-reference arrays built once. Statuses are checked as fmpy checks them."""
        if self._raw is None:
            import ctypes
            from fmpy.fmi2 import fmi2Real, fmi2ValueReference
            dll = self.fmu.dll
            n = len(self.out_real_vrs)
            vr = (fmi2ValueReference * n)(*self.out_real_vrs)
            buf = (fmi2Real * n)()
            view = np.ctypeslib.as_array(buf) if n else np.zeros(0)
            pos = self.out_real_pos
            contiguous = pos == list(range(len(pos)))
            self._raw = (self.fmu.component, dll.fmi2GetReal, dll.fmi2SetReal, dll.fmi2DoStep, vr,
                         buf, view, n, contiguous, ctypes)
        return self._raw

    def _status(self, function: str, t: float | None, st: int) -> None:
        if st > 1:  # fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending: as fmpy raises them
            raise MasterError(self._msg(function, t, _STATUS[st] if 0 <= st < 6 else str(st)),
                              self.name, function, t)

    def do_step(self, t: float, h: float) -> None:
        """fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)."""
        if not self._raw_ok:
            self.call("fmi2DoStep", t, self.fmu.doStep, t, h)
            return
        comp, _, _, do_step, *_ = self._raw_calls()
        self._status("fmi2DoStep", t, do_step(comp, t, h, 1))

    def set_reals(self, t: float | None, vrs: list, vals: list) -> None:
        """fmi2SetReal of the values vals (floats) of vrs."""
        if not self._raw_ok:
            self.call("fmi2SetReal", t, self.fmu.setReal, vrs, vals)
            return
        comp, _, set_real, *_, ctypes = self._raw_calls()
        if self._in_key != vrs:
            from fmpy.fmi2 import fmi2Real, fmi2ValueReference
            self._in_key = list(vrs)
            self._in_vr = (fmi2ValueReference * len(vrs))(*vrs)
            self._in_type = fmi2Real * len(vrs)
        self._status("fmi2SetReal", t, set_real(comp, self._in_vr, len(vrs), self._in_type(*vals)))

    # ---- calls with one-line errors
    def call(self, function: str, t: float | None, fn: Callable, *args):
        from fmpy.fmi1 import FMICallException
        try:
            return fn(*args)
        except FMICallException as e:
            raise MasterError(self._msg(function, t, _STATUS[e.status] if 0 <= e.status < 6 else
                                        str(e.status)), self.name, function, t) from None
        except Exception as e:  # noqa: BLE001 - e.g. "Failed to instantiate model"
            raise MasterError(self._msg(function, t, f"{type(e).__name__}: {e}"), self.name,
                              function, t) from None

    def _msg(self, function: str, t: float | None, what: str) -> str:
        last = ""
        for status, text in reversed(self.messages):
            if status >= 1:
                last = text
                break
        if not last and self.messages:
            last = self.messages[-1][1]
        at = "" if t is None else f" at t = {t:.6g} s"
        tail = f": {' '.join(last.split())}" if last else ""
        return f"{self.name}: {function} failed{at} ({what}){tail}"

    def log(self, status: int, text: str) -> None:
        self.messages.append((status, text))

    def set_value(self, name: str, value: Any, function: str) -> None:
        v = self.vars.get(name)
        if v is None:
            valid = ", ".join(n for n, x in self.vars.items() if x.causality in ("parameter", "input"))
            raise MasterError(f"{self.name}: no variable {name!r} in {os.path.basename(self.comp.fmu)}; "
                              f"parameters and inputs: {valid}", self.name, function)
        vr = [v.valueReference]
        if v.type == "Real":
            self.call("fmi2SetReal", None, self.fmu.setReal, vr, [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.call("fmi2SetInteger", None, self.fmu.setInteger, vr, [int(value)])
        elif v.type == "Boolean":
            self.call("fmi2SetBoolean", None, self.fmu.setBoolean, vr, [bool(value)])
        elif v.type == "String":
            self.call("fmi2SetString", None, self.fmu.setString, vr, [str(value)])
        else:
            raise MasterError(f"{self.name}: variable {name!r} has unsupported type {v.type}",
                              self.name, function)

    def read_outputs(self, t: float) -> None:
        if self.out_real_vrs and self._raw_ok:
            comp, get_real, _, _, vr, buf, view, n, contiguous, _ = self._raw_calls()
            self._status("fmi2GetReal", t, get_real(comp, vr, n, buf))
            if contiguous:
                self.y[:n] = view
            else:
                self.y[self.out_real_pos] = view
        elif self.out_real_vrs:
            vals = self.call("fmi2GetReal", t, self.fmu.getReal, self.out_real_vrs)
            self.y[self.out_real_pos] = vals
        for i, v in self.out_other:
            if v.type == "Boolean":
                self.y[i] = float(self.call("fmi2GetBoolean", t, self.fmu.getBoolean, [v.valueReference])[0])
            else:
                self.y[i] = float(self.call("fmi2GetInteger", t, self.fmu.getInteger, [v.valueReference])[0])


_KEEP: list = []


def _make_callbacks(inst_by_name: dict[str, _Instance]):
    from fmpy.fmi1 import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

    def logger(env, instance_name, status, category, message):
        name = instance_name.decode("utf-8", "replace") if instance_name else ""
        text = message.decode("utf-8", "replace").replace("%%", "%") if message else ""
        inst = inst_by_name.get(name)
        if inst is not None:
            inst.log(int(status), text)

    # No fmpy.logging.addLoggerProxy: its native proxy keeps the logger in one process-wide
    # slot, so a proxied callback that is later freed crashes the next FMU that logs through
    # any proxied callbacks (fmpy's defaults included). The messages therefore arrive as the
    # FMU's format string: the FMUs of this project send plain text, with '%' escaped as '%%'.
    # The callbacks are also kept alive for the whole process (_KEEP), in case an FMU holds on
    # to them after fmi2FreeInstance.
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    _KEEP.append((cb, logger))
    return cb, logger


# ----------------------------------------------------------------------------------------------
class Master:
    """Runs a :class:`System`. See the module docstring for the algorithms."""

    def __init__(self, system: System, algorithm: str = "gauss-seidel", loop: str = "delay",
                 iter_tol: float = 1e-4, max_iter: int = 20, record_inputs: bool = True,
                 workdir: str | None = None):
        if algorithm not in ALGORITHMS:
            raise MasterError(f"unknown algorithm {algorithm!r}; valid: {', '.join(ALGORITHMS)}")
        if loop not in LOOP_MODES:
            raise MasterError(f"unknown loop mode {loop!r}; valid: {', '.join(LOOP_MODES)}")
        if loop == "iterate" and algorithm != "gauss-seidel":
            raise MasterError("loop = 'iterate' needs algorithm = 'gauss-seidel'")
        h = float(system.step)
        if not (math.isfinite(h) and h > 0.0):
            raise MasterError(f"communication step {system.step!r} s must be positive")
        n = int(round((system.stop - system.start) / h))
        if n < 1 or abs(n * h - (system.stop - system.start)) > 1e-9 * max(1.0, abs(system.stop)):
            raise MasterError(f"the duration {system.stop - system.start!r} s is not a whole number "
                              f"of communication steps of {h!r} s")
        names = [c.name for c in system.components]
        if len(set(names)) != len(names):
            raise MasterError(f"component names are not unique: {names}")
        for c in [*system.connections, *system.initial]:
            for comp in (c.src, c.dst):
                if comp not in names:
                    raise MasterError(f"connection {c.src}.{c.src_var} -> {c.dst}.{c.dst_var}: no "
                                      f"component {comp!r}; components: {', '.join(names)}")
        both = {c.src for c in system.initial} & {c.dst for c in system.initial}
        if both:
            raise MasterError(f"initial connections: {sorted(both)[0]} is both a source and a "
                              "destination (chains of initial connections are not supported)")
        self.system, self.algorithm, self.loop = system, algorithm, loop
        self.iter_tol, self.max_iter = float(iter_tol), int(max_iter)
        self.record_inputs = record_inputs
        self.nsteps = n
        self._workdir = workdir
        self.stats: dict[str, Any] = {}

    # ---- setup
    def _instantiate(self, workdir: str, call_logger=None) -> None:
        sysm = self.system
        self.inst: dict[str, _Instance] = {}
        self._cb = None
        for comp in sysm.components:
            self.inst[comp.name] = _Instance(comp, workdir, call_logger)
        self._cb, self._logger_fn = _make_callbacks(self.inst)
        for c in sysm.connections:
            src, dst = self.inst[c.src], self.inst[c.dst]
            if c.src_var not in src.out_index:
                raise MasterError(f"connection {c.src}.{c.src_var} -> {c.dst}.{c.dst_var}: "
                                  f"{c.src} has no output {c.src_var!r}; outputs: "
                                  f"{', '.join(src.out_names)}", c.src, "connect")
            if c.dst_var not in dst.in_names:
                raise MasterError(f"connection {c.src}.{c.src_var} -> {c.dst}.{c.dst_var}: "
                                  f"{c.dst} has no input {c.dst_var!r}; inputs: "
                                  f"{', '.join(dst.in_names)}", c.dst, "connect")
        for s in sysm.signals:
            if s.dst not in self.inst or s.dst_var not in self.inst[s.dst].in_names:
                raise MasterError(f"signal -> {s.dst}.{s.dst_var}: no such input", s.dst, "connect")
        for c in sysm.initial:
            src, dst = self.inst[c.src].vars.get(c.src_var), self.inst[c.dst].vars.get(c.dst_var)
            if src is None or src.type != "Real":
                raise MasterError(f"initial connection {c.src}.{c.src_var} -> {c.dst}.{c.dst_var}: "
                                  f"{c.src} has no Real variable {c.src_var!r}", c.src, "connect")
            if dst is None or dst.causality != "parameter" or dst.type != "Real":
                raise MasterError(f"initial connection {c.src}.{c.src_var} -> {c.dst}.{c.dst_var}: "
                                  f"{c.dst} has no Real parameter {c.dst_var!r}", c.dst, "connect")
        # per destination: (vrs, [(src_inst, src_index)], delayed flags)
        self._wires: dict[str, list] = {n: [] for n in self.inst}
        for c in sysm.connections:
            src, dst = self.inst[c.src], self.inst[c.dst]
            delayed = c.src_var in src.feedthrough
            self._wires[c.dst].append((dst.vars[c.dst_var].valueReference, src,
                                       src.out_index[c.src_var], delayed, c))
        self.order = self._order()
        # feedthrough outputs per instance (indices) that must be refreshed
        self._ft_idx = {n: [i.out_index[o] for o in i.feedthrough] for n, i in self.inst.items()}
        # outputs that feed delayed (feedthrough-sourced) connections, per source
        self._delayed_src = {n: sorted({w[2] for ws in self._wires.values() for w in ws
                                        if w[3] and w[1].name == n}) for n in self.inst}

    def _order(self) -> list[str]:
        """Dependency order: topological over non-delayed connections, ties by declared order."""
        names = [c.name for c in self.system.components]
        deps = {n: set() for n in names}
        for dst, wires in self._wires.items():
            for _vr, src, _j, delayed, _c in wires:
                if not delayed and src.name != dst:
                    deps[dst].add(src.name)
        order, done = [], set()
        while len(order) < len(names):
            ready = [n for n in names if n not in done and deps[n] <= done]
            if not ready:  # a cycle of state outputs: break it at the earliest declared component
                ready = [next(n for n in names if n not in done)]
            order.append(ready[0])
            done.add(ready[0])
        return order

    def _enter_initialization(self) -> None:
        """Instantiate, set up and parameterise every component and enter Initialization Mode,
        the sources of initial connections first (see the module docstring)."""
        sysm = self.system
        for inst in self.inst.values():
            inst.call("fmi2Instantiate", None, inst.fmu.instantiate, False, self._cb, False)
            inst.instantiated = True
        for inst in self.inst.values():
            inst.call("fmi2SetupExperiment", sysm.start, inst.fmu.setupExperiment, None,
                      sysm.start, sysm.stop)
            for k, v in inst.comp.parameters.items():
                inst.set_value(k, v, "fmi2SetReal")
        first = [n for n in self.inst if any(c.src == n for c in sysm.initial)]
        for name in first:
            inst = self.inst[name]
            inst.call("fmi2EnterInitializationMode", sysm.start, inst.fmu.enterInitializationMode)
        self.initial_taken: dict[str, float] = {}
        for c in sysm.initial:
            src = self.inst[c.src]
            value = float(src.call("fmi2GetReal", sysm.start, src.fmu.getReal,
                                   [src.vars[c.src_var].valueReference])[0])
            if not math.isfinite(value):
                raise MasterError(f"initial connection {c.src}.{c.src_var} -> {c.dst}.{c.dst_var}: "
                                  f"{c.src}.{c.src_var} = {value!r} at initialization", c.src,
                                  "fmi2GetReal", sysm.start)
            self.inst[c.dst].set_value(c.dst_var, value, "fmi2SetReal")
            self.initial_taken[f"{c.dst}.{c.dst_var}"] = value
        for name, inst in self.inst.items():
            if name not in first:
                inst.call("fmi2EnterInitializationMode", sysm.start, inst.fmu.enterInitializationMode)

    def _initialize(self) -> None:
        sysm = self.system
        self._enter_initialization()
        for name in self.order:
            self._set_inputs(self.inst[name], sysm.start, use_held=False)
        for inst in self.inst.values():
            inst.call("fmi2ExitInitializationMode", sysm.start, inst.fmu.exitInitializationMode)
            inst.initialized = True
        for name in self.order:
            self._set_inputs(self.inst[name], sysm.start, use_held=False)
            self.inst[name].read_outputs(sysm.start)
        for name in self.order:  # refresh once more: feedthrough of later-ordered sources
            self._set_inputs(self.inst[name], sysm.start, use_held=False)
            self.inst[name].read_outputs(sysm.start)

    # ---- exchange
    def _set_inputs(self, inst: _Instance, t: float, use_held: bool = True) -> None:
        wires = self._wires[inst.name]
        vrs, vals = [], []
        for vr, src, j, delayed, _c in wires:
            vrs.append(vr)
            if use_held and delayed and self._held is not None:
                vals.append(float(self._held[src.name][j]))
            else:
                vals.append(float(src.y[j]))
        for s in self._signals.get(inst.name, ()):
            vrs.append(s[0])
            vals.append(float(np.interp(t, s[1], s[2])))
        if vrs:
            inst.set_reals(t, vrs, vals)
            inst.last_inputs = vals

    def _refresh(self, t: float) -> None:
        """Feedthrough outputs at t from inputs at t (in order)."""
        for name in self.order:
            inst = self.inst[name]
            if self._ft_idx[name]:
                self._set_inputs(inst, t, use_held=False)
                inst.read_outputs(t)

    # ---- run
    def run(self, progress: Callable[[int, int], None] | None = None,
            call_logger=None) -> Result:
        """Run to the stop time; never raises for FMU errors (see Result.error)."""
        tmp = tempfile.mkdtemp(prefix="crashsim_", dir=self._workdir)
        sysm = self.system
        self._held = None
        self._signals = collections.defaultdict(list)
        rows, names, units = [], [], []
        error, error_time = None, None
        t = sysm.start
        wall0 = _time.perf_counter()
        step_time = collections.Counter()
        iters_total = 0
        try:
            self._instantiate(tmp, call_logger)
            for s in sysm.signals:
                self._signals[s.dst].append((self.inst[s.dst].vars[s.dst_var].valueReference,
                                             np.asarray(s.time, float), np.asarray(s.values, float)))
            for name in self.order:
                inst = self.inst[name]
                inst.last_inputs = [0.0] * (len(self._wires[name]) + len(self._signals.get(name, ())))
            names, units = self._columns()
            try:  # the records of the whole run, before the first step
                from headneck import limits
                limits.check_cosim(sysm.stop - sysm.start, sysm.step, len(names))
            except Exception as e:  # noqa: BLE001 - headneck's ResourceLimitError
                raise MasterError(str(e), None, "setup", sysm.start) from None
            self._initialize()
            rows.append(self._row())
            h, t0 = sysm.step, sysm.start
            every = max(1, self.nsteps // 200)
            for n in range(self.nsteps):
                t = t0 + n * h
                t1 = t0 + (n + 1) * h
                if self.algorithm == "jacobi":
                    for name in self.order:
                        self._set_inputs(self.inst[name], t, use_held=False)
                    for name in self.order:
                        inst = self.inst[name]
                        c0 = _time.perf_counter()
                        inst.do_step(t, h)
                        step_time[name] += _time.perf_counter() - c0
                    for name in self.order:
                        self.inst[name].read_outputs(t1)
                else:
                    iters_total += self._gs_step(t, t1, h, step_time)
                rows.append(self._row())
                if progress is not None and (n % every == 0 or n == self.nsteps - 1):
                    progress(n + 1, self.nsteps)
        except MasterError as e:
            error, error_time = str(e), e.time
        finally:
            self._teardown(tmp)
        wall = _time.perf_counter() - wall0
        time = sysm.start + np.arange(len(rows)) * sysm.step
        values = np.array(rows) if rows else np.zeros((0, len(names)))
        steps_done = max(0, len(rows) - 1)
        self.stats = {"wall_s": wall, "steps": steps_done, "algorithm": self.algorithm,
                      "loop": self.loop, "order": list(getattr(self, "order", [])),
                      "do_step_s": dict(step_time), "iterations": iters_total,
                      "initial": dict(getattr(self, "initial_taken", {}))}
        return Result(time, values, names, units, error=error, error_time=error_time,
                      stats=dict(self.stats))

    def _gs_step(self, t: float, t1: float, h: float, step_time) -> int:
        order = self.order
        snapshot = None
        if self.loop == "iterate":
            first = next((k for k, n in enumerate(order)
                          if any(w[3] for w in self._wires[n])), None)
            redo = order[first:] if first is not None else []
            snapshot = {}
            for n in redo:
                inst = self.inst[n]
                if not inst.can_state:
                    raise MasterError(f"{n}: loop = 'iterate' needs canGetAndSetFMUstate", n,
                                      "fmi2GetFMUstate", t)
                snapshot[n] = inst.call("fmi2GetFMUstate", t, inst.fmu.getFMUstate)
            start = {n: i.y.copy() for n, i in self.inst.items()}
            self._held = {n: y.copy() for n, y in start.items()}
        else:
            self._held = None  # delayed values are the refreshed values at t (still in y)
        for name in order:
            self._step_one(name, t, t1, h, step_time)
        self._refresh(t1)
        iters = 1
        if snapshot is not None:
            prev = None
            watched = {n: idx for n, idx in self._delayed_src.items() if idx}
            for _ in range(self.max_iter):
                held = {n: 0.5 * (start[n] + self.inst[n].y) for n in self.inst}
                if prev is not None and all(
                        np.all(np.abs(held[n][i] - prev[n][i]) <= self.iter_tol * np.abs(held[n][i]) + 1e-6)
                        for n, i in watched.items()):
                    break
                prev = held
                self._held = held
                for n in redo:
                    inst = self.inst[n]
                    inst.call("fmi2SetFMUstate", t, inst.fmu.setFMUstate, snapshot[n])
                for n in redo:
                    self._step_one(n, t, t1, h, step_time)
                self._refresh(t1)
                iters += 1
            for n, s in snapshot.items():
                inst = self.inst[n]
                inst.call("fmi2FreeFMUstate", t, inst.fmu.freeFMUstate, s)
            self._held = None
        return iters

    def _step_one(self, name: str, t: float, t1: float, h: float, step_time) -> None:
        inst = self.inst[name]
        self._set_inputs(inst, t, use_held=True)
        c0 = _time.perf_counter()
        inst.do_step(t, h)
        step_time[name] += _time.perf_counter() - c0
        ft = self._ft_idx[name]
        if ft:  # keep the feedthrough values of t until the refresh
            keep = inst.y[ft].copy()
            inst.read_outputs(t1)
            inst.y[ft] = keep
        else:
            inst.read_outputs(t1)

    def _columns(self):
        names, units = [], []
        for name in self.order:
            inst = self.inst[name]
            names += [f"{name}.{o}" for o in inst.out_names]
            units += list(inst.out_units)
            if self.record_inputs:
                for vr, src, j, d, c in self._wires[name]:
                    names.append(f"{name}.{c.dst_var}")
                    v = inst.vars[c.dst_var]
                    units.append(v.unit or "")
                for s in self.system.signals:
                    if s.dst == name:
                        names.append(f"{name}.{s.dst_var}")
                        units.append(inst.vars[s.dst_var].unit or s.unit or "")
        return names, units

    def _row(self) -> list[float]:
        row = []
        for name in self.order:
            inst = self.inst[name]
            row += inst.y.tolist()
            if self.record_inputs:
                row += list(inst.last_inputs)
        return row

    def initial_values(self) -> dict[str, float]:
        """The values the system's initial connections take ("dst.dst_var" -> value): the
        components are instantiated and initialised only as far as that needs, then freed."""
        tmp = tempfile.mkdtemp(prefix="crashsim_", dir=self._workdir)
        try:
            self._instantiate(tmp)
            self._enter_initialization()
            return dict(self.initial_taken)
        finally:
            self._teardown(tmp)

    def _teardown(self, tmp: str) -> None:
        for inst in getattr(self, "inst", {}).values():
            if getattr(inst, "instantiated", False):
                try:  # fmi2Terminate is not allowed before initialization ended (FMI 2.0)
                    if getattr(inst, "initialized", False):
                        inst.fmu.terminate()
                except Exception:  # noqa: BLE001
                    pass
                try:
                    inst.fmu.freeInstance()
                except Exception:  # noqa: BLE001
                    pass
        shutil.rmtree(tmp, ignore_errors=True)


def run_system(system: System, algorithm: str = "gauss-seidel", loop: str = "delay",
               progress=None, **kw) -> Result:
    return Master(system, algorithm, loop, **kw).run(progress)


def resolve_initial(system: System, workdir: str | None = None) -> System:
    """``system`` with its initial connections replaced by the parameter values they take (for a
    file format that cannot express them, SSP); parameters already given are kept."""
    if not system.initial:
        return system
    import copy
    values = Master(system, workdir=workdir).initial_values()
    out = copy.deepcopy(system)
    for c in out.initial:
        out.component(c.dst).parameters.setdefault(c.dst_var, values[f"{c.dst}.{c.dst_var}"])
    out.initial = []
    return out
