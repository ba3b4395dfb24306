#!/usr/bin/env python3
"""Build Sled.fmu and Seat.fmu (FMI 2.0 co-simulation) from fmu_src/ with pythonfmu 0.7.0.

    python build/build_crashsim_fmus.py [--out-dir build/out] [--only Sled|Seat] [--no-validate]

Same patterns as build/build_fmus.py (HeadNeck.fmu):

* each FMU is one self-contained, uniquely named script (fmu_src/sled_fmu.py, seat_fmu.py) that
  uses the standard library only (so no run-time environment has to be found in a C host);
* the model description is post-processed: UnitDefinitions and unit= on every Real,
  ModelStructure with Outputs dependencies (Seat's head-restraint outputs depend directly on the
  head inputs, everything else on the state only) and InitialUnknowns,
  needsExecutionTool=false, canGetAndSetFMUstate/canSerializeFMUstate=true;
* both scripts use ``fmu_src/crashsim_fmu_support.py`` (standard library only: status codes,
  status and fault reporting to the shim, bounds, safe state (de)serialisation), bundled in
  each FMU's resources and loaded under a name unique to that FMU (pythonfmu #228);
* the Linux binary is build/fmu_shim.c (read, with its exported helper names prefixed
  ``crashsim_fmu_``, never edited; build_fmus.compile_shim) compiled with gcc in front of
  pythonfmu's binary (kept as binaries/linux64/<id>_pythonfmu.so): it loads libpython for C
  hosts, enforces the FMI 2.0 state machine, validates arguments and lets the slave return
  fmi2Error/fmi2Warning (pythonfmu alone only has OK, Discard and Fatal); only linux64 ships;
* documentation/index.html lists every variable, what each call returns in each state and
  every error; fmpy validation must pass.
"""
from __future__ import annotations

import argparse
import html
import importlib.util
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FMU_SRC = ROOT / "fmu_src"
SHIM_SRC = ROOT / "build" / "fmu_shim.c"
DEFAULT_OUT = ROOT / "build" / "out"
MODELS = {"Sled": "sled_fmu.py", "Seat": "seat_fmu.py"}
SUPPORT = FMU_SRC / "crashsim_fmu_support.py"  # shared by both slaves, bundled in both FMUs

_COMMON = (
    ("fmi2ExitInitializationMode", "an invalid parameter (names it; a table file that is "
     "missing, a folder, larger than 16 MiB, not UTF-8 or not a CSV table of numbers names the "
     "file and line; Sled: parameters whose pulse velocity or displacement overflow)",
     "fmi2Error", "error (sticky)"),
    ("fmi2SetReal, fmi2SetInteger, fmi2SetString", "a fixed parameter after initialization",
     "fmi2Error", "unchanged"),
    ("fmi2SetReal", "a NaN or infinite input (Seat; names the variable); a NaN parameter is "
     "reported at fmi2ExitInitializationMode", "fmi2Error", "unchanged (value rejected)"),
    ("fmi2Get*/fmi2Set*", "a value reference that does not exist, is of another type, or an "
     "output set", "fmi2Error", "unchanged"),
    ("fmi2DoStep", "communicationStepSize &le; 0 or not finite; currentCommunicationPoint is not "
     "the FMU's time; their sum is not a finite time; Sled: an output that would not be finite",
     "fmi2Error", "unchanged"),
    ("fmi2SetupExperiment", "startTime not finite", "fmi2Error", "unchanged"),
    ("fmi2SetFMUstate", "a state that is not this FMU's, or whose values this FMU would not "
     "accept (an unknown mode, parameters that fmi2ExitInitializationMode refuses, a NaN or "
     "infinite time, state or output: forged serialized bytes)", "fmi2Error",
     "unchanged (nothing restored; error if half restored)"),
)
MODEL_ERRORS = {
    "Sled": _COMMON,
    "Seat": _COMMON + (
        ("fmi2DoStep", "more than 100,000 substeps in one step (communicationStepSize / substep)",
         "fmi2Error", "unchanged"),
        ("fmi2DoStep", "the torso state diverges", "fmi2Discard",
         "stepFailed (state of the step's start)"),
    ),
}


def log(msg: str) -> None:
    print(f"[build_crashsim_fmus] {msg}", flush=True)


