"""Built-in scenarios: the validation runs of Reber & Goldsmith (1979) and the NBDL 15 g subjects.

A `Scenario` bundles an input function u(t) with the run's duration, base condition and impact
point. The input vector is the one of docs/architecture.md, in the GLOBAL frame, SI units:
u = [torso.ax, torso.az, torso.alpha, impact.Fx, impact.Fz] (m/s², m/s², rad/s², N, N); the
impact force acts at `impact_point` (m, head frame). Every input function is vectorised: an
array of n times (s) gives an (n, 5) array; a scalar time gives a (5,) array. Inputs are zero
before t = 0.

Built-in scenarios (parameters and defaults in brackets; every scenario also takes `duration`):

- ``landkof-1976``: Run 1 of the paper (Landkof et al. 1976): half-sine head impact
  F = peak·sin(πt/τ) for 0 ≤ t < τ, 0 after [peak 1272 N, tau 2.5 ms], rigid base, 50 ms.
  The paper calls it a radial impact on a water-filled sphere. A radial force passes through
  the sphere's centre, taken as the head CG, so it acts at the head CG by default
  [impact_point (0, 0)] and gives no moment about it. The direction is not stated; it is taken
  along +x, i.e. a blow from behind pushing the head anteriorly [direction_deg 0, measured from
  +x towards +z]. The pulse length is 2.5 ms in the paper but reads "23 msec" in Landkof's
  scanned abstract (model-notes.md section 5), hence the parameter.
- ``huston-1976``: Run 2 (Huston et al. 1976, pendulum impact on seated cadavers), the paper's
  revised input: linear rise to 8 kN in 5 ms, then a sudden drop to zero [peak 8000 N,
  rise 5 ms]. The force is 8 kN at t = rise and zero for t > rise. Rigid base, 30 ms. The paper
  speaks of the "maximum positive x component of force", so the force is along +x [direction_deg
  0], at the head CG [impact_point (0, 0)]; the real contact point is not given.
- ``ewing-thomas-1972``: Run 3 (Ewing & Thomas 1972, NBDL sled): torso acceleration magnitude
  a(t) rising linearly to 7.4 g at 14.2 ms and decaying linearly to zero at 340 ms
  [peak_g 7.4, t_peak 14.2 ms, t_end 340 ms; the scan may mean 34.0 ms, model-notes.md section 5],
  applied as a frontal deceleration, torso.ax = -a(t). The head then lags forward into flexion.
  The paper's own words are "accelerations at levels comparable to those causing
  hyperextensions", but the loads it reports for this run (supraspinous and posterior
  longitudinal ligaments, both stretched in flexion, strain 1.52 at C6-C7) point to flexion.
  Prescribed base, 250 ms (the paper's figures cover 0-250 ms).
- ``nbdl-15g-<id>``: one per ``subject-<id>.csv`` in the NBDL data folder. The torso drive of
  `headneck.nbdl.torso_inputs` (CFC-filtered T1 accelerations and T1 angular acceleration;
  parameters cfc and rot_cfc, default 60), interpolated linearly in time, with the last sample
  held after the end of the data. Prescribed base; the duration is the length of the data
  (0.299 s); `reference` is the subject (its head channels are what the model is compared with).

Standard gravity g = 9.80665 m/s² converts g to m/s².
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from headneck import nbdl
from headneck.errors import ScenarioError

#: Standard gravity, m/s² (CGPM 1901; ISO 80000-3).
G0: float = 9.80665

#: Number of input channels: [torso.ax, torso.az, torso.alpha, impact.Fx, impact.Fz].
N_INPUTS: int = 5

#: Names of the input channels, in order (docs/architecture.md).
INPUT_NAMES: tuple[str, ...] = ("torso.ax", "torso.az", "torso.alpha", "impact.Fx", "impact.Fz")

#: Units of the input channels (SI).
INPUT_UNITS: tuple[str, ...] = ("m/s2", "m/s2", "rad/s2", "N", "N")

BASES: tuple[str, ...] = ("prescribed", "fixed")

NBDL_PREFIX = "nbdl-15g-"


@dataclass(frozen=True)
class Scenario:
    """A simulation scenario.

    name, description: identification. duration: run length, s. base: "prescribed" (T3 follows
    the torso input) or "fixed" (T3 fixed). impact_point: head-frame point of the impact force,
    m. inputs: vectorised u(t), times (n,) s -> (n, 5) SI, global frame. params: the parameter
    values used (defaults filled in). reference: data to compare with (an NBDLSubject) or None.
    """

    name: str
    description: str
    duration: float
    base: str
    impact_point: tuple[float, float]
    inputs: Callable[[np.ndarray], np.ndarray]
    params: dict[str, Any] = field(default_factory=dict)
    reference: Any = None
    rigid_base: str = "T3"      # top segment of the prescribed rigid base (its CG gets the input)
    gravity: bool = False       # 1 g along -z on every segment (the model starts in equilibrium)

    def __post_init__(self) -> None:
        """Check base and duration."""
        if self.base not in BASES:
            raise ScenarioError(f"scenario {self.name!r}: base must be one of {BASES}, got {self.base!r}")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ScenarioError(f"scenario {self.name!r}: duration must be positive (s), got {self.duration!r}")


# --------------------------------------------------------------------------------------------
# Input functions (picklable callables, vectorised over time)
# --------------------------------------------------------------------------------------------


def _times(t: np.ndarray | float) -> tuple[np.ndarray, bool]:
    """Return (times as a 1-D float array, whether the argument was a scalar)."""
    arr = np.asarray(t, dtype=np.float64)
    return np.atleast_1d(arr).ravel(), arr.ndim == 0


def _shape_out(u: np.ndarray, scalar: bool) -> np.ndarray:
    """Return u (n, 5), or its single row (5,) for a scalar time."""
    return u[0] if scalar else u


@dataclass(frozen=True)
class HalfSineForce:
    """Head impact force F(t) = peak·sin(πt/τ) for 0 ≤ t < τ, else 0; along direction_deg."""

    peak: float  # N
    tau: float  # s
    direction_deg: float  # from +x towards +z, degrees

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """u(t), (n, 5) SI, global frame."""
        tt, scalar = _times(t)
        on = (tt >= 0.0) & (tt < self.tau)
        f = np.zeros_like(tt)
        f[on] = self.peak * np.sin(np.pi * tt[on] / self.tau)  # R&G 1979 eq. (14)
        return _shape_out(_force_columns(f, self.direction_deg), scalar)


@dataclass(frozen=True)
class RampForce:
    """Head impact force F(t) = peak·t/rise for 0 ≤ t ≤ rise, else 0; along direction_deg."""

    peak: float  # N
    rise: float  # s
    direction_deg: float  # from +x towards +z, degrees

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """u(t), (n, 5) SI, global frame."""
        tt, scalar = _times(t)
        on = (tt >= 0.0) & (tt <= self.rise)
        f = np.zeros_like(tt)
        f[on] = self.peak * tt[on] / self.rise  # R&G 1979: linear rise, sudden drop
        return _shape_out(_force_columns(f, self.direction_deg), scalar)


@dataclass(frozen=True)
class TriangularDeceleration:
    """Torso x acceleration -a(t): a rises linearly to peak at t_peak, falls to 0 at t_end."""

    peak: float  # m/s², magnitude of the deceleration
    t_peak: float  # s
    t_end: float  # s

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """u(t), (n, 5) SI, global frame."""
        tt, scalar = _times(t)
        # R&G 1979 Run 3: linear rise to 7.4 g at 14.2 ms, linear decay to zero at t_end
        a = np.interp(tt, [0.0, self.t_peak, self.t_end], [0.0, self.peak, 0.0], left=0.0, right=0.0)
        u = np.zeros((tt.size, N_INPUTS))
        u[:, 0] = -a  # frontal deceleration: the torso accelerates towards -x
        return _shape_out(u, scalar)


@dataclass(frozen=True, eq=False)
class SampledInputs:
    """Inputs interpolated linearly from samples: time (m,) s, u (m, 5); held past the ends."""

    time: np.ndarray
    u: np.ndarray

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """u(t), (n, 5) SI, global frame; zero before t = 0."""
        tt, scalar = _times(t)
        out = np.empty((tt.size, N_INPUTS))
        for k in range(N_INPUTS):
            out[:, k] = np.interp(tt, self.time, self.u[:, k])  # linear interpolation
        out[tt < 0.0] = 0.0
        return _shape_out(out, scalar)


def _force_columns(f: np.ndarray, direction_deg: float) -> np.ndarray:
    """(n, 5) inputs with force magnitude f (N) along direction_deg (from +x towards +z)."""
    phi = math.radians(direction_deg)
    u = np.zeros((f.size, N_INPUTS))
    u[:, 3] = f * math.cos(phi)  # Fx = F cos φ
    u[:, 4] = f * math.sin(phi)  # Fz = F sin φ
    return u


# --------------------------------------------------------------------------------------------
# Built-in scenario builders
# --------------------------------------------------------------------------------------------


def landkof_1976(
    tau: float = 0.0025,
    peak: float = 1272.0,
    direction_deg: float = 0.0,
    impact_point: tuple[float, float] = (0.0, 0.0),
    duration: float = 0.050,
) -> Scenario:
    """Run 1: half-sine head impact peak·sin(πt/τ) (N), τ in s, rigid base; see module docstring."""
    _positive("landkof-1976", tau=tau, peak=peak, duration=duration)
    _finite("landkof-1976", direction_deg=direction_deg)
    point = _point("landkof-1976", impact_point)
    return Scenario(
        name="landkof-1976",
        description=(
            f"Landkof et al. (1976), R&G 1979 Run 1: radial head impact, half-sine {peak:g} N over "
            f"{tau * 1e3:g} ms along {direction_deg:g} deg from +x, fixed base"
        ),
        duration=float(duration),
        base="fixed",
        impact_point=point,
        inputs=HalfSineForce(float(peak), float(tau), float(direction_deg)),
        params=dict(tau=tau, peak=peak, direction_deg=direction_deg, impact_point=point, duration=duration),
    )


def huston_1976(
    peak: float = 8000.0,
    rise: float = 0.005,
    direction_deg: float = 0.0,
    impact_point: tuple[float, float] = (0.0, 0.0),
    duration: float = 0.030,
) -> Scenario:
    """Run 2: head impact rising linearly to peak (N) at rise (s), then zero; rigid base."""
    _positive("huston-1976", peak=peak, rise=rise, duration=duration)
    _finite("huston-1976", direction_deg=direction_deg)
    point = _point("huston-1976", impact_point)
    return Scenario(
        name="huston-1976",
        description=(
            f"Huston et al. (1976), R&G 1979 Run 2 (revised input): head impact rising to {peak:g} N "
            f"in {rise * 1e3:g} ms then zero, along {direction_deg:g} deg from +x, fixed base"
        ),
        duration=float(duration),
        base="fixed",
        impact_point=point,
        inputs=RampForce(float(peak), float(rise), float(direction_deg)),
        params=dict(peak=peak, rise=rise, direction_deg=direction_deg, impact_point=point, duration=duration),
    )


def ewing_thomas_1972(
    peak_g: float = 7.4,
    t_peak: float = 0.0142,
    t_end: float = 0.340,
    duration: float = 0.250,
) -> Scenario:
    """Run 3: torso deceleration rising to peak_g (g) at t_peak (s), zero at t_end (s)."""
    _positive("ewing-thomas-1972", peak_g=peak_g, t_peak=t_peak, t_end=t_end, duration=duration)
    if not t_peak < t_end:
        raise ScenarioError(f"scenario 'ewing-thomas-1972': t_peak ({t_peak} s) must be before t_end ({t_end} s)")
    return Scenario(
        name="ewing-thomas-1972",
        description=(
            f"Ewing & Thomas (1972), R&G 1979 Run 3: frontal sled deceleration of the torso, "
            f"{peak_g:g} g at {t_peak * 1e3:g} ms, zero at {t_end * 1e3:g} ms, prescribed base"
        ),
        duration=float(duration),
        base="prescribed",
        impact_point=(0.0, 0.0),
        inputs=TriangularDeceleration(float(peak_g) * G0, float(t_peak), float(t_end)),  # g -> m/s²
        params=dict(peak_g=peak_g, t_peak=t_peak, t_end=t_end, duration=duration),
    )


def nbdl_15g(
    subject: str,
    data_dir: str | Path | None = None,
    cfc: float = nbdl.DEFAULT_CFC,
    rot_cfc: float = nbdl.DEFAULT_ROT_CFC,
    duration: float | None = None,
    t1_z: str = nbdl.DEFAULT_T1_Z,
    gravity: bool = True,
    z_cfc: float = nbdl.DEFAULT_Z_CFC,
) -> Scenario:
    """NBDL 15 g frontal sled run of one subject: its T1 channels (nbdl.torso_inputs) drive the
    model's T1, with T2 and T3 riding rigidly with it, under gravity (1 g acts on a volunteer)."""
    name = f"{NBDL_PREFIX}{subject}"
    subj = nbdl.load_subject(subject, data_dir)
    _positive(name, z_cfc=z_cfc)
    try:
        time, u = nbdl.torso_inputs(subj, cfc=cfc, rot_cfc=rot_cfc, t1_z=t1_z, z_cfc=z_cfc)
    except ValueError as exc:
        raise ScenarioError(f"scenario {name!r}: {exc}") from None
    run = subj.duration if duration is None else duration
    _positive(name, duration=run)
    return Scenario(
        name=name,
        description=(
            f"NBDL 15 g frontal volunteer sled run, subject {subj.subject} (Ewing & Thomas 1972): "
            f"T1 x acceleration (CFC {cfc:g}), T1 z from its {t1_z} channel (CFC {z_cfc:g}) and T1 angular "
            f"acceleration (CFC {rot_cfc:g}) drive T1 (T2, T3 rigid with it)"
            + (", gravity on" if gravity else "")
        ),
        duration=float(run),
        base="prescribed",
        impact_point=(0.0, 0.0),
        inputs=SampledInputs(time, u),
        params=dict(cfc=cfc, rot_cfc=rot_cfc, duration=run, t1_z=t1_z, gravity=gravity, z_cfc=z_cfc),
        reference=subj,
        rigid_base="T1",
        gravity=bool(gravity),
    )


