"""Adaptive reference solution (scipy ``solve_ivp``, tight tolerances) for verifying the fixed-step
RK4 integration. Same kernel (``dynamics.rhs``), inputs evaluated at the solver's own times."""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from .dynamics import N_INPUTS, Options, rhs
from ..errors import SimulationError
from .integrators import make_scratch
from .model import Model


def solve_reference(model: Model, inputs: Callable[[np.ndarray], np.ndarray], duration: float,
                    t_eval: np.ndarray, y0: np.ndarray | None = None, gravity: bool = False,
                    impact_point: Sequence[float] = (0.0, 0.0), base: str = "prescribed",
                    rtol: float = 1e-10, atol: float = 1e-12, method: str = "DOP853",
                    options: Options | None = None) -> np.ndarray:
    """States (len(t_eval), n_state) from an adaptive integration of the model equations
    (``options``: the kernel options, default from gravity, impact_point and base)."""
    A = model.arrays
    S = make_scratch(A, 1)
    if y0 is None:
        from .simulator import initial_state
        y0 = initial_state(model)
    ix, iz = (float(v) for v in impact_point)
    O = options if options is not None else Options(ix, iz, gravity, base == "free", 1, False)

    def f(t, y):
        if not np.all(np.isfinite(y)):      # a rejected trial step: make the solver shrink h
            return np.full_like(y, np.inf)
        u = np.zeros(N_INPUTS)
        v = np.asarray(inputs(np.array([t])), dtype=float).reshape(-1)
        u[:v.size] = v
        dy = np.empty_like(y)
        rhs(y, u, O, A, S, dy)
        return dy

    with np.errstate(invalid="ignore", over="ignore"):   # rejected trial steps (see f)
        sol = solve_ivp(f, (0.0, duration), np.asarray(y0, dtype=float), method=method,
                        t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise SimulationError(f"reference solution failed: {sol.message}")
    return sol.y.T
