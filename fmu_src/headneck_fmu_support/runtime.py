"""Run-time environment of the HeadNeck FMU and status reporting to its binary.

Which Python the FMU uses:

* In a Python host (fmpy, libcosimpy, PyFMI, ...) pythonfmu runs the slave in the host's own
  interpreter, so the host's environment must provide numpy, scipy and numba
  (``resources/requirements.txt``; ``pythonfmu deploy -f HeadNeck.fmu`` installs them). The
  ``headneck`` package itself is bundled in ``resources/headneck_fmu_support/headneck`` and
  always used, whatever ``headneck`` the host has or imported.
* In a C host (libcosim's C API, fmusim, a plain C program) the FMU's binary loads the libpython
  the FMU was built with and sets its home (see build/fmu_shim.c); this module then adds the
  site-packages of the environment the FMU was built in (recorded in ``manifest.json``), so numpy,
  scipy and numba come from there.
* Point it elsewhere with ``HEADNECK_FMU_SITE_PACKAGES`` (os.pathsep-separated directories, added
  before the recorded ones), ``HEADNECK_FMU_LIBPYTHON`` and ``HEADNECK_FMU_PYTHONHOME``.

This module must not import numpy: it runs before the environment is set up.
"""
from __future__ import annotations

import ctypes
import importlib.util
import json
import os
import site
import sys

MANIFEST_NAME = "manifest.json"
_HERE = os.path.dirname(os.path.abspath(__file__))
_REPORTERS: dict[str, object] = {}

# FMI 2.0 status codes
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4


def load_manifest(resources: str | None = None) -> dict:
    """The build-time manifest (outputs, units, environment, default parameter set) of the FMU
    whose ``resources`` folder is given (default: this package's); {} when absent (at build
    time)."""
    here = os.path.join(resources, os.path.basename(_HERE)) if resources else _HERE
    path = os.path.join(here, MANIFEST_NAME)
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except FileNotFoundError:
        return {}


def _missing(modules) -> list[str]:
    return [m for m in modules if m not in sys.modules and importlib.util.find_spec(m) is None]


def _add_first(dirs: list[str]) -> list[str]:
    """Put directories at the front of sys.path (after the FMU's resources) and run their .pth."""
    added = [p for p in dirs if os.path.isdir(p) and p not in sys.path]
    for p in reversed(added):
        sys.path.insert(1, p)
    for p in added:
        site.addsitedir(p)  # .pth files (the directory itself is already on sys.path)
    return added


def ensure_environment(manifest: dict) -> list[str]:
    """Make numpy and numba importable; return the directories added to sys.path.

    Order: HEADNECK_FMU_SITE_PACKAGES first; then, if the FMU's binary started the interpreter
    (a C host) or the modules are missing, the build environment's site-packages (same Python
    minor version only), ahead of the interpreter's own site-packages.
    """
    needed = manifest.get("runtime_modules", ["numpy", "numba"])
    added = _add_first([p for p in os.environ.get("HEADNECK_FMU_SITE_PACKAGES", "").split(os.pathsep) if p])
    if added or (not embedded_by_shim(manifest) and not _missing(needed)):
        return added
    env = manifest.get("environment", {})
    if tuple(env.get("python_version", ())[:2]) == tuple(sys.version_info[:2]):
        added += _add_first(list(env.get("site_packages", [])))
    return added


def _shim(model_identifier: str, resources: str | None = None):
    resources = resources or os.path.dirname(_HERE)
    path = os.path.normpath(os.path.join(resources, os.pardir, "binaries", "linux64",
                                         model_identifier + ".so"))
    if not sys.platform.startswith("linux") or not os.path.isfile(path):
        return None
    try:  # RTLD_NOLOAD: only the very binary the host has loaded
        return ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_LAZY)
    except OSError:
        return None


_MESSAGE_FNS: dict[tuple, object] = {}
_FAULT_FNS: dict[tuple, object] = {}
_ATTACH_FNS: dict[tuple, object] = {}


class FastBlock(ctypes.Structure):
    """The shim's shared block of one instance (see Fast in build/fmu_shim.c)."""
    _fields_ = [("in_fast", ctypes.c_int), ("out_valid", ctypes.c_int), ("n_in", ctypes.c_int),
                ("out_vr0", ctypes.c_int), ("n_out", ctypes.c_int),
                ("inputs", ctypes.POINTER(ctypes.c_double)), ("outputs", ctypes.POINTER(ctypes.c_double))]


def attach(resources: str | None, model_identifier: str, n_in: int, out_vr0: int, n_out: int):
    """The shim's fast-path block of the instance being created or called, or None (no shim).

    Returns (block, inputs, outputs) with inputs/outputs as numpy views of the shim's arrays.
    """
    if not resources:
        return None
    key = (os.path.normpath(resources), model_identifier)
    if key not in _ATTACH_FNS:
        fn = None
        lib = _shim(model_identifier, resources)
        if lib is not None:
            try:
                fn = lib.headneck_fmu_attach
                fn.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int]
                fn.restype = ctypes.POINTER(FastBlock)
            except AttributeError:
                fn = None
        _ATTACH_FNS[key] = fn
    fn = _ATTACH_FNS[key]
    if fn is None:
        return None
    ptr = fn(n_in, out_vr0, n_out)
    if not ptr:
        return None
    import numpy as np  # the environment is set up by now
    block = ptr.contents
    return (block, np.ctypeslib.as_array(block.inputs, shape=(n_in,)),
            np.ctypeslib.as_array(block.outputs, shape=(n_out,)))


def message_reporters() -> list:
    """headneck_fmu_report_message of every shim seen so far (for code without an instance)."""
    return [f for f in _MESSAGE_FNS.values() if f is not None]


def embedded_by_shim(manifest: dict) -> bool:
    """True when the FMU's binary started this interpreter (the FMU runs in a C host)."""
    lib = _shim(manifest.get("model_identifier", "HeadNeck"))
    try:
        return bool(lib is not None and lib.headneck_fmu_embedded_python())
    except AttributeError:
        return False


def missing_modules(manifest: dict) -> list[str]:
    return _missing(manifest.get("runtime_modules", ["numpy", "scipy", "numba"]))


def reporter(resources: str | None, model_identifier: str):
    """A callable status -> None telling the FMU's binary (the shim) the status of this call.

    Without the shim (pythonfmu's binary loaded directly, or the class used from Python) it is a
    no-op and errors surface as fmi2Discard from doStep only.
    """
    if not resources:
        return None
    key = (os.path.normpath(resources), model_identifier)
    if key in _REPORTERS:
        return _REPORTERS[key]
    fn = None
    lib = _shim(model_identifier, resources)
    if lib is not None:
        try:
            fn = lib.headneck_fmu_report_status
            fn.argtypes = [ctypes.c_int]
            fn.restype = None
            msg_fn = lib.headneck_fmu_report_message
            msg_fn.argtypes = [ctypes.c_int, ctypes.c_char_p]
            msg_fn.restype = None
            _MESSAGE_FNS[key] = msg_fn
        except AttributeError:
            fn = None
    _REPORTERS[key] = fn
    if lib is not None:
        try:
            fault = lib.headneck_fmu_report_fault
            fault.argtypes, fault.restype = [], None
            _FAULT_FNS[key] = fault
        except AttributeError:
            pass
    return fn


def fault_reporter(resources: str | None, model_identifier: str):
    """A callable () -> None telling the shim that the current call leaves the instance unusable
    (it then enters the FMI error state), or None without the shim."""
    if not resources:
        return None
    reporter(resources, model_identifier)
    return _FAULT_FNS.get((os.path.normpath(resources), model_identifier))
