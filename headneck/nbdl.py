"""NBDL 15 g frontal volunteer data (Ewing & Thomas 1972): loading and the torso drive.

Data
----
One CSV file per subject, ``subject-<id>.csv``, in the package data folder
``headneck/data/nbdl-15g-frontal/`` (a copy of the shared data set; see its README.md). The files
hold T1 and head-CG kinematics sampled at 0.5 ms from 0 to 299 ms (NHTSA Biomechanics Test
Database, resampled by Hartlen & Cronin 2022). `load_subject` converts every channel to SI:
g -> m/s² (g = 9.80665 m/s², standard gravity), mm -> m, deg -> rad.

Frames
------
The source does not document its axes. The data's axes (x forward, z up, rotation about the
lateral axis positive in flexion, as the README reads the sign pattern) are taken as-is as the
model's global frame (x anterior, z superior, flexion positive about +y): no sign change and no
rotation is applied. Two checks support reading the T1 accelerations as kinematic accelerations
in a sled-fixed (non-rotating) frame rather than in the rotating T1 anatomical frame: the double
time integral of the raw T1 z acceleration reproduces the t1_z displacement channel within
0.2 mm over the whole run for every subject, and the accelerations are zero at rest (no 1 g
offset). T1 x displacement, by contrast, is relative to the sled (it stays below 0.11 m while the
integral of T1 x acceleration reaches about -3 m), so T1 x acceleration is the absolute
(sled plus occupant) acceleration: its integral is the ΔV of about -17 m/s (literature.md 2a).

The head displacement channels are a different quantity from the T1 ones: head_x and head_z are
the head CG's displacement **relative to T1**, not to the sled. Each equals the double time
integral of the head minus the T1 acceleration channel within 0.6 mm over the whole 0-299 ms for
every subject (`head_relative_from_accelerations`; head minus t1 displacement, by contrast, is
off by up to 83-105 mm in x and 80-192 mm in z, i.e. by t1_x and t1_z themselves). They are
therefore compared as recorded with the model's head-minus-T1 displacement in the global axes
(`headneck.validation.cases.nbdl_traces`); subtracting t1_x or t1_z from them would take T1's
sled-relative motion off a second time. head_rot, by contrast, is absolute: it is the double
integral of head_alpha (within 3-8°), and head_rot − t1_rot is the rotation relative to T1.

Torso drive (`torso_inputs`)
----------------------------
T1 is taken as rigidly joined to T3 and the torso (the README's reading), so the T1 channels
drive the model's base segment T3 directly; the offset between the T1 and T3 points is ignored
(at about 0.04 m and 600 rad/s² it would change the linear acceleration by about 2.5 g).

- torso.ax: the T1 x accelerometer, filtered with the SAE J211-1 CFC filter
  (`headneck.analysis.filters.cfc_filter`: 4-pole phaseless Butterworth, ends extended by point
  reflection over 10 ms) at CFC 20 (`cfc`). SAE J211-1's recommendations give sled acceleration
  CFC 60 (Appendix E, recalled, not re-read; it lists spine accelerations under CFC 180), and
  NIC uses CFC 60 for T1 x (literature.md section 4); the default is lower because the T1 x
  channel rings at 40-80 Hz through the T1 mount's jolt near 100 ms: its content above CFC 20 is
  largest at the sample of the z jolt in 1635 and 1644 (98.5 and 96.0 ms) and within 6 ms of it
  in 1637 and 1639, and it is 17-23 % of the channel's energy over 50-250 ms, where the head's
  accelerometers carry 4-10 % (`mount_jolt`, `energy_shares`; docs/validation.md section 2).
  The filter keeps the velocity change (-16.7 ... -17.4 m/s, to 0.04 m/s) and takes 4-6 g off
  the first trough at 82-88 ms, where the ringing starts (1.3 g in 1639).
- torso.az: T1 z from its displacement channel (`t1_z`), filtered at CFC 20 (`z_cfc`) and
  differentiated twice, against the same jolt; or from the accelerometer, filtered at `z_cfc`.
  The jolt swings the accelerometer by +88/-63 g in 1635 even after CFC 60 (raw +108/-71 g) and
  the displacement by 10-18 mm in 12 ms, while the head feels nothing of it. The spikes
  alternate in sign within a few ms, so they move T1 little (the CFC 60 T1 z acceleration
  integrates twice to the t1_z channel within 0.5 mm), but they would act on the neck as a short
  vertical shake; CFC 20 damps them (1635: +25/-18 g).
- torso.alpha: the T1 rotation (deg -> rad) is filtered with CFC 60, then differentiated twice
  with second-order central differences (`headneck.analysis.filters.differentiate`;
  second-order one-sided differences at the two end samples). CFC 60 is kept: the rotation channel is already smooth
  (about 20° over 150 ms), and a lower class changes the angular acceleration only at the places
  where the data themselves have slope breaks. The largest is subject 1639's onset at 75.5 ms,
  where the rotation rate jumps from 0 to 1.6 rad/s in one sample (the source zero-filled the
  samples before it). CFC 60 turns that jump into a spike of about 1.2·10³ rad/s² over a few ms;
  CFC 20 gives 0.66·10³. The rotation the model integrates from it is the same either way: the
  double time integral of the CFC 60 angular acceleration reproduces t1_rot within 0.04° for
  every subject (CFC 20: within 0.3°). Pass ``rot_cfc`` to change the class.
- impact.Fx, impact.Fz: zero (no impact force in a sled run).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from headneck.errors import ScenarioError
from headneck.analysis.filters import cfc_filter, differentiate, energy_above, integrate
from headneck.schema import read_text, short

#: Standard gravity, m/s² (CGPM 1901; ISO 80000-3), used to convert g to m/s².
G0: float = 9.80665

#: Package data folder of the NBDL 15 g frontal subject files.
DEFAULT_DATA_DIR: Path = Path(__file__).resolve().parent / "data" / "nbdl-15g-frontal"

#: Default filter classes of the torso drive (SAE J211-1 CFC, Hz); see the module docstring.
DEFAULT_CFC: float = 20.0     # T1 x channel: the T1 mount's jolt is in x too (docs/validation.md section 2)
DEFAULT_ROT_CFC: float = 60.0
DEFAULT_Z_CFC: float = 20.0   # T1 z channel: against the T1 mount's jolt (docs/validation.md section 2)

#: CSV column -> (NBDLSubject field, factor to SI).
COLUMNS: dict[str, tuple[str, float]] = {
    "time_s": ("time", 1.0),
    "t1_ax_g": ("t1_ax", G0),
    "t1_az_g": ("t1_az", G0),
    "t1_x_mm": ("t1_x", 1e-3),
    "t1_z_mm": ("t1_z", 1e-3),
    "t1_rot_deg": ("t1_rot", math.pi / 180.0),
    "head_ax_g": ("head_ax", G0),
    "head_az_g": ("head_az", G0),
    "head_alpha_rad_s2": ("head_alpha", 1.0),
    "head_x_mm": ("head_x", 1e-3),
    "head_z_mm": ("head_z", 1e-3),
    "head_rot_deg": ("head_rot", math.pi / 180.0),
}

_PREFIX = "subject-"
_SUFFIX = ".csv"


@dataclass(frozen=True, eq=False)
class NBDLSubject:
    """One NBDL subject's T1 and head kinematics, SI units, arrays of shape (n,).

    time (s); t1_ax, t1_az (m/s²); t1_x, t1_z (m, relative to the sled); t1_rot (rad, flexion
    positive); head_ax, head_az (m/s²); head_alpha (rad/s²); head_x, head_z (m); head_rot (rad).
    """

    subject: str
    path: Path
    time: np.ndarray
    t1_ax: np.ndarray
    t1_az: np.ndarray
    t1_x: np.ndarray
    t1_z: np.ndarray
    t1_rot: np.ndarray
    head_ax: np.ndarray
    head_az: np.ndarray
    head_alpha: np.ndarray
    head_x: np.ndarray
    head_z: np.ndarray
    head_rot: np.ndarray

    @property
    def dt(self) -> float:
        """Sampling interval, s."""
        return float(self.time[1] - self.time[0])

    @property
    def duration(self) -> float:
        """Time of the last sample, s."""
        return float(self.time[-1])


def data_folder(data_dir: str | Path | None = None) -> Path:
    """Return the subject folder: data_dir, or the package's NBDL folder when None."""
    return DEFAULT_DATA_DIR if data_dir is None else Path(data_dir)


