"""HeadNeck.fmu in three independent hosts (fmpy, libcosim, a plain C program), against the
library driven the same way, and several instances / FMUs in one process."""
from __future__ import annotations

import subprocess
import textwrap
from pathlib import Path

import numpy as np
import pytest


ROOT = Path(__file__).resolve().parents[1]
H = 1e-3


@pytest.fixture(scope="module")
def nbdl_reference(fmu_tools):
    """The NBDL run as fmpy drives it, and the library driven identically."""
    inp, stop = fmu_tools.nbdl_input(H)
    steps = fmu_tools.fmpy_replay(inp, stop, H)
    t, y = fmu_tools.library_run(steps)
    return inp, stop, steps, t, y


def test_fmpy_simulate_fmu_equals_library(fmu, nbdl_reference, fmu_tools):
    from fmpy import simulate_fmu
    inp, stop, steps, t_ref, y_ref = nbdl_reference
    outs = fmu_tools.names("output")
    res = simulate_fmu(fmu_tools.unzipped(), model_description=fmu_tools.model_description(), stop_time=stop,
                       output_interval=H, input=inp, output=outs)
    assert len(res) == len(t_ref) == len(steps) + 1
    np.testing.assert_allclose(res["time"], t_ref, rtol=0, atol=1e-12)
    y = np.column_stack([res[n] for n in outs])
    assert np.all(np.isfinite(y))
    assert fmu_tools.rel_err(y, y_ref) <= 1e-9
    # the run did something: the head flexes forward by tens of degrees in this sled test
    theta = res["head.theta"]
    assert theta.max() > 0.3 and abs(res["neck.lower.My"]).max() > 1.0


def _libcosim_run(fmu_tools, fmu_path: Path, u: np.ndarray, n: int, h: float, out_vrs: list[int]) -> np.ndarray:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_path), instance_name="headneck"))
    manip = CosimManipulator.create_override()
    obs = CosimObserver.create_last_value()
    ex.add_manipulator(manip)
    ex.add_observer(obs)
    in_vrs = fmu_tools.vrs("input")
    rows = []
    for k in range(n):
        assert manip.slave_real_values(idx, in_vrs, [float(v) for v in u[k]])
        assert ex.step(1), f"libcosim step {k} failed"
        rows.append(obs.last_real_values(idx, out_vrs))
    return np.array(rows)


def test_libcosim_equals_library(fmu, fmu_tools):
    sc = fmu_tools.scenario()
    n = 150
    t = np.arange(n + 1) * H
    u = sc.inputs(t)
    y = _libcosim_run(fmu_tools, fmu, u, n, H, fmu_tools.vrs("output"))
    _, y_ref = fmu_tools.library_run([(k * H, H, u[k]) for k in range(n)])
    assert y.shape == y_ref[1:].shape
    assert np.all(np.isfinite(y))
    # libcosim passes times and steps from integer nanoseconds: the same to ~1 ulp
    # libcosim keeps time in integer ns: its inputs are sampled up to 1 ns off the library grid,
    # which the paper set's light damping turns into ~2e-8 relative output differences
    assert fmu_tools.rel_err(y, y_ref[1:]) <= 1e-7


@pytest.fixture(scope="module")
def c_host(tmp_path_factory, fmu_tools) -> Path:
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([fmu_tools.gcc(), "-O1", "-Wall", "-Wextra", "-Werror", "-o", str(exe),
                    str(ROOT / "tests" / "c_host" / "c_host.c"), "-ldl"], check=True)
    return exe


