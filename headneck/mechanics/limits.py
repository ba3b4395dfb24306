"""Resource bounds of one run: the limits in one place, checked before anything is allocated.

:func:`headneck.mechanics.simulator.simulate` (and so ``headneck run``) refuses a run whose RK steps or
whose arrays (the inputs sampled at every stage, the recorded states and outputs) would exceed
:data:`MAX_STEPS` or :data:`MAX_RUN_MB`, with one line saying how large it would be. The FMU
bounds each ``fmi2DoStep`` on its own (``MAX_SUBSTEPS`` in the slave) and records nothing.
"""
from __future__ import annotations

import math

from ..errors import ResourceLimitError, SimulationError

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