def list_subjects(data_dir: str | Path | None = None) -> list[str]:
    """Sorted subject ids, one per ``subject-<id>.csv`` in the folder.

    Raises ScenarioError if the folder does not exist.
    """
    folder = data_folder(data_dir)
    if not folder.is_dir():
        raise ScenarioError(f"NBDL data folder not found: {folder}")
    ids = [p.name[len(_PREFIX) : -len(_SUFFIX)] for p in folder.glob(f"{_PREFIX}*{_SUFFIX}")]
    return sorted(i for i in ids if i)


def load_subject(subject: str | int, data_dir: str | Path | None = None) -> NBDLSubject:
    """Load one subject (id such as "1635", or "subject-1635") in SI units.

    Raises ScenarioError if the folder or the subject file is missing (the message names the
    subject, the folder and the available subjects) or if the file is malformed (the message
    names the file, the column and, for a bad value, the line).
    """
    sid = _subject_id(subject)
    folder = data_folder(data_dir)
    available = list_subjects(folder)
    path = folder / f"{_PREFIX}{sid}{_SUFFIX}"
    if not path.is_file():
        raise ScenarioError(
            f"NBDL subject {sid!r} not found in {folder}; available: {', '.join(available) or 'none'}"
        )
    columns = _read_columns(path)
    _check_time(path, columns["time_s"])
    fields = {COLUMNS[name][0]: values * COLUMNS[name][1] for name, values in columns.items()}
    return NBDLSubject(subject=sid, path=path, **fields)