def test_c_host_bare_environment_equals_library(fmu, c_host, tmp_path, fmu_tools):
    """A plain C program dlopens the binary and steps it with an empty environment."""
    md = fmu_tools.model_description()
    d = fmu_tools.unzip_to(fmu, tmp_path / "fmu")
    sc = fmu_tools.scenario()
    n = 120
    # variable communication steps, not multiples of the 0.1 ms substep
    hs = np.where(np.arange(n) % 3 == 0, 1.25e-3, 0.7e-3)
    t = np.concatenate(([0.0], np.cumsum(hs)))[:-1]
    u = sc.inputs(t)
    in_vrs, out_vrs = fmu_tools.vrs("input"), fmu_tools.vrs("output")
    plan = tmp_path / "plan.txt"
    with open(plan, "w") as f:
        f.write(f"{md.coSimulation.modelIdentifier} {md.guid}\n")
        f.write(f"{len(in_vrs)} {' '.join(map(str, in_vrs))}\n{len(out_vrs)} {' '.join(map(str, out_vrs))}\n")
        for k in range(n):
            uk = [*u[k], *[0.0] * (len(in_vrs) - len(u[k]))]   # the excitation inputs: 0
            f.write(" ".join(repr(float(x)) for x in (t[k], hs[k], *uk)) + "\n")
    out = tmp_path / "out.txt"
    r = subprocess.run([str(c_host), str(d), str(plan), str(out), "log"], env=fmu_tools.bare_env(),
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"rc={r.returncode}\n{r.stderr[-3000:]}"
    assert f"{n} steps done" in r.stderr
    # it ran the headneck bundled in the FMU, with numpy from the build environment
    assert f"headneck from {d}/resources/headneck_fmu_support/headneck" in r.stderr, r.stderr[-2000:]
    assert "error" not in r.stderr.lower().replace("logstatuserror", "")
    y = np.loadtxt(out)
    steps = [(t[k], hs[k], u[k]) for k in range(n)]
    t_ref, y_ref = fmu_tools.library_run(steps)
    np.testing.assert_allclose(y[:, 0], t_ref, rtol=0, atol=1e-12)
    assert fmu_tools.rel_err(y[:, 1:], y_ref) <= 1e-9


def test_two_instances_in_one_process_are_independent(fmu_tools):
    """Two instances stepped alternately, with different inputs and parameters, each equal to
    its own library run."""
    sc = fmu_tools.scenario()
    n = 60
    t = np.arange(n) * H
    u1 = sc.inputs(t)
    u2 = np.zeros((n, 5))
    u2[:, 3] = 400.0 * np.sin(np.pi * t / 0.01) * (t < 0.01)  # a head impact
    a = fmu_tools.instance("a")
    b = fmu_tools.instance("b", start_values={"gravity": True, "impact.z": 0.05})
    in_vrs, out_vrs = fmu_tools.vrs("input"), fmu_tools.vrs("output")
    ya, yb = [], []
    try:
        for k in range(n):
            a.setReal(in_vrs, list(u1[k]))
            b.setReal(in_vrs, list(u2[k]))
            b.doStep(k * H, H)
            a.doStep(k * H, H)
            ya.append(a.getReal(out_vrs))
            yb.append(b.getReal(out_vrs))
    finally:
        fmu_tools.close(a)
        fmu_tools.close(b)
    _, ra = fmu_tools.library_run([(k * H, H, u1[k]) for k in range(n)])
    _, rb = fmu_tools.library_run([(k * H, H, u2[k]) for k in range(n)], gravity=True, impact_point=(0.0, 0.05))
    assert fmu_tools.rel_err(np.array(ya), ra[1:]) <= 1e-9
    assert fmu_tools.rel_err(np.array(yb), rb[1:]) <= 1e-9
    assert np.abs(np.array(ya) - np.array(yb)).max() > 1.0  # really different runs


OTHER_SLAVE = textwrap.dedent('''
    from pythonfmu import Fmi2Causality, Fmi2Slave, Real

    class Probe(Fmi2Slave):
        """Another pythonfmu FMU (stands for a sled or seat FMU in the same process)."""
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.x = 0.0
            self.k = 2.0
            self.register_variable(Real("x", causality=Fmi2Causality.output))

        def do_step(self, t, h):
            self.x += self.k * h
            return True
''')


def test_shares_the_process_with_another_pythonfmu_fmu(tmp_path, fmu_tools):
    import sys
    from fmpy import simulate_fmu
    script = tmp_path / "probe_fmu.py"
    script.write_text(OTHER_SLAVE)
    # built in a fresh process: once an FMU has run here, `pythonfmu` is the FMU's bundled copy
    # (without binaries), and an in-process pythonfmu build would produce an FMU without binaries
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(tmp_path)],
                   check=True, capture_output=True)
    other = tmp_path / "Probe.fmu"
    inp, stop = fmu_tools.nbdl_input(H, duration=0.05)
    r1 = simulate_fmu(fmu_tools.unzipped(), model_description=fmu_tools.model_description(), stop_time=stop,
                      output_interval=H, input=inp, output=["head.theta"])
    r2 = simulate_fmu(str(other), stop_time=0.05, output_interval=H)
    hn = fmu_tools.instance("after-other")  # HeadNeck still instantiates after the other FMU ran
    fmu_tools.close(hn)
    assert abs(r2["x"][-1] - 0.1) < 1e-12
    steps = fmu_tools.fmpy_replay(inp, stop, H)
    _, ref = fmu_tools.library_run(steps)
    theta = ref[:, fmu_tools.names("output").index("head.theta")]
    assert fmu_tools.rel_err(r1["head.theta"][:, None], theta[:, None]) <= 1e-9
