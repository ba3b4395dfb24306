"""Reading files nobody vetted: bounded sizes, strict UTF-8, bounded nesting, a declarative schema.

Every loader of headneck (parameter files in :mod:`headneck.mechanics.params`, NBDL CSVs in
:mod:`headneck.nbdl`) reads through this module, so a malformed file always ends in the
project's own error (:class:`~headneck.errors.HeadneckError` subclass chosen by the caller) with
one line naming the file and, where there is one, the line, column, element and field. Nothing
else escapes: not ``UnicodeDecodeError``, ``RecursionError``, ``OverflowError``, ``TypeError``.

- :func:`read_text`: at most :data:`MAX_FILE_BYTES`, strict UTF-8 (the first bad byte is named by
  line and column).
- :func:`parse_toml`: TOML (``tomllib``, ``tomli`` on Python 3.10) with the nesting of arrays and
  tables bounded by :data:`MAX_DEPTH` (deeper documents either fail in the parser's recursion or
  in the depth check: both are the same one-line error).
- The schema: :class:`Num`, :class:`Str`, :class:`Bool`, :class:`Vec`, :class:`Table`,
  :class:`Map`, :class:`Array` describe what a document must hold; :func:`validate` checks a
  parsed document against one, converts numbers to float (finite, inside their bounds) and
  builds the objects a :class:`Table` names. A value of the wrong type anywhere is an error
  naming its element and field, never a cast.

Error messages read ``<file>: <element>: <field>: <what>``; values in messages are shortened
(:func:`short`) so that a 10 MB string or a 400-digit integer cannot flood the line.
"""
from __future__ import annotations

import math
import reprlib
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, NoReturn

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from .errors import HeadneckError

#: Largest file a loader reads, bytes (the built-in parameter sets are about 0.25 MB).
MAX_FILE_BYTES: int = 16 * 1024 * 1024
#: Deepest nesting of arrays and tables in a TOML document (the parameter format needs 5).
MAX_DEPTH: int = 32
#: Longest rendering of a value inside an error message, characters.
MAX_SHOWN: int = 60

ErrorType = type[HeadneckError]


_REPR = reprlib.Repr()
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = MAX_SHOWN, MAX_SHOWN, MAX_SHOWN
_REPR.maxlist, _REPR.maxdict, _REPR.maxlevel = 6, 4, 3


def short(x: Any) -> str:
    """A bounded repr of x for messages: long values are cut, huge integers summarised."""
    if isinstance(x, int) and not isinstance(x, bool) and x.bit_length() > 200:
        digits = len(str(abs(x))) if x.bit_length() < 13000 else "thousands of"
        return f"an integer of {digits} digits"
    try:
        text = _REPR.repr(x)
    except ValueError:      # an integer beyond Python's digit limit inside a container
        return f"a {type_name(x)} value"
    return text if len(text) <= MAX_SHOWN else text[:MAX_SHOWN - 4] + " ..."


def clip(text: str, n: int = 200) -> str:
    """text cut to n characters (file names in messages), unquoted."""
    return text if len(text) <= n else text[:n - 4] + " ..."


def type_name(x: Any) -> str:
    """TOML-ish name of a value's type, for messages."""
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array",
            dict: "table"}.get(type(x), type(x).__name__)