#: T1 z channel choices of torso_inputs, and the default (chosen in docs/validation.md, section 2).
T1_Z_SOURCES: tuple[str, ...] = ("acceleration", "displacement")
DEFAULT_T1_Z: str = "displacement"


def torso_inputs(
    subject: NBDLSubject | str | int,
    data_dir: str | Path | None = None,
    *,
    cfc: float = DEFAULT_CFC,
    rot_cfc: float = DEFAULT_ROT_CFC,
    t1_z: str = DEFAULT_T1_Z,
    z_cfc: float = DEFAULT_Z_CFC,
) -> tuple[np.ndarray, np.ndarray]:
    """The torso drive of a subject: (time (n,) s, u (n, 5)) in the model's global frame.

    u = [torso.ax, torso.az, torso.alpha, impact.Fx, impact.Fz] (m/s², m/s², rad/s², N, N):
    the CFC-filtered T1 linear accelerations, the twice-differentiated CFC-filtered T1 rotation,
    and zero impact force. `subject` is an NBDLSubject or a subject id (loaded from data_dir).
    cfc and rot_cfc are the SAE J211-1 classes (Hz) of the linear and rotation channels. t1_z:
    "acceleration" (the T1 z accelerometer, with its spikes near 100 ms) or "displacement" (the
    t1_z displacement channel, CFC-filtered and differentiated twice: sled-relative, and the sled
    does not move vertically). T1 x has only the accelerometer: t1_x is sled-relative.
    z_cfc: the CFC class (Hz) of the T1 z channel alone, against the jolt of the T1 mount near
    100 ms that the head does not feel (docs/validation.md section 2).
    """
    if t1_z not in T1_Z_SOURCES:
        raise ValueError(f"t1_z must be one of {T1_Z_SOURCES}, got {t1_z!r}")
    subj = subject if isinstance(subject, NBDLSubject) else load_subject(subject, data_dir)
    dt = subj.dt
    u = np.zeros((subj.time.size, 5))
    u[:, 0] = cfc_filter(subj.t1_ax, dt, cfc)  # SAE J211-1 CFC filter of T1 x acceleration
    if t1_z == "acceleration":
        u[:, 1] = cfc_filter(subj.t1_az, dt, z_cfc)  # SAE J211-1 CFC filter of T1 z acceleration
    else:                                         # d²z/dt² of the filtered displacement
        u[:, 1] = differentiate(differentiate(cfc_filter(subj.t1_z, dt, z_cfc), dt), dt)
    rot = cfc_filter(subj.t1_rot, dt, rot_cfc)  # SAE J211-1 CFC filter of T1 rotation
    u[:, 2] = differentiate(differentiate(rot, dt), dt)  # α = d²θ/dt², central differences
    return subj.time.copy(), u


#: Window (s) of the jolt search and of the energy shares (the pulse and the head's response).
JOLT_WINDOW: tuple[float, float] = (0.05, 0.25)


def mount_jolt(subject: NBDLSubject, cfc: float = DEFAULT_Z_CFC,
               window: tuple[float, float] = JOLT_WINDOW) -> dict[str, tuple[float, float]]:
    """Where each T1 accelerometer's content above CFC ``cfc`` (the raw channel minus its
    filtered copy) is largest within ``window`` (s): {"t1_ax": (time s, value m/s²), "t1_az":
    ...}. The T1 mount's jolt near 100 ms shows in both channels at or near the same sample."""
    w = (subject.time >= window[0]) & (subject.time <= window[1])
    out = {}
    for name in ("t1_ax", "t1_az"):
        raw = getattr(subject, name)
        hi = np.where(w, raw - cfc_filter(raw, subject.dt, cfc), 0.0)  # content above the class
        k = int(np.argmax(np.abs(hi)))
        out[name] = (float(subject.time[k]), float(hi[k]))
    return out


