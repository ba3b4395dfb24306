"""headneck: the Reber & Goldsmith (1979) planar head-neck model as a data-driven library.

The package is grouped in rooms (docs/architecture.md has the diagram of who imports whom):

* ``headneck.mechanics``: the model and its numerics: parameter files and the scale table
  (``params``), law constants by name (``laws``), run-size bounds (``limits``), the compiled
  model (``model``), the numba kernels (``kinematics``, ``elements``, ``facets``, ``dynamics``,
  ``integrators``), the ``simulator`` and its ``outputs``, the verification helpers (``energy``,
  ``reference``);
* ``headneck.analysis``: recorded signals only, never the model or numba: the run report and the
  one result type (``report``), injury ``criteria``, SAE J211 ``filters``, ``tissue`` loads, the
  figures (``plotting``, ``plotjobs``) and JSON (``serialize``);
* ``headneck.validation``: the validation report against the paper and the NBDL volunteers;
* at the top: the command line (``cli``), the built-in inputs (``scenarios``, ``nbdl``), the
  errors (``errors``), the reader of untrusted files (``schema``) and the numpy point
  kinematics of all non-kernel code (``points``); ``data/`` holds the parameter sets and the
  NBDL records.

SI units throughout. The names below are imported when first used (PEP 562), so that
``import headneck.analysis.report`` or ``headneck.analysis.plotting`` does not load numba and the
kernels.

The flat module paths of before the regrouping (``headneck.params``, ``headneck.simulator``,
``headneck.report``, ...) still import: they are the same module objects as the new ones
(``headneck.params is headneck.mechanics.params``), for code written against them. The project's
own code uses the new paths.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
from typing import Any

from .errors import HeadneckError, ParameterError, ScenarioError, SimulationError

#: Public name -> the module that defines it.
_LAZY = {"Model": "mechanics.model", "compile_model": "mechanics.model",
         "ParameterSet": "mechanics.params", "load_parameters": "mechanics.params",
         "scale": "mechanics.params", "DEFAULT_DT": "mechanics.model",
         "Result": "analysis.report", "Simulator": "mechanics.simulator",
         "simulate": "mechanics.simulator"}

#: Module paths of before the regrouping -> the module's path now (relative to the package).
MOVED = {name: f"mechanics.{name}" for name in (
    "params", "laws", "model", "kinematics", "elements", "facets", "dynamics",
    "integrators", "simulator", "outputs", "energy", "reference")}
MOVED.update({name: f"analysis.{name}" for name in (
    "report", "criteria", "filters", "tissue", "plotting", "plotjobs", "serialize")})

__all__ = ["HeadneckError", "ParameterError", "ScenarioError", "SimulationError", *_LAZY]
__version__ = "0.1.0"


class _MovedModule(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``<package>.<old>`` as the module ``<package>.<new>`` of :data:`MOVED` (the same
    object in ``sys.modules`` under both names). Keyed on this package's own name, so the copy
    bundled in HeadNeck.fmu (``headneck_fmu_support.headneck``) maps its own names only."""

    def __init__(self, package: str) -> None:
        self.prefix = package + "."

    def find_spec(self, fullname: str, path: Any = None, target: Any = None):
        if fullname.startswith(self.prefix) and fullname[len(self.prefix):] in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        module = importlib.import_module(self.prefix + MOVED[spec.name[len(self.prefix):]])
        spec.loader_state = module.__spec__   # the import system overwrites __spec__: restored
        return module

    def exec_module(self, module) -> None:  # the module ran under its new name
        module.__spec__ = module.__spec__.loader_state


if not any(isinstance(f, _MovedModule) and f.prefix == __name__ + "." for f in sys.meta_path):
    sys.meta_path.append(_MovedModule(__name__))


def __getattr__(name: str) -> Any:
    if name in MOVED:   # headneck.params of before the regrouping: the moved module
        return importlib.import_module(f".{name}", __name__)
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