# ----------------------------------------------------------------------------------------------
# files
# ----------------------------------------------------------------------------------------------
def read_bytes(path: str | Path, error: ErrorType, what: str = "file",
               max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a file, at most max_bytes (else error naming the size and the limit)."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except (OSError, ValueError) as exc:   # ValueError: a NUL in the name
        reason = getattr(exc, "strerror", None) or exc
        raise error(f"{clip(str(path))}: cannot read {what} ({reason})") from None
    if len(data) > max_bytes:
        raise error(f"{path}: {what} larger than the limit of {max_bytes:,} bytes")
    return data


def decode_utf8(data: bytes, name: str, error: ErrorType, what: str = "file") -> str:
    """Strict UTF-8 text of data (a BOM is dropped); a bad byte is named by line and column."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise error(f"{name}: line {line}, column {col}: {what} is not UTF-8 text "
                    f"(byte 0x{data[exc.start]:02x}); save it as UTF-8") from None


def read_text(path: str | Path, error: ErrorType, what: str = "file",
              max_bytes: int = MAX_FILE_BYTES) -> str:
    """A file's text: bounded size, strict UTF-8; every failure is one line of ``error``."""
    return decode_utf8(read_bytes(path, error, what, max_bytes), str(path), error, what)


def _depth(obj: Any, limit: int) -> int:
    """Nesting depth of lists and dicts in obj (iterative; stops counting past limit)."""
    deepest, stack = 0, [(obj, 1)]
    while stack:
        x, d = stack.pop()
        if isinstance(x, (list, dict)):
            deepest = max(deepest, d)
            if deepest > limit:
                return deepest
            stack.extend((v, d + 1) for v in (x.values() if isinstance(x, dict) else x))
    return deepest


def parse_toml(text: str, name: str, error: ErrorType, max_depth: int = MAX_DEPTH) -> dict:
    """Parse TOML text into a dict; syntax errors, integers Python will not convert, and
    nesting deeper than max_depth are one line of ``error`` naming the file."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{name}: not valid TOML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise error(f"{name}: arrays or tables nested deeper than the limit of {max_depth} "
                    "levels") from None
    except ValueError as exc:   # e.g. an integer beyond Python's digit limit
        raise error(f"{name}: not valid TOML: {' '.join(str(exc).split())[:200]}") from None
    if _depth(raw, max_depth) > max_depth:
        raise error(f"{name}: arrays or tables nested deeper than the limit of {max_depth} levels")
    return raw


# ----------------------------------------------------------------------------------------------
# the schema
# ----------------------------------------------------------------------------------------------
class Spec:
    """A node of a schema: what one value of a document must be."""


@dataclass(frozen=True)
class Num(Spec):
    """A finite real number (TOML integer or float, never a boolean) in [lo, hi], or (lo, hi]
    with ``lo_open`` (a quantity physics needs strictly positive); ``bound`` names the range."""
    lo: float
    hi: float
    bound: str = ""
    lo_open: bool = False


@dataclass(frozen=True)
class Str(Spec):
    """A non-blank string, one of ``choices`` when given."""
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class Bool(Spec):
    """true or false."""


@dataclass(frozen=True)
class Vec(Spec):
    """An array of exactly n items of one spec (``shape`` shows the expected form)."""
    n: int
    item: Spec
    shape: str = ""


@dataclass(frozen=True)
class Table(Spec):
    """A table with required ``fields`` and ``optional`` ones (no other keys). ``build`` turns
    the validated dict into an object. ``label``: the key whose string value names an array
    item in messages (``ligaments[3] ALL.C2_C3``). ``section``: messages name this table by its
    dotted path (``laws.muscle``) and its keys as fields."""
    fields: Mapping[str, Spec]
    optional: Mapping[str, Spec] = field(default_factory=dict)
    build: Callable[[dict], Any] | None = None
    label: str = ""
    section: bool = False


@dataclass(frozen=True)
class Map(Spec):
    """A table of user-chosen names, each holding ``item``; at least ``min_items`` of them."""
    item: Spec
    min_items: int = 0
    what: str = "NAME = ..."


@dataclass(frozen=True)
class Array(Spec):
    """An array (``[[...]]`` for tables) of at least ``min_items`` items of one spec; ``build``
    turns the validated list into an object (e.g. tuple)."""
    item: Spec
    min_items: int = 0
    build: Callable[[list], Any] | None = None


@dataclass(frozen=True)
class _Here:
    """Where a value sits: file, element (or section) and the field path inside it."""
    file: str
    error: ErrorType
    where: str
    fld: tuple[str, ...] = ()

    def fail(self, what: str) -> NoReturn:
        raise self.error(f"{self.file}: {self.where}: {self.path() or '-'}: {what}")

    def path(self) -> str:
        """The field path, ``a.point`` or ``via[1].segment``."""
        return "".join(k if k.startswith("[") or i == 0 else "." + k for i, k in enumerate(self.fld))

    def key(self, k: str) -> "_Here":
        return _Here(self.file, self.error, self.where, self.fld + (k,))

    def section(self) -> "_Here":
        inner = self.path()
        path = inner if self.where == "top level" else f"{self.where}.{inner}" if inner else self.where
        return _Here(self.file, self.error, path or "top level")

    def element(self, label: str) -> "_Here":
        return _Here(self.file, self.error, label)


def validate(spec: Spec, x: Any, file: str, error: ErrorType, where: str = "top level",
             fld: tuple[str, ...] = ()) -> Any:
    """Check x against spec; returns the validated value (floats, lists, dicts, built
    objects). Every mismatch raises ``error`` in one line ``file: where: field: what``."""
    return _check(spec, x, _Here(file, error, where, tuple(fld)))


def number(x: Any, spec: Num, here: _Here) -> float:
    """x as a float inside spec's bounds (integers of any size, no booleans, no NaN/inf)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        here.fail(f"expected a number, got {type_name(x)} {short(x)}")
    try:
        v = float(x)
    except OverflowError:
        here.fail(f"{short(x)} is too large for a float")
    lo_ok = v > spec.lo if spec.lo_open else v >= spec.lo
    if not (math.isfinite(v) and lo_ok and v <= spec.hi):
        rng = f"{'(' if spec.lo_open else '['}{spec.lo:g}, {spec.hi:g}]"
        here.fail(f"{short(x)} outside the physical bounds {rng}"
                  + (f" ({spec.bound})" if spec.bound else ""))
    return v


def _check(spec: Spec, x: Any, here: _Here) -> Any:
    if isinstance(spec, Num):
        return number(x, spec, here)
    if isinstance(spec, Str):
        if not isinstance(x, str) or not x.strip():
            here.fail(f"expected a non-empty string, got {type_name(x)} {short(x)}")
        if spec.choices and x not in spec.choices:
            here.fail(f"{short(x)} is not one of {spec.choices}")
        return x
    if isinstance(spec, Bool):
        if not isinstance(x, bool):
            here.fail(f"expected true or false, got {type_name(x)} {short(x)}")
        return x
    if isinstance(spec, Vec):
        if not isinstance(x, list) or len(x) != spec.n:
            here.fail(f"expected {spec.shape or f'an array of {spec.n}'}, got {short(x)}")
        return [_check(spec.item, v, here) for v in x]
    if isinstance(spec, Array):
        if not isinstance(x, list) or len(x) < spec.min_items:
            here.fail(f"expected an array of at least {spec.min_items} items, got "
                      f"{type_name(x)} {short(x)}" if spec.min_items else
                      f"expected an array, got {type_name(x)} {short(x)}")
        out = [_check(spec.item, v, _item_here(spec.item, v, i, here)) for i, v in enumerate(x)]
        return spec.build(out) if spec.build is not None else out
    if isinstance(spec, Map):
        if not isinstance(x, dict) or len(x) < spec.min_items:
            here.fail(f"expected a table of {spec.what}"
                      + (f" (at least {spec.min_items})" if spec.min_items else "")
                      + ("" if isinstance(x, dict) else f", got {type_name(x)} {short(x)}"))
        for k in x:
            if not isinstance(k, str) or not k.strip():
                here.fail(f"name {short(k)} is not a non-empty string")
        return {k: _check(spec.item, v, here.key(k)) for k, v in x.items()}
    if isinstance(spec, Table):
        return _table(spec, x, here)
    raise AssertionError(spec)  # pragma: no cover


def _item_here(spec: Spec, v: Any, i: int, here: _Here) -> _Here:
    """Messages about array item i: ``kind[i] <label>`` for labelled tables."""
    if isinstance(spec, Table) and spec.label:
        name = v.get(spec.label) if isinstance(v, dict) else None
        shown = name[:MAX_SHOWN] if isinstance(name, str) and name.strip() else "?"
        return here.element(f"{here.section().where}[{i}] {shown}")
    return here.key(f"[{i}]")


def _table(spec: Table, x: Any, here: _Here) -> Any:
    if not isinstance(x, dict):
        here.fail(f"expected a table, got {type_name(x)} {short(x)}")
    inner = here.section() if spec.section else here
    keys = set(spec.fields) | set(spec.optional)
    unknown = [k for k in x if k not in keys]
    if unknown:
        inner.fail(f"unknown key(s) {short(sorted(map(str, unknown)))}; valid: {sorted(keys)}")
    missing = sorted(set(spec.fields) - set(x))
    if missing:
        inner.fail(f"missing key(s) {missing}")
    out = {k: _check(s, x[k], inner.key(k)) for k, s in spec.fields.items()}
    out.update({k: _check(s, x[k], inner.key(k)) for k, s in spec.optional.items() if k in x})
    return spec.build(out) if spec.build is not None else out