def energy_shares(subject: NBDLSubject, f_hz: float = DEFAULT_Z_CFC,
                  window: tuple[float, float] = JOLT_WINDOW) -> dict[str, float]:
    """{channel: share of its energy above f_hz (Hz) within window (s)} for the T1 and head
    linear accelerometers (`headneck.analysis.filters.energy_above`)."""
    w = (subject.time >= window[0]) & (subject.time <= window[1])
    return {name: energy_above(getattr(subject, name)[w], subject.dt, f_hz)
            for name in ("t1_ax", "t1_az", "head_ax", "head_az")}


def head_relative_from_accelerations(subject: NBDLSubject) -> tuple[np.ndarray, np.ndarray]:
    """Head CG minus T1 displacement (x, z), m, from the acceleration channels alone: the double
    cumulative trapezoidal integral of head_a − t1_a from rest at t = 0 (d²(r_head − r_T1)/dt² =
    a_head − a_T1; both accelerations in the same non-rotating axes)."""
    dt = subject.dt
    x = integrate(integrate(subject.head_ax - subject.t1_ax, dt), dt)  # trapezoid, twice
    z = integrate(integrate(subject.head_az - subject.t1_az, dt), dt)
    return x, z


def _subject_id(subject: str | int) -> str:
    """Normalise "1635", 1635, "subject-1635" or "subject-1635.csv" to "1635"."""
    sid = str(subject).strip()
    if sid.endswith(_SUFFIX):
        sid = sid[: -len(_SUFFIX)]
    if sid.startswith(_PREFIX):
        sid = sid[len(_PREFIX) :]
    return sid


#: Largest NBDL subject file read, bytes (the package's are about 60 kB each).
MAX_CSV_BYTES: int = 64 * 1024 * 1024


def _read_columns(path: Path) -> dict[str, np.ndarray]:
    """Read every column of COLUMNS from a subject CSV as float64 arrays (or ScenarioError
    naming the file and, where it can, the line and column)."""
    text = read_text(path, ScenarioError, "NBDL subject file", MAX_CSV_BYTES)
    rows = _csv_rows(path, text)
    if not rows:
        raise ScenarioError(f"{path}: empty file, expected header {','.join(COLUMNS)}")
    header = [h.strip() for h in rows[0]]
    for name in COLUMNS:
        if name not in header:
            raise ScenarioError(f"{path}: line 1: missing column {name!r} "
                                f"(header: {short(','.join(header))})")
    data = [r for r in rows[1:] if any(c.strip() for c in r)]
    if len(data) < 3:
        raise ScenarioError(f"{path}: column 'time_s' has {len(data)} samples, need at least 3")
    return {name: _parse_column(path, name, header.index(name), data) for name in COLUMNS}


def _csv_rows(path: Path, text: str) -> list[list[str]]:
    """The rows of a CSV text; a malformed row (a field over the csv module's limit, a NUL) is
    a ScenarioError naming the line."""
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        return list(reader)
    except csv.Error as exc:
        raise ScenarioError(f"{path}: line {reader.line_num}: malformed CSV ({exc})") from None


def _parse_column(path: Path, name: str, index: int, rows: list[list[str]]) -> np.ndarray:
    """Parse column `index` of the data rows as finite floats (or ScenarioError naming it)."""
    out = np.empty(len(rows))
    for k, row in enumerate(rows):
        line = k + 2  # 1-based, after the header
        try:
            value = float(row[index])
        except (IndexError, ValueError):
            cell = short(row[index]) if index < len(row) else "<missing>"
            raise ScenarioError(f"{path}: column {name!r}, line {line}: non-numeric value {cell}") from None
        if not math.isfinite(value):
            raise ScenarioError(f"{path}: column {name!r}, line {line}: non-finite value {value!r}")
        out[k] = value
    return out


def _check_time(path: Path, time: np.ndarray) -> None:
    """Require strictly increasing, uniformly spaced time (the CFC filter needs a fixed step)."""
    step = np.diff(time)
    if np.any(step <= 0.0):
        line = int(np.flatnonzero(step <= 0.0)[0]) + 3
        raise ScenarioError(f"{path}: column 'time_s', line {line}: time not strictly increasing")
    if np.max(np.abs(step - step[0])) > 1e-6 * step[0] + 1e-12:
        line = int(np.argmax(np.abs(step - step[0]))) + 3
        raise ScenarioError(f"{path}: column 'time_s', line {line}: time step not uniform")
