"""The evolving state and how to advance it (MuJoCo's ``mjData``).

:class:`Simulator` holds one small state vector over an immutable :class:`~headneck.mechanics.model.Model`;
:func:`simulate` runs a scenario and returns a :class:`~headneck.analysis.report.Result` (the one result
type of the library and of crashsim).
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Callable, Sequence

import numpy as np

from ..errors import SimulationError
from .dynamics import N_INPUTS, Options
from .integrators import (DEFAULT_ATOL, DEFAULT_RTOL, METHODS, imex_steps, make_imex_scratch,
                          make_scratch, rk_adaptive, rk_steps)
from ..limits import check_run
from .model import DEFAULT_DT, Model  # noqa: F401  (re-exported)
from .outputs import describe, evaluate, evaluate_series, layout, output_spec
from ..analysis.report import Result

INPUT_NAMES = ("torso.ax", "torso.az", "torso.alpha", "impact.Fx", "impact.Fz",
               "excitation.flexors", "excitation.extensors")
INPUT_UNITS = ("m/s2", "m/s2", "rad/s2", "N", "N", "1", "1")
ACTIVATION_MODES = ("reflex", "external")


def _entry(dispatcher, args: tuple):
    """The compiled entry point of a numba kernel for the types of ``args`` (compiled, or loaded
    from numba's cache, on first use). Calling it skips numba's type dispatch, which costs more
    than a short kernel call does (about 30 µs for rk_steps' 11 arguments of nested tuples of
    arrays); the caller must pass arguments of exactly these types afterwards."""
    from numba import typeof
    from numba.core.typing.typeof import Purpose
    sig = tuple(typeof(a, Purpose.argument) for a in args)
    return dispatcher.compile(sig)


def initial_state(model: Model, options: Options | None = None) -> np.ndarray:
    """The initial state at rest: the unloaded posture, activations at their base levels (the
    postural hold's targets there), no onset; with ``options.gravity``, the static equilibrium
    under gravity with the activations at the hold's targets of the settled posture
    (:func:`settle`)."""
    n = model.n_segments
    y = np.zeros(model.n_state)
    y[0:3 * n:3] = model.arrays.p0[:, 0]
    y[1:3 * n:3] = model.arrays.p0[:, 1]
    nd = len(model.drive_names)
    y[6 * n:6 * n + nd] = model.arrays.act_base
    if options is not None and options.gravity and not options.base_free:
        y = settle(model, y, options)
    return y


def settle(model: Model, y0: np.ndarray, options: Options, tol: float = 1e-4,
           duration: float = 5.0, zeta: float = 1e-3) -> np.ndarray:
    """Static equilibrium of the segments above the rigid base under gravity (and the muscle
    tone: the base with the postural hold), by dynamic relaxation: RK4 steps of the model's own
    equations without their velocity-dependent forces (the same statics;
    :func:`_without_damping`), the base held and a
    fraction ``zeta`` of every velocity removed after each step (about critical damping of the
    slowest, 1-3 rad/s, mode), until the largest generalised force on a free segment is below
    ``tol`` (N, N m), at most ``duration`` s; if it does not settle, the static equilibrium is
    solved for (:func:`_static_solve`). The result has zero velocities. Both activation modes
    share one rest: it is settled in the reflex mode (no onset, the activations at the postural
    hold's targets), so with activation="external" the start is the same state. Cached on the
    model per options. Raises SimulationError if it fails."""
    options = options._replace(external_activation=False)     # one rest for both modes
    cache = model.__dict__.setdefault("_settled", {})
    key = (options, y0.tobytes())
    if key in cache:
        return cache[key].copy()
    from .dynamics import make_scratch
    from .integrators import RK4
    n, A = model.n_segments, model.arrays
    S = make_scratch(A, len(RK4.b))
    u = np.zeros(N_INPUTS)
    U = np.repeat(u[None, :], len(RK4.b), axis=0)
    free = np.arange(3 * options.rigid_base, 3 * n)
    # the statics do not depend on the velocity-dependent forces; without them the relaxation
    # is stable at the set's step however stiff the damping (zeta alone removes the energy)
    y, why = _relax(model, _without_damping(A), y0, options, U, u, free, tol, duration, zeta, S)
    if why:
        y = _static_solve(model, y, options, u, free, tol, f"the relaxation {why}")
    y[3 * n:6 * n] = 0.0
    cache[key] = y.copy()
    return y


def _relax(model: Model, A, y0: np.ndarray, options: Options, U: np.ndarray, u: np.ndarray,
           free: np.ndarray, tol: float, duration: float, zeta: float, S):
    """Dynamic relaxation with arrays A from y0 (see :func:`settle`): (y, "") when settled,
    (y, "ran away") or (y, "left a residual ...") when not."""
    from .dynamics import rhs
    from .integrators import RK4, relax_steps
    n = model.n_segments
    ydot = np.zeros(model.n_state)
    y = y0.copy()
    chunk = 0.05
    for _ in range(int(round(duration / chunk))):
        if relax_steps(y, model.dt, int(round(chunk / model.dt)), U, zeta, options, A, RK4.A,
                       RK4.b, S) >= 0:
            return y0.copy(), "ran away"      # the static solve starts from the posture
        rhs(y, u, options, A, S, ydot)
        if np.max(np.abs(S.Q[free])) < tol and np.max(np.abs(y[3 * n:6 * n])) < 1e-5:
            return y, ""
    return y, (f"left a residual force of {np.max(np.abs(S.Q[free])):.3g} after {duration:g} s")


def _without_damping(A):
    """The arrays with every velocity-dependent force off (dashpots and muscle damping c = 0,
    contact damping α = 0, the ligament rate gain 0): the same static equilibrium."""
    from .laws import C_CONTACT_ALPHA, C_TOE_GAIN
    consts = A.consts.copy()
    consts[C_CONTACT_ALPHA] = 0.0
    consts[C_TOE_GAIN] = 0.0
    return A._replace(el_c=np.zeros_like(A.el_c), consts=consts)


def _static_solve(model: Model, y: np.ndarray, options: Options, u: np.ndarray,
                  free: np.ndarray, tol: float, why: str) -> np.ndarray:
    """The static equilibrium as a root of the free segments' generalised forces at rest
    (Q(x) = 0 with every velocity 0: dashpots and contact damping then do nothing; scipy's
    hybrid Powell method from y), when the dynamic relaxation does not get there (``why``).
    Raises SimulationError if no root within ``tol`` (N, N m) is found."""
    from scipy.optimize import root
    from .dynamics import make_scratch, resting_activations, rhs
    n, A = model.n_segments, model.arrays
    S = make_scratch(A, 1)
    ydot = np.zeros(model.n_state)
    base = y.copy()
    base[3 * n:6 * n] = 0.0

    def at(x):
        yy = base.copy()
        yy[free] = x
        resting_activations(yy, n, A)          # the postural hold's activations at x
        return yy

    def residual(x):
        rhs(at(x), u, options, A, S, ydot)
        return S.Q[free].copy()
    sol = root(residual, base[free], method="hybr", options={"xtol": 1e-12})
    r = np.max(np.abs(residual(sol.x))) if np.all(np.isfinite(sol.x)) else math.inf
    if not r < tol:
        raise SimulationError(f"no static equilibrium under gravity: {why}, and the static "
                              f"solve left a residual force of {r:.3g}")
    return at(sol.x)


def pad_inputs(u: np.ndarray) -> np.ndarray:
    """Inputs with fewer than N_INPUTS columns (a scenario's 5) padded with zeros, (..., N_INPUTS)."""
    u = np.asarray(u, dtype=float)
    if u.shape[-1] == N_INPUTS:
        return u
    if u.shape[-1] > N_INPUTS:
        raise SimulationError(f"inputs have {u.shape[-1]} columns, expected at most {N_INPUTS} {INPUT_NAMES}")
    out = np.zeros(u.shape[:-1] + (N_INPUTS,))
    out[..., :u.shape[-1]] = u
    return out


class Simulator:
    """State y = [x, z, theta per segment, then their rates] (SI), time t (s).

    ``base``: "prescribed" (T3 follows the torso acceleration input) or "free" (T3 is a free
    body; used by the momentum tests). ``rigid_base``: the top segment of the prescribed rigid
    base ("T3": T3 alone; "T1": T3, T2 and T1 ride as one body), whose CG acceleration the torso
    inputs give. ``impact_point``: head-frame point (m) of the impact force. ``activation``:
    "reflex" (the set's built-in reflex drives the Hill muscles) or "external" (the inputs
    excitation.flexors / excitation.extensors do; the run starts at the reflex mode's rest,
    the activations at the postural hold's targets, which the outputs activation.* give at
    t = 0: external mode has no hold, so excitations held at those values keep that rest).
    ``dt`` None: the set's [solver] step.

    ``method``: a name of ``headneck.mechanics.integrators.METHODS``, None for the set's own
    ([solver] method, else RK4). A fixed-step method (RK4; the additive pairs ARK3 and ARK4, which
    take the damping implicitly) takes steps of
    dt; an embedded pair (BS3, DOPRI5) controls its step to the
    tolerances ``rtol`` (-) and ``atol`` (state units), starting each ``step`` with a trial step
    dt (so the state vector alone determines what follows: state round trips stay exact) and
    never taking more than ``hmax`` s (default: no limit).
    """

    def __init__(self, model: Model, dt: float | None = None, gravity: bool = False,
                 impact_point: Sequence[float] = (0.0, 0.0), base: str = "prescribed",
                 method: str | None = None, detail: bool = False, rigid_base: str | None = None,
                 activation: str = "reflex", rtol: float = DEFAULT_RTOL,
                 atol: float = DEFAULT_ATOL, hmax: float = math.inf):
        dt = model.dt if dt is None else dt
        method = model.method if method is None else method
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise SimulationError(f"substep dt must be a positive finite number of seconds, got {dt!r}")
        if base not in ("prescribed", "free"):
            raise SimulationError(f"base must be 'prescribed' or 'free', got {base!r}")
        if method not in METHODS:
            raise SimulationError(f"unknown method {method!r}; valid: {sorted(METHODS)}")
        ix, iz = (float(v) for v in impact_point)
        if not (math.isfinite(ix) and math.isfinite(iz)):
            raise SimulationError(f"impact_point must be finite, got {impact_point!r}")
        rb = model.segment_names[0] if rigid_base is None else rigid_base
        if rb not in model.segment_names[:-1]:
            raise SimulationError(f"rigid_base must be a segment below the head, one of "
                                  f"{list(model.segment_names[:-1])}, got {rb!r}")
        if activation not in ACTIVATION_MODES:
            raise SimulationError(f"activation must be one of {ACTIVATION_MODES}, got {activation!r}")
        self.rigid_base = rb
        self.activation = activation
        self.model = model
        self.dt = float(dt)
        self.gravity = bool(gravity)
        self.base_free = base == "free"
        self.impact_point = (ix, iz)
        self.options = Options(ix, iz, self.gravity, self.base_free,
                               model.segment_names.index(rb) + 1, activation == "external")
        self.tableau = METHODS[method]
        if not (math.isfinite(rtol) and rtol > 0 and math.isfinite(atol) and atol > 0 and hmax > 0):
            raise SimulationError(f"rtol and atol must be positive and finite, hmax positive; got "
                                  f"rtol={rtol!r}, atol={atol!r}, hmax={hmax!r}")
        self.rtol, self.atol, self.hmax = float(rtol), float(atol), float(hmax)
        self.stats = {"accepted": 0, "rejected": 0}   # steps of an embedded pair
        self.detail = detail
        self._scratch = make_scratch(model.arrays, len(self.tableau.b))
        if self.tableau.imex:        # the damping taken implicitly: its work arrays
            self._iscratch = make_imex_scratch(model.arrays, len(self.tableau.b))
        # what depends on the model and detail alone is built once per model (a Simulator is
        # made per run, per FMU instance and per sweep case; describe() alone costs ~10 ms)
        spec = model.__dict__.setdefault("_simulator_spec", {})
        if detail not in spec:
            names, units = output_spec(model, detail)
            spec[detail] = (layout(model), names, units, tuple(describe(n) for n in names),
                            state_names(model))
        (self._layout, self.output_names, self.output_units, self.output_descriptions,
         self.state_names) = spec[detail]
        self._out = np.zeros(len(self.output_names))
        self._ydot = np.zeros(model.n_state)
        self._norec = np.zeros((1, model.n_state))
        self._ustage = np.zeros(N_INPUTS)
        self._yerr = np.zeros(model.n_state)
        self._U = np.zeros((1024, len(self.tableau.b), N_INPUTS))  # held inputs of step()
        self._rk = self._eval = None             # compiled entry points (see _entry)
        self.t = 0.0
        self.y = self.initial_state()
        self.u = np.zeros(N_INPUTS)

    def initial_state(self) -> np.ndarray:
        """The initial state at rest (see :func:`initial_state`)."""
        return initial_state(self.model, self.options)

    # --- state ------------------------------------------------------------------------------
    def get_state(self) -> np.ndarray:
        """[t, u (5), y] as one float64 vector (a copy): restores exactly with set_state."""
        return np.concatenate(([self.t], self.u, self.y))

    def set_state(self, state: np.ndarray) -> None:
        state = np.asarray(state, dtype=float)
        if state.shape != (1 + N_INPUTS + self.model.n_state,):
            raise SimulationError(f"state vector has shape {state.shape}, expected "
                                  f"({1 + N_INPUTS + self.model.n_state},)")
        self.t = float(state[0])
        self.u = state[1:1 + N_INPUTS].copy()
        self.y = state[1 + N_INPUTS:].copy()

    # --- stepping ---------------------------------------------------------------------------
    def _check_u(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float).reshape(-1)
        if 5 <= u.size < N_INPUTS:
            u = pad_inputs(u)
        if u.shape != (N_INPUTS,):
            raise SimulationError(f"input vector has {u.size} values, expected {N_INPUTS} {INPUT_NAMES}")
        bad = [INPUT_NAMES[i] for i in range(N_INPUTS) if not math.isfinite(u[i])]
        if bad:
            raise SimulationError(f"t = {self.t:.6g} s: input {bad[0]} is not finite ({u[INPUT_NAMES.index(bad[0])]})")
        return u

    def step(self, h: float, u: Sequence[float]) -> None:
        """Advance by h (s) with the inputs u held constant (zero-order hold). The interval is
        split into ceil(h/dt) equal RK substeps, so steps need not be multiples of dt."""
        if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
            raise SimulationError(f"t = {self.t:.6g} s: step size must be positive and finite, got {h!r}")
        u = self._check_u(u)
        if self.tableau.adaptive:
            y = self.y.copy()
            self._adaptive(y, np.array([h]), np.zeros((1, self.model.n_state)), 0.0, 1.0,
                           u[None, :])
            self.y, self.u, self.t = y, u, self.t + h
            return
        n = h / self.dt - 1e-9
        if not math.isfinite(n):
            raise SimulationError(f"t = {self.t:.6g} s: step {h!r} s is {h / self.dt:.3g} substeps "
                                  f"of {self.dt!r} s; too many")
        nsub = max(1, math.ceil(n))
        hs = h / nsub
        # The inputs are held, so every substep sees the same (stages, N_INPUTS) block: integrate in
        # chunks of at most 1024 substeps with one small input array, not an array of
        # nsub rows (10 million substeps would be 1.6 GB). The kernel carries nothing between
        # calls but y, so the result is bit-identical to one call; a failure restores the state
        # of the step's start, as before.
        chunk = min(nsub, 1024)
        U = self._U[:chunk]
        U[:] = u
        t0, y0, done = self.t, self.y, 0
        try:
            while done < nsub:
                k = min(chunk, nsub - done)
                self.t = t0 + done * hs     # for the failure time reported by _advance
                self._advance(hs, k, U if k == chunk else U[:k], 0, self._norec)
                done += k
        except SimulationError as err:
            err.steps_done = done + getattr(err, "steps_done", 0)
            self.t, self.y = t0, y0
            raise
        self.t = t0
        self.u = u
        self.t = self.t + h

    def _advance(self, hs: float, nsteps: int, U: np.ndarray, rec_every: int, Y: np.ndarray):
        y = self.y.copy()
        T = self.tableau
        if T.imex:
            args = (y, float(hs), int(nsteps), U, self.options, self.model.arrays, T.A, T.AI, T.b,
                    self._scratch, self._iscratch, int(rec_every), Y)
        else:
            args = (y, float(hs), int(nsteps), U, self.options, self.model.arrays, T.A, T.b,
                    self._scratch, int(rec_every), Y)
        if self._rk is None:
            self._rk = _entry(imex_steps if T.imex else rk_steps, args)
        done, bad = self._rk(*args)
        if bad >= 0:
            t_fail = self.t + done * hs
            err = SimulationError(f"t = {t_fail:.6g} s: state of segment "
                                  f"{self.model.segment_names[bad]} went non-finite or ran away "
                                  f"(speed > 1e3 m/s or rate > 1e5 rad/s); try a smaller step")
            err.steps_done = done - 1          # steps completed before the failing one
            err.time = t_fail
            raise err
        self.y = y
        return done

    def _adaptive(self, y: np.ndarray, t_rec: np.ndarray, Y: np.ndarray, Ut0: float, Udt: float,
                  U: np.ndarray) -> None:
        """Error-controlled steps from self.t through self.t + t_rec (y in place, records into Y;
        inputs U sampled at self.t + Ut0 + k Udt, interpolated; one row: held)."""
        T = self.tableau
        h_next, acc, rej, done, bad = rk_adaptive(
            y, 0.0, t_rec, Y, self.dt, Ut0, Udt, np.ascontiguousarray(U), self.options,
            self.model.arrays, T.A, T.b, T.c, T.e, T.fsal, T.order_embedded, self.rtol, self.atol,
            self.hmax, self._scratch, self._ustage, self._yerr, 100_000_000)
        self.stats["accepted"] += acc
        self.stats["rejected"] += rej
        if bad != -1:
            t_fail = self.t + (t_rec[done] if done < len(t_rec) else t_rec[-1])
            why = ("more than 1e8 steps" if bad == -2 else f"state of segment "
                   f"{self.model.segment_names[bad]} went non-finite or ran away")
            err = SimulationError(f"t = {t_fail:.6g} s: {T.name}: {why}; try tighter tolerances")
            err.steps_done = done          # records completed
            err.time = t_fail
            raise err

    # --- outputs ----------------------------------------------------------------------------
    def outputs(self, y: np.ndarray | None = None, u: np.ndarray | None = None) -> np.ndarray:
        """Outputs at the current (or given) state and inputs, in ``output_names`` order."""
        args = (np.ascontiguousarray(self.y if y is None else y, dtype=float),
                self.u if u is None else np.ascontiguousarray(pad_inputs(u)), self.options,
                self.model.arrays, self._layout, self._scratch, self._ydot, self._out, self.detail)
        if self._eval is None:
            self._eval = _entry(evaluate, args)
        self._eval(*args)
        return self._out.copy()


    def output_series(self, Y: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Outputs (len(Y), n_out) for states Y (rows) and inputs U (rows)."""
        out = np.zeros((Y.shape[0], len(self.output_names)))
        evaluate_series(np.ascontiguousarray(Y), np.ascontiguousarray(pad_inputs(U)), self.options,
                        self.model.arrays, self._layout, self._scratch, self._ydot, out, self.detail)
        return out


def simulate(model: Model, inputs: Callable[[np.ndarray], np.ndarray], duration: float,
             dt: float | None = None, record_dt: float = 1.0e-3, gravity: bool = False,
             impact_point: Sequence[float] = (0.0, 0.0), base: str = "prescribed",
             method: str | None = None, detail: bool = False, rigid_base: str | None = None,
             activation: str = "reflex", rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
             hmax: float = math.inf) -> Result:
    """Integrate from the initial posture for ``duration`` s with inputs(t) sampled at every
    stage time; record outputs every ``record_dt`` (a multiple of dt). With an embedded pair
    (``method`` BS3, DOPRI5: error control to rtol, atol) the inputs are sampled every dt and
    interpolated linearly between samples; the result's ``stats`` count its steps. A run larger
    than the bounds of :mod:`headneck.limits` (steps, memory) is refused before anything is built."""
    step = model.dt if dt is None else dt
    method = model.method if method is None else method
    if isinstance(step, (int, float)) and math.isfinite(step) and step > 0:  # else Simulator says
        check_run(duration, step, record_dt, model.n_state, len(output_spec(model, detail)[0]),
                  N_INPUTS, len(METHODS[method].c) if method in METHODS else 4)
    sim = Simulator(model, dt, gravity, impact_point, base, method, detail, rigid_base, activation,
                    rtol, atol, hmax)
    dt = sim.dt
    every = max(1, int(round(record_dt / dt)))
    if abs(every * dt - record_dt) > 1e-9 * record_dt:
        raise SimulationError(f"record_dt {record_dt} s is not a multiple of dt {dt} s")
    nsteps = int(round(duration / dt))  # duration checked by check_run above
    nrec = nsteps // every
    if sim.tableau.adaptive:
        return _simulate_adaptive(sim, inputs, nsteps, every)
    c = sim.tableau.c
    tg = (np.arange(nsteps)[:, None] + c[None, :]) * dt
    U = np.ascontiguousarray(pad_inputs(np.asarray(inputs(tg.ravel()), dtype=float))
                             .reshape(nsteps, len(c), N_INPUTS))
    if not np.all(np.isfinite(U)):
        i = np.argwhere(~np.isfinite(U))[0]
        raise SimulationError(f"t = {tg[i[0], i[1]]:.6g} s: input {INPUT_NAMES[i[2]]} is not finite")
    Y = np.zeros((nrec + 1, model.n_state))
    try:
        sim._advance(dt, nsteps, U, every, Y)
    except SimulationError as err:     # keep what was computed: err.partial holds the records
        err.partial = replace(_result(sim, inputs, Y[:1 + err.steps_done // every], every * dt),
                              error=str(err), error_time=err.time)
        raise
    return _result(sim, inputs, Y, every * dt)


def _simulate_adaptive(sim: Simulator, inputs: Callable[[np.ndarray], np.ndarray], nsteps: int,
                       every: int) -> Result:
    """simulate() with an embedded pair: inputs at the dt grid, records every `every` dt."""
    dt, model = sim.dt, sim.model
    tg = np.arange(nsteps + 1) * dt
    U = np.ascontiguousarray(pad_inputs(np.asarray(inputs(tg), dtype=float)).reshape(nsteps + 1, N_INPUTS))
    if not np.all(np.isfinite(U)):
        i = np.argwhere(~np.isfinite(U))[0]
        raise SimulationError(f"t = {tg[i[0]]:.6g} s: input {INPUT_NAMES[i[1]]} is not finite")
    t_rec = np.arange(1, nsteps // every + 1) * (every * dt)
    Y = np.zeros((len(t_rec) + 1, model.n_state))
    Y[0] = sim.y
    y = sim.y.copy()
    try:
        sim._adaptive(y, t_rec, Y[1:], 0.0, dt, U)
    except SimulationError as err:
        err.partial = replace(_result(sim, inputs, Y[:1 + err.steps_done], every * dt),
                              error=str(err), error_time=err.time)
        raise
    sim.y = y
    res = _result(sim, inputs, Y, every * dt)
    res.stats.update(method=sim.tableau.name, rtol=sim.rtol, atol=sim.atol, **sim.stats)
    return res


def _result(sim: Simulator, inputs: Callable[[np.ndarray], np.ndarray], Y: np.ndarray,
            record_dt: float) -> Result:
    """Outputs of recorded states Y (rows at 0, record_dt, 2 record_dt, ...)."""
    time = np.arange(Y.shape[0]) * record_dt
    U = np.ascontiguousarray(pad_inputs(np.asarray(inputs(time), dtype=float)).reshape(Y.shape[0], N_INPUTS))
    return Result(time, sim.output_series(Y, U), sim.output_names, sim.output_units, Y, U,
                  state_names=sim.state_names, input_names=INPUT_NAMES, input_units=INPUT_UNITS)


def state_names(model: Model) -> tuple[str, ...]:
    """Names of the state vector y: ``seg.<segment>.x/z/theta`` (m, m, rad) for every segment,
    then ``seg.<segment>.vx/vz/omega`` (m/s, m/s, rad/s), then, with activation drives,
    ``activation.<drive>`` (1) per drive, ``activation.onset_filter`` (m/s2) and
    ``activation.onset_time`` (s)."""
    segs = model.segment_names
    names = tuple(f"seg.{g}.{q}" for g in segs for q in ("x", "z", "theta")) + \
        tuple(f"seg.{g}.{q}" for g in segs for q in ("vx", "vz", "omega"))
    if model.drive_names:
        names += tuple(f"activation.{d}" for d in model.drive_names) + \
            ("activation.onset_filter", "activation.onset_time")
    assert len(names) == model.n_state, (len(names), model.n_state)
    return names