#: Built-in scenarios with fixed names -> builder (keyword parameters with defaults).
BUILTINS: dict[str, Callable[..., Scenario]] = {
    "landkof-1976": landkof_1976,
    "huston-1976": huston_1976,
    "ewing-thomas-1972": ewing_thomas_1972,
}

#: Parameters of the NBDL scenarios (besides the subject and data folder).
NBDL_PARAMS: tuple[str, ...] = ("cfc", "rot_cfc", "duration", "t1_z", "gravity", "z_cfc")


# --------------------------------------------------------------------------------------------
# Registry API
# --------------------------------------------------------------------------------------------


def list_scenarios(data_dir: str | Path | None = None) -> list[str]:
    """Names of every scenario: the built-ins, then ``nbdl-15g-<id>`` per subject file.

    Raises ScenarioError if the NBDL data folder does not exist.
    """
    return list(BUILTINS) + [f"{NBDL_PREFIX}{s}" for s in nbdl.list_subjects(data_dir)]


def scenario_params(name: str, data_dir: str | Path | None = None) -> tuple[str, ...]:
    """Parameter names the scenario `name` accepts."""
    if name in BUILTINS:
        return tuple(_builder_params(BUILTINS[name]))
    if name.startswith(NBDL_PREFIX):
        try:
            subjects = nbdl.list_subjects(data_dir)
        except ScenarioError as exc:
            raise ScenarioError(f"scenario {name!r}: {exc}") from None
        if name[len(NBDL_PREFIX) :] in subjects:
            return NBDL_PARAMS
    raise _unknown(name, data_dir)


