"""Inputs, scale parameters and units of the FMU variables (shared by the slave and
build/build_fmus.py).

Output names, units and descriptions come from the library (``Simulator.output_names``,
``output_units``, ``output_descriptions``); this module declares the inputs and scale factors
and turns unit strings into FMI ``UnitDefinitions``.
"""
from __future__ import annotations

import math
import re

try:  # the library bundled in the FMU, where the build puts one beside this module
    from .headneck.mechanics.params import SCALE_FACTORS
except ImportError:  # the source tree and the build: the installed library
    from headneck.mechanics.params import SCALE_FACTORS

# Inputs and parameters: name -> (unit, description). Units are declared in UnitDefinitions.
INPUTS = (
    ("torso.ax", "m/s2", "Torso (T3) linear acceleration, x (anterior), global frame"),
    ("torso.az", "m/s2", "Torso (T3) linear acceleration, z (superior), global frame"),
    ("torso.alpha", "rad/s2", "Torso (T3) angular acceleration about +y, flexion positive"),
    ("impact.Fx", "N", "Impact force on the head, x component (anterior), global frame"),
    ("impact.Fz", "N", "Impact force on the head, z component (superior), global frame"),
    ("excitation.flexors", "1", "Flexor excitation (0-1, drives the activation dynamics) of a set with Hill muscles when "
     "activation_mode = external (the run starts at the built-in rest: feed the activation.* outputs at t = 0 to hold it); ignored by the built-in reflex"),
    ("excitation.extensors", "1", "Extensor excitation (0-1, drives the activation dynamics) of a set with Hill muscles when "
     "activation_mode = external (the run starts at the built-in rest: feed the activation.* outputs at t = 0 to hold it); ignored by the built-in reflex"),
)

#: String parameters: name -> (default, description).
STRINGS = {
    "parameter_set": ("reber1979", "Built-in parameter set: reber1979 (the paper's model) or active "
                      "(Hill muscles with reflex, toe-and-linear ligaments); ignored when "
                      "parameter_file is set"),
    "parameter_file": ("", "Path of a TOML parameter file (headneck format); empty = parameter_set"),
    "options": ("", "Optional element groups switched on (+NAME or NAME) or off (-NAME), comma "
                "separated, e.g. +extension_stops,-chin_chest_contact; empty = the set's own"),
    "activation_mode": ("reflex", "reflex (the set's built-in reflex drives the Hill muscles) or "
                        "external (the inputs excitation.flexors / excitation.extensors do)"),
}

#: The scale-factor parameters: the library's one table (headneck.mechanics.params.SCALE_FACTORS), as
#: (FMU name, description, [(kind, field, structure-or-None), ...]).
SCALES = tuple((f.name, f.description, list(f.targets)) for f in SCALE_FACTORS)

# ---- units -------------------------------------------------------------------------------------
# SI base exponents in FMI order: kg, m, s, A, K, mol, cd, rad; plus a factor to SI.
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
_SYMBOLS = {
    "kg": ((1, 0, 0, 0, 0, 0, 0, 0), 1.0), "m": ((0, 1, 0, 0, 0, 0, 0, 0), 1.0),
    "s": ((0, 0, 1, 0, 0, 0, 0, 0), 1.0), "A": ((0, 0, 0, 1, 0, 0, 0, 0), 1.0),
    "K": ((0, 0, 0, 0, 1, 0, 0, 0), 1.0), "mol": ((0, 0, 0, 0, 0, 1, 0, 0), 1.0),
    "cd": ((0, 0, 0, 0, 0, 0, 1, 0), 1.0), "rad": ((0, 0, 0, 0, 0, 0, 0, 1), 1.0),
    "N": ((1, 1, -2, 0, 0, 0, 0, 0), 1.0), "Pa": ((1, -1, -2, 0, 0, 0, 0, 0), 1.0),
    "J": ((1, 2, -2, 0, 0, 0, 0, 0), 1.0), "W": ((1, 2, -3, 0, 0, 0, 0, 0), 1.0),
    "Hz": ((0, 0, -1, 0, 0, 0, 0, 0), 1.0),
    "mm": ((0, 1, 0, 0, 0, 0, 0, 0), 1e-3), "ms": ((0, 0, 1, 0, 0, 0, 0, 0), 1e-3),
    "kN": ((1, 1, -2, 0, 0, 0, 0, 0), 1e3), "kPa": ((1, -1, -2, 0, 0, 0, 0, 0), 1e3),
    "MPa": ((1, -1, -2, 0, 0, 0, 0, 0), 1e6), "deg": ((0, 0, 0, 0, 0, 0, 0, 1), math.pi / 180),
    "g": ((1, 0, 0, 0, 0, 0, 0, 0), 1e-3),
}
_DIMENSIONLESS = {"", "1", "-", "none", "rel", "ratio"}
_SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")


def parse_unit(text: str) -> tuple[tuple[int, ...], float]:
    """SI base exponents (kg, m, s, A, K, mol, cd, rad) and factor of a unit string.

    Accepts e.g. ``m/s2``, ``m/s^2``, ``m/s²``, ``N.m``, ``N*m``, ``N m``, ``rad/s2``, ``Pa``,
    ``1``. Raises ValueError for anything else (the build then fails loudly).
    """
    t = text.strip()
    if t in _DIMENSIONLESS:
        return (0,) * 8, 1.0
    t = t.translate(_SUPERSCRIPT).replace("·", ".").replace("*", ".").replace("^", "")
    if t == "Nm":
        t = "N.m"
    exps = [0] * 8
    factor = 1.0
    for k, part in enumerate(t.split("/")):
        sign = 1 if k == 0 else -1
        for tok in re.split(r"[.\s]+", part.strip()):
            if not tok or tok == "1":
                continue
            m = re.fullmatch(r"([A-Za-z]+)(-?\d+)?", tok)
            if m is None or m.group(1) not in _SYMBOLS:
                raise ValueError(f"unit {text!r}: unknown symbol {tok!r}")
            e, f = _SYMBOLS[m.group(1)]
            p = sign * int(m.group(2) or 1)
            exps = [a + p * b for a, b in zip(exps, e)]
            factor *= f ** p
    return tuple(exps), factor


def unit_definition(text: str) -> dict:
    """Attributes of <BaseUnit> for a unit (only non-zero exponents, factor if not 1)."""
    exps, factor = parse_unit(text)
    attrs = {b: str(e) for b, e in zip(_BASE, exps) if e}
    if factor != 1.0:
        attrs["factor"] = repr(factor)
    return attrs


def fmi_unit_name(text: str) -> str:
    """The unit name used in the model description (dimensionless -> '1')."""
    t = text.strip()
    return "1" if t in _DIMENSIONLESS else t

#: Declared outputs a parameter set may lack (its optional groups off, no activation drives):
#: they read 0 with such a set.
OPTIONAL_OUTPUTS = ("endplate.", "chin_chest.", "posterior_stop.", "activation.")