def _hn_build():
    """build/build_fmus.py as a module (shared build steps: python_environment, set_cosimulation_flags,
    declare_units, repack_fmu, validate_built)."""
    spec = importlib.util.spec_from_file_location("_hn_build_fmus", ROOT / "build" / "build_fmus.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _naming():
    spec = importlib.util.spec_from_file_location(
        "_hn_naming", FMU_SRC / "headneck_fmu_support" / "naming.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _load_script(model: str, path: Path):
    """Import the slave script under a private name (never its own: rule 2 of fmi-notes)."""
    spec = importlib.util.spec_from_file_location(f"_build_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def variable_table(model: str, mod) -> dict:
    """name -> (unit, feedthrough input names or None) for the model's Real variables."""
    out = {}
    if model == "Sled":
        for name, unit, _d, _desc in mod.Sled.PARAMS:
            out[name] = (unit, None)
        for name, unit, _desc in mod.Sled.OUTPUTS:
            out[name] = (unit, [])
    else:
        head_inputs = [n for n, *_ in mod.INPUTS if n.startswith("head.")]
        for name, unit, *_ in mod.PARAMS:
            out[name] = (unit, None)
        for name, unit, *_ in mod.INPUTS:
            out[name] = (unit, None)
        for name, unit, _desc, ft in mod.OUTPUTS:
            out[name] = (unit, head_inputs if ft else [])
    return out


def rewrite_model_description(xml_bytes: bytes, table: dict, naming) -> bytes:
    root = ET.fromstring(xml_bytes)
    cs = root.find("CoSimulation")
    hn = _hn_build()
    hn.set_cosimulation_flags(cs)
    svs = list(root.find("ModelVariables"))
    index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    hn.declare_units(root, {n: u for n, (u, _) in table.items()}, naming)

    params = [index[sv.get("name")] for sv in svs if sv.get("causality") == "parameter"]
    ms = root.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    outs = ET.SubElement(ms, "Outputs")
    inits = ET.SubElement(ms, "InitialUnknowns")
    for i, sv in enumerate(svs):
        if sv.get("causality") != "output":
            continue
        ft = [index[n] for n in table[sv.get("name")][1]]
        ET.SubElement(outs, "Unknown", {"index": str(i + 1), "dependencies": " ".join(map(str, ft))})
    for i, sv in enumerate(svs):
        if sv.get("causality") != "output":
            continue
        ft = [index[n] for n in table[sv.get("name")][1]]
        deps = sorted(set(params + ft))
        ET.SubElement(inits, "Unknown", {"index": str(i + 1), "dependencies": " ".join(map(str, deps))})
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def write_documentation(doc_dir: Path, md_root: ET.Element, script_doc: str, behaviour: str) -> None:
    e = html.escape
    rows = []
    for i, sv in enumerate(md_root.find("ModelVariables")):
        typ = next(iter(sv))
        rows.append(f"<tr><td>{i + 1}</td><td><code>{e(sv.get('name'))}</code></td>"
                    f"<td>{e(sv.get('causality', 'local'))}</td><td>{e(typ.tag)}</td>"
                    f"<td>{e(typ.get('unit', ''))}</td><td>{e(typ.get('start', ''))}</td>"
                    f"<td>{e(sv.get('description', ''))}</td></tr>")
    name = md_root.get("modelName")
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{e(name)}.fmu</title></head>"
            f"<body><h1>{e(name)}.fmu</h1><p>{e(md_root.get('description', ''))}</p>"
            f"<p>FMI 2.0 co-simulation, GUID {e(md_root.get('guid'))}. Part of the headneck "
            "project's crashsim harness (crashsim/README.md). Python hosts run it in their own "
            "interpreter (it needs only pythonfmu's bundled package and the standard library); "
            "C hosts get the interpreter the FMU was built with through its binary.</p>"
            f"<h2>Model</h2><pre>{e(script_doc)}</pre>" + behaviour +
            "<h2>Platforms</h2><p>Binaries: linux64 only (the shim binary that enforces the state "
            "machine and maps statuses is Linux-only; pythonfmu's generic win64 DLL is not "
            "shipped).</p>"
            "<h2>Variables</h2><table border='1' cellspacing='0' cellpadding='3'>"
            "<tr><th>#</th><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th>"
            "<th>description</th></tr>" + "\n".join(rows) + "</table></body></html>\n")
    doc_dir.mkdir(parents=True, exist_ok=True)
    (doc_dir / "index.html").write_text(page, encoding="utf-8")


def build_one(model: str, out_dir: Path, env: dict, naming, validate: bool = True) -> Path:
    from pythonfmu.builder import FmuBuilder
    script = FMU_SRC / MODELS[model]
    mod = _load_script(model, script)
    table = variable_table(model, mod)
    out = (out_dir / f"{model}.fmu").resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"crashsim_{model.lower()}_build_") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        src.mkdir()
        shutil.copy2(script, src / script.name)
        shutil.copy2(SUPPORT, src / SUPPORT.name)
        doc_dir = tmp / "doc"
        doc_dir.mkdir()
        (doc_dir / "index.html").write_text("placeholder")
        fmu0 = FmuBuilder.build_FMU(src / script.name, dest=tmp / "pythonfmu",
                                    project_files=[src / SUPPORT.name],
                                    documentation_folder=doc_dir, needsExecutionTool=False,
                                    canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                                    canHandleVariableCommunicationStepSize=True)
        hn = _hn_build()
        shim = tmp / f"{model}.so"
        with zipfile.ZipFile(fmu0) as z0:
            xml = z0.read("modelDescription.xml")
        hn.compile_shim(shim, env, model, ET.fromstring(xml).get("guid"), export_prefix="crashsim_fmu_")
        md = rewrite_model_description(xml, table, naming)
        behaviour = hn.fmi_behaviour_html(shim, "crashsim_fmu_", MODEL_ERRORS[model])
        write_documentation(doc_dir, ET.fromstring(md), mod.__doc__ or "", behaviour)
        hn.repack_fmu(fmu0, out, model, shim, md, doc_dir)
    if validate:
        _hn_build().validate_built(out, log, f"{model}: ")
    log(f"wrote {out}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out-dir", type=Path, default=DEFAULT_OUT, help="folder for Sled.fmu and Seat.fmu")
    ap.add_argument("--only", choices=sorted(MODELS), action="append", help="build only this FMU")
    ap.add_argument("--no-validate", action="store_true", help="skip fmpy validation")
    args = ap.parse_args(argv)
    env = _hn_build().python_environment()
    naming = _naming()
    for model in args.only or list(MODELS):
        build_one(model, args.out_dir, env, naming, validate=not args.no_validate)
    return 0


if __name__ == "__main__":
    sys.exit(main())