def get_scenario(name: str, data_dir: str | Path | None = None, **params: Any) -> Scenario:
    """Build the scenario `name` with parameters overriding its defaults (SI units).

    Raises ScenarioError for an unknown name (listing the valid names), an unknown parameter
    (naming it and listing the valid ones), an invalid value or a missing NBDL data folder.
    """
    valid = scenario_params(name, data_dir)
    unknown = sorted(set(params) - set(valid))
    if unknown:
        raise ScenarioError(
            f"scenario {name!r}: unknown parameter(s) {', '.join(unknown)}; valid: {', '.join(valid)}"
        )
    if name in BUILTINS:
        return BUILTINS[name](**params)
    return nbdl_15g(name[len(NBDL_PREFIX) :], data_dir, **params)


def _unknown(name: str, data_dir: str | Path | None) -> ScenarioError:
    """ScenarioError for an unknown scenario name, listing the valid names."""
    try:
        names = list_scenarios(data_dir)
        extra = ""
    except ScenarioError as exc:
        names = list(BUILTINS)
        extra = f" ({exc})"
    return ScenarioError(f"unknown scenario {name!r}; valid: {', '.join(names)}{extra}")


def _builder_params(builder: Callable[..., Scenario]) -> list[str]:
    """Keyword parameter names of a builder function."""
    code = builder.__code__
    return list(code.co_varnames[: code.co_argcount])


def _positive(scenario: str, **values: Any) -> None:
    """Raise ScenarioError unless every value is a positive finite number."""
    for key, value in values.items():
        ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
        if not (ok and math.isfinite(value) and value > 0.0):
            raise ScenarioError(f"scenario {scenario!r}: parameter {key} must be a positive number, got {value!r}")


def _finite(scenario: str, **values: Any) -> None:
    """Raise ScenarioError unless every value is a finite number."""
    for key, value in values.items():
        ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
        if not (ok and math.isfinite(value)):
            raise ScenarioError(f"scenario {scenario!r}: parameter {key} must be a finite number, got {value!r}")


def _point(scenario: str, point: Any) -> tuple[float, float]:
    """Validate an impact point (x, z) in m, head frame."""
    try:
        x, z = (float(v) for v in point)
    except (TypeError, ValueError):
        raise ScenarioError(f"scenario {scenario!r}: impact_point must be (x, z) in m, got {point!r}") from None
    if not (math.isfinite(x) and math.isfinite(z)):
        raise ScenarioError(f"scenario {scenario!r}: impact_point must be finite, got {point!r}")
    return (x, z)
