"""Figures of the validation report (matplotlib object API, Agg canvas; as headneck.analysis.plotting)."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..analysis import tissue
from ..mechanics.dynamics import G0
from ..mechanics.simulator import Result
from .targets import DEG, NBDL_QUANTITIES, NBDL_STATS
from .cases import EnergyBalance, nbdl_traces, relative_kinematics



# ==========================================================================================
# figures (matplotlib object API, Agg canvas; as headneck.analysis.plotting)
# ==========================================================================================
def _figure(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _finish(fig, path: Path, title: str) -> Path:
    for ax in fig.axes:
        ax.grid(True, lw=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    return path


def _ms(t):
    return np.asarray(t) * 1e3


def fig_run1(r: Result, path: Path) -> Path:
    fig = _figure(10, 7)
    ax = fig.subplots(2, 2, sharex=True)
    t = _ms(r.time)
    ax[0, 0].plot(t, r.inputs[:, 3], label="impact.Fx")
    ax[0, 0].set_ylabel("input force (N)")
    ax[0, 1].plot(t, (r["c1.x"] - r["c1.x"][0]) * 1e3, label="x (anterior)")
    ax[0, 1].plot(t, (r["c1.z"] - r["c1.z"][0]) * 1e3, label="z (superior)")
    ax[0, 1].set_ylabel("C1 displacement (mm)  [Fig. 8]")
    ax[0, 1].legend(fontsize=8)
    ax[1, 0].plot(t, r["head.ax"] / G0, label="x")
    ax[1, 0].plot(t, r["head.az"] / G0, label="z")
    ax[1, 0].plot(t, r["head.a_res"] / G0, "k--", lw=0.8, label="resultant")
    ax[1, 0].set_ylabel("head CG acceleration (g)  [Fig. 7]")
    ax[1, 0].legend(fontsize=8)
    ax[1, 1].plot(t, r["head.alpha"] / 1e3, color="tab:brown")
    ax[1, 1].set_ylabel("head angular acceleration (krad/s²)  [Fig. 7]")
    for a in ax[1]:
        a.set_xlabel("time (ms)")
    return _finish(fig, path, "Run 1 (landkof-1976): 1272 N half-sine over 2.5 ms at the head CG, rigid base")


def fig_run2(r: Result, path: Path) -> Path:
    fig = _figure(10, 7)
    ax = fig.subplots(2, 2, sharex=True)
    t = _ms(r.time)
    ax[0, 0].plot(t, r.inputs[:, 3] / 1e3)
    ax[0, 0].set_ylabel("input force (kN)")
    ax[0, 1].plot(t, (r["head.x"] - r["head.x"][0]) * 1e3)
    ax[0, 1].set_ylabel("head CG x displacement (mm)")
    ax[1, 0].plot(t, r["head.vx"])
    ax[1, 0].set_ylabel("head CG x velocity (m/s)")
    ax[1, 1].plot(t, r["head.ax"] / G0)
    ax[1, 1].axhline(0, color="k", lw=0.5)
    ax[1, 1].set_ylabel("head CG x acceleration (g)")
    for a in ax[1]:
        a.set_xlabel("time (ms)")
    return _finish(fig, path, "Run 2 (huston-1976, revised input): 8 kN ramp over 5 ms, rigid base  [Fig. 11]")


def fig_run3_kinematics(r: Result, path: Path) -> Path:
    k = relative_kinematics(r)
    t = _ms(r.time)
    fig = _figure(12, 9)
    ax = fig.subplots(3, 3, sharex=True)
    rows = (("a", (("ax", "x", 1 / G0), ("az", "z", 1 / G0)), "g", ("alpha", 1e-3, "krad/s²"), "Fig. 12"),
            ("v", (("vx", "x", 1.0), ("vz", "z", 1.0)), "m/s", ("omega", 1.0, "rad/s"), "Fig. 13"),
            ("d", (("x", "x", 1e3), ("z", "z", 1e3)), "mm", ("theta", DEG, "deg"), "Fig. 14"))
    for i, (_, comps, unit, (ak, af, au), figref) in enumerate(rows):
        for j, (key, lab, f) in enumerate(comps):
            ax[i, j].plot(t, k[key] * f, color="tab:blue" if j == 0 else "tab:orange")
            ax[i, j].set_ylabel(f"head {lab} {('acceleration', 'velocity', 'displacement')[i]}\nrel. T3 ({unit})  [{figref}]")
        ax[i, 2].plot(t, k[ak] * af, color="tab:green")
        ax[i, 2].set_ylabel(f"head angular {('acceleration', 'velocity', 'rotation')[i]}\nrel. T3 ({au})")
    for a in ax[2]:
        a.set_xlabel("time (ms)")
    return _finish(fig, path, "Run 3 (ewing-thomas-1972): head kinematics relative to T3, 0-250 ms")


def fig_elements(r: Result, loads: Sequence[tissue.ElementLoad], path: Path, title: str) -> Path:
    fig = _figure(10, 4.2)
    ax = fig.subplots(1, 2, sharex=True)
    t = _ms(r.time)
    for el in loads:
        ax[0].plot(t, r[f"{el.output}.stress"] / 1e6, label=el.name)
        ax[1].plot(t, r[f"{el.output}.strain"], label=el.name)
    ax[0].axhline(tissue.DAMAGE_STRESS / 1e6, color="r", lw=0.8, ls="--", label="0.5 MPa limit")
    ax[0].set_ylabel("stress T/A (MPa)")
    ax[0].set_yscale("symlog", linthresh=0.1)
    ax[0].set_ylim(bottom=0.0)
    ax[1].set_ylabel("strain")
    for a in ax:
        a.set_xlabel("time (ms)")
        a.legend(fontsize=8)
    return _finish(fig, path, title)


def fig_disks(r: Result, levels: Sequence[str], path: Path) -> Path:
    d = tissue.disk_loads(r)
    fig = _figure(12, 4)
    ax = fig.subplots(1, len(levels), sharex=True)
    t = _ms(r.time)
    for a, lv in zip(np.atleast_1d(ax), levels):
        a.plot(t, d[lv]["axial"], label="axial (tension +)")
        a.plot(t, d[lv]["shear"], label="shear")
        a.axhline(0, color="k", lw=0.5)
        a.set_title(f"disk {lv.replace('_', '-')}")
        a.set_xlabel("time (ms)")
        a.set_ylabel("force (N)")
        a.legend(fontsize=8)
    return _finish(fig, path, "Run 3: disk axial and shear forces  [Figs. 18-20]")


def fig_cord(r: Result, path: Path) -> Path:
    cs, an = tissue.cord_strains(r), tissue.angles(r)
    fig = _figure(10, 4.2)
    ax = fig.subplots(1, 2, sharex=True)
    t = _ms(r.time)
    for lv, lab in (("C6_C7", "C6-C7"), ("C2_C3", "C2-C3"), ("C0_C2", "head-C2 (tectorial membrane)")):
        if lv in cs:
            ax[0].plot(t, cs[lv], label=lab)
    for lv, lab in (("C6_C7", "C6-C7"), ("C2_C3", "C2-C3"), ("C0_C1", "head-C1")):
        ax[1].plot(t, an[lv] * DEG, label=lab)
    ax[0].plot([100], [1.52], "k*", ms=10, label="paper: 1.52 at C6-C7, 100 ms")
    ax[0].axhline(0.4, color="k", ls=":", lw=0.8, label="paper: ~0.4 at C2-C3, head-C1")
    ax[1].plot([100], [52.4], "k*", ms=10, label="paper: 52.4° at C6-C7, 100 ms")
    ax[1].axhline(30, color="k", ls=":", lw=0.8, label="paper: ~30° at C2-C3, head-C1")
    ax[0].set_ylabel("spinal-cord (PLL) strain")
    ax[1].set_ylabel("intervertebral angle (deg, flexion +)")
    for a in ax:
        a.set_xlabel("time (ms)")
        a.legend(fontsize=7)
    return _finish(fig, path, "Run 3: spinal-cord strain and intervertebral angle")


def fig_energy(eb: EnergyBalance, path: Path, title: str) -> Path:
    fig = _figure(11, 4.2)
    ax = fig.subplots(1, 2, sharex=True)
    t = _ms(eb.time)
    ax[0].plot(t, eb.work_in, "k", lw=2, label="input work W_in")
    ax[0].plot(t, eb.kinetic - eb.kinetic[0], label="kinetic ΔT")
    ax[0].plot(t, eb.elastic + eb.contact, label="elastic + contact")
    ax[0].plot(t, eb.dissipated, label="dissipated")
    ax[0].plot(t, eb.accounted, "r--", lw=1, label="sum")
    ax[0].set_ylabel("energy (J)")
    ax[0].set_yscale("symlog", linthresh=1.0)
    ax[0].legend(fontsize=8)
    ax[1].plot(t, eb.residual * 1e3, color="tab:red")
    ax[1].set_ylabel("residual W_in − sum (mJ)")
    for a in ax:
        a.set_xlabel("time (ms)")
    return _finish(fig, path, title)


def _band(ax, key: str):
    """Literature all-subject mean ± SD at the peak: a box (time ± SD, value ± SD) and a point
    (for the quantities the statistics are of: rotation and acceleration)."""
    from matplotlib.patches import Rectangle
    if key not in ("rot", "ares"):
        return
    mean, sd, tm, tsd = NBDL_STATS[key]
    w = (tsd if tsd is not None else 0.010) * 1e3
    ax.add_patch(Rectangle((tm * 1e3 - w, mean - sd), 2 * w, 2 * sd, color="0.5", alpha=0.3,
                           label="NBDL n=7 mean ± SD at peak" + ("" if tsd else " (time ±10 ms drawn)")))
    ax.plot([tm * 1e3], [mean], "ks", ms=4)


def fig_nbdl(runs: dict, subject, path: Path) -> Path:
    """Overlay of every parameter set's run ({label: Result}) on one subject's four channels."""
    fig = _figure(11, 7.5)
    ax = fig.subplots(2, 2, sharex=True).ravel()
    for a, (key, label, unit, f, _) in zip(ax, NBDL_QUANTITIES):
        for name, r in runs.items():
            tm, ym, ts, ys = nbdl_traces(r, subject)[key]
            a.plot(_ms(tm), ym * f, label=f"model, {name}")
        a.plot(_ms(ts), ys * f, "k--", lw=1, label=f"subject {subject.subject}")
        _band(a, key)
        a.set_ylabel(f"{label} ({unit})", fontsize=9)
        a.legend(fontsize=7)
    for a in ax[2:]:
        a.set_xlabel("time (ms)")
    return _finish(fig, path, f"NBDL 15 g frontal, subject {subject.subject}: model vs subject")

