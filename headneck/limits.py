"""Resource bounds of one run: the limits in one place, checked before anything is allocated.

:func:`headneck.mechanics.simulator.simulate` (and so ``headneck run``) refuses a run whose RK steps or
whose arrays (the inputs sampled at every stage, the recorded states and outputs) would exceed
:data:`MAX_STEPS` or :data:`MAX_RUN_MB`, with one line saying how large it would be. The FMU
bounds each ``fmi2DoStep`` on its own (``MAX_SUBSTEPS`` in the slave) and records nothing.
:func:`check_cosim` applies the same limits to a co-simulation run (crashsim: its communication
steps, each FMU's substeps over the run, the master's records), before anything is built.
"""
from __future__ import annotations

import math

from .errors import ResourceLimitError, SimulationError

#: Most RK steps one run may take (at about 20 µs a step, some 3 minutes of computing).
MAX_STEPS: int = 10_000_000
#: Most memory one run's arrays may take, MB (10^6 bytes): inputs at every stage, records.
MAX_RUN_MB: float = 2000.0
#: Bytes per RK stage of the input arrays simulate builds: the stage time, the scenario's five
#: inputs and the padded input row (1 + 5 + 7 float64).
BYTES_PER_STAGE: int = 8 * (1 + 5 + 7)


def run_size(duration: float, dt: float, record_dt: float, n_state: int, n_outputs: int,
             n_inputs: int = 7, stages: int = 4) -> tuple[float, float]:
    """(RK steps, MB of arrays) of a run of ``duration`` s at step dt, recording every
    record_dt the state (n_state), the outputs (n_outputs) and the inputs (n_inputs). Floats:
    inf where the numbers do not fit (dt = 5e-324)."""
    steps = duration / dt
    every = record_dt / dt
    records = steps / (every if math.isfinite(every) and every > 1.0 else 1.0) + 1.0
    nbytes = steps * stages * BYTES_PER_STAGE + records * 8 * (1 + n_state + n_outputs + n_inputs)
    return steps, nbytes / 1e6


def check_run(duration: float, dt: float, record_dt: float, n_state: int, n_outputs: int,
              n_inputs: int = 7, stages: int = 4) -> int:
    """The number of RK steps of the run, or ResourceLimitError (one line: steps, MB and the
    limits) if it exceeds MAX_STEPS or MAX_RUN_MB, or if dt is longer than the run."""
    for name, v in (("duration", duration), ("dt", dt), ("record_dt", record_dt)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise SimulationError(f"{name} must be a positive finite number of seconds, got {v!r}")
    steps, mb = run_size(duration, dt, record_dt, n_state, n_outputs, n_inputs, stages)
    if not (math.isfinite(steps) and steps <= MAX_STEPS and math.isfinite(mb) and mb <= MAX_RUN_MB):
        raise ResourceLimitError(
            f"a run of {duration:g} s at dt {dt:g} s needs {steps:.3g} RK steps (limit "
            f"{MAX_STEPS:,}) and {mb:.3g} MB of input and record arrays (limit {MAX_RUN_MB:,.0f} MB); "
            "shorten the run or use a larger dt / record_dt")
    if round(steps) < 1:
        raise SimulationError(f"dt {dt:g} s is longer than the run ({duration:g} s): no step to take")
    if record_dt > duration:
        raise SimulationError(f"record_dt {record_dt:g} s is longer than the run ({duration:g} s)")
    return int(round(steps))



#: Bytes a co-simulation master (crashsim) holds per recorded value: the Python float of a
#: step's row, its list slot and the final float64 array.
COSIM_BYTES_PER_VALUE: int = 40


def check_cosim(duration: float, step: float, n_columns: int = 0,
                substeps: dict[str, float] | None = None) -> int:
    """The communication steps of a co-simulation run of ``duration`` s at ``step`` s, or
    ResourceLimitError (one line with the numbers and the limits) if the steps, any
    component's internal substeps over the run (``substeps``: name -> substep, s) exceed
    MAX_STEPS, or the records (steps + 1 rows of ``n_columns`` values) exceed MAX_RUN_MB."""
    for name, v in (("duration", duration), ("step", step), *(substeps or {}).items()):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise SimulationError(f"{name} must be a positive finite number of seconds, got {v!r}")
    steps = duration / step
    mb = (steps + 1.0) * n_columns * COSIM_BYTES_PER_VALUE / 1e6
    if not (steps <= MAX_STEPS and mb <= MAX_RUN_MB):
        raise ResourceLimitError(
            f"a run of {duration:g} s in communication steps of {step:g} s needs {steps:.3g} steps "
            f"(limit {MAX_STEPS:,})" + (f" and {mb:.3g} MB of records of {n_columns} columns "
                                         f"(limit {MAX_RUN_MB:,.0f} MB)" if n_columns else "")
            + "; shorten the run or use a larger step")
    for name, h in (substeps or {}).items():
        n = duration / h
        if not n <= MAX_STEPS:
            raise ResourceLimitError(
                f"a run of {duration:g} s needs {n:.3g} substeps of {name} ({h:g} s each; limit "
                f"{MAX_STEPS:,}); shorten the run or use a larger substep")
    return int(round(steps))
