"""SSP 1.0 files of a crashsim system: write (export-ssp) and read (run an .ssp).

An ``.ssp`` is a zip with ``SystemStructure.ssd`` and the FMUs in ``resources/``. The SSD uses
the ``ssd:``/``ssc:``/``ssv:`` prefixes literally (libcosim matches element names as prefixed
strings) and holds:

* one ``ssd:Component`` per FMU (``source="resources/<file>.fmu"``) with a ``ssd:Connector`` for
  every output (so every master records them), every connected input and every bound parameter,
  and its parameter values inline (``ssd:ParameterBindings/ssd:ParameterValues/ssv:ParameterSet``);
* the ``ssd:Connections``;
* ``ssd:DefaultExperiment`` start/stop with the OSP annotation
  ``osp:Algorithm/osp:FixedStepAlgorithm baseStepSize`` that libcosim reads;
* a crashsim annotation with the master settings and the scenario's TOML text, so
  ``crashsim run X.ssp`` restores the analysis settings too.

The same file runs in libcosimpy (``CosimExecution.from_ssp_file``) and in
``fmpy.ssp.simulate_ssp`` (which ignores the SSD's parameter bindings: pass
:func:`fmpy_parameter_set` as its ``parameter_set``). Master-side signals (layout torso-table)
have no SSP 1.0 equivalent and are refused.
"""
from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any

from .master import Component, Connection, System, model_description, resolve_initial

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "cs": "https://github.com/headneck/crashsim",
}
SSD_NAME = "SystemStructure.ssd"
CRASHSIM_ANNOTATION = "org.headneck.crashsim"


class SSPError(ValueError):
    """An SSP file that cannot be written or read (the message names the file and element)."""


def _esc(s: str) -> str:
    return (str(s).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def _type_of(md, name: str) -> str:
    for v in md.modelVariables:
        if v.name == name:
            return v.type
    return "Real"


def _value_xml(typ: str, value: Any) -> str:
    if typ == "Real":
        return f'<ssv:Real value="{float(value)!r}"/>'
    if typ in ("Integer", "Enumeration"):
        return f'<ssv:Integer value="{int(value)}"/>'
    if typ == "Boolean":
        return f'<ssv:Boolean value="{"true" if value else "false"}"/>'
    return f'<ssv:String value="{_esc(value)}"/>'


def write_ssp(system: System, path: str | Path, name: str = "crashsim", algorithm: str = "jacobi",
              loop: str = "delay", scenario_text: str = "") -> Path:
    """Write ``system`` as an SSP 1.0 archive at ``path`` (FMUs copied into resources/)."""
    if system.signals:
        raise SSPError(f"{path}: the system has master-side signals (layout torso-table), which "
                       "SSP 1.0 cannot express; export a sled-seat or sled-torso scenario")
    system = resolve_initial(system)  # SSP 1.0 has no initial connections: their values, bound
    path = Path(path)
    comps_xml, sources = [], {}
    used_in = {(c.dst, c.dst_var) for c in system.connections}
    for comp in system.components:
        md = model_description(comp.fmu)
        fname = os.path.basename(comp.fmu)
        if fname in sources and sources[fname] != os.path.abspath(comp.fmu):
            fname = f"{comp.name}_{fname}"
        sources[fname] = os.path.abspath(comp.fmu)
        conns = []
        for v in md.modelVariables:
            kind = None
            if v.causality == "output":
                kind = "output"
            elif v.causality == "input" and (comp.name, v.name) in used_in:
                kind = "input"
            elif v.causality == "parameter" and v.name in comp.parameters:
                kind = "parameter"
            if kind is None:
                continue
            t = {"Enumeration": "Integer"}.get(v.type, v.type)
            unit = f' unit="{_esc(v.unit)}"' if (t == "Real" and v.unit) else ""
            conns.append(f'        <ssd:Connector name="{_esc(v.name)}" kind="{kind}">'
                         f'<ssc:{t}{unit}/></ssd:Connector>')
        params = "\n".join(
            f'              <ssv:Parameter name="{_esc(k)}">{_value_xml(_type_of(md, k), val)}</ssv:Parameter>'
            for k, val in comp.parameters.items())
        binding = ""
        if comp.parameters:
            binding = ("      <ssd:ParameterBindings>\n        <ssd:ParameterBinding>\n"
                       "          <ssd:ParameterValues>\n"
                       f'            <ssv:ParameterSet version="1.0" name="{_esc(comp.name)}">\n'
                       f"              <ssv:Parameters>\n{params}\n              </ssv:Parameters>\n"
                       "            </ssv:ParameterSet>\n          </ssd:ParameterValues>\n"
                       "        </ssd:ParameterBinding>\n      </ssd:ParameterBindings>\n")
        comps_xml.append(
            f'    <ssd:Component name="{_esc(comp.name)}" source="resources/{_esc(fname)}" '
            f'type="application/x-fmu-sharedlibrary">\n      <ssd:Connectors>\n'
            + "\n".join(conns) + "\n      </ssd:Connectors>\n" + binding + "    </ssd:Component>")
    links = "\n".join(
        f'      <ssd:Connection startElement="{_esc(c.src)}" startConnector="{_esc(c.src_var)}" '
        f'endElement="{_esc(c.dst)}" endConnector="{_esc(c.dst_var)}"/>' for c in system.connections)
    ns = " ".join(f'xmlns:{k}="{v}"' for k, v in NS.items())
    text = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<ssd:SystemStructureDescription {ns} version="1.0" name="{_esc(name)}" '
        'generationTool="crashsim">\n'
        f'  <ssd:System name="{_esc(name)}">\n    <ssd:Elements>\n' + "\n".join(comps_xml)
        + "\n    </ssd:Elements>\n"
        + (f"    <ssd:Connections>\n{links}\n    </ssd:Connections>\n" if system.connections else "")
        + "  </ssd:System>\n"
        f'  <ssd:DefaultExperiment startTime="{system.start!r}" stopTime="{system.stop!r}">\n'
        '    <ssd:Annotations>\n      <ssc:Annotation type="com.opensimulationplatform">\n'
        f'        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{system.step!r}"/></osp:Algorithm>\n'
        "      </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n"
        f'  <ssd:Annotations>\n    <ssc:Annotation type="{CRASHSIM_ANNOTATION}">\n'
        f'      <cs:Master algorithm="{_esc(algorithm)}" loop="{_esc(loop)}" step="{system.step!r}">'
        f"<cs:Scenario>{_esc(scenario_text)}</cs:Scenario></cs:Master>\n"
        "    </ssc:Annotation>\n  </ssd:Annotations>\n"
        "</ssd:SystemStructureDescription>\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(SSD_NAME, text)
        for fname, src in sources.items():
            z.write(src, f"resources/{fname}")
    os.replace(tmp, path)
    return path


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _parse_value(el: ET.Element, where: str):
    for tag, conv in (("Real", float), ("Integer", int), ("Boolean", lambda s: s.strip() in ("true", "1")),
                      ("String", str)):
        x = el.find(_q("ssv", tag))
        if x is not None:
            if x.get("value") is None:
                raise SSPError(f"{where}: ssv:{tag} without value")
            try:
                return conv(x.get("value"))
            except ValueError:
                raise SSPError(f"{where}: ssv:{tag} value {x.get('value')!r} is invalid") from None
    raise SSPError(f"{where}: no ssv:Real/Integer/Boolean/String value")


def read_ssp(path: str | Path, extract_to: str | None = None) -> tuple[System, dict]:
    """Read an .ssp: (System with FMUs extracted under ``extract_to``, settings dict)."""
    path = Path(path)
    if not path.is_file():
        raise SSPError(f"{path}: no such file")
    try:
        z = zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise SSPError(f"{path}: not an SSP archive (not a zip file)") from None
    with z:
        if SSD_NAME not in z.namelist():
            raise SSPError(f"{path}: no {SSD_NAME} in the archive")
        try:
            root = ET.fromstring(z.read(SSD_NAME))
        except ET.ParseError as e:
            raise SSPError(f"{path}: {SSD_NAME}: invalid XML: {e}") from None
        dest = Path(extract_to or tempfile.mkdtemp(prefix="crashsim_ssp_"))
        system_el = root.find(_q("ssd", "System"))
        if system_el is None:
            raise SSPError(f"{path}: {SSD_NAME}: no ssd:System")
        comps = []
        elements = system_el.find(_q("ssd", "Elements"))
        for c in (elements if elements is not None else []):
            if c.tag != _q("ssd", "Component"):
                raise SSPError(f"{path}: {SSD_NAME}: only flat systems of ssd:Component are supported")
            name, src = c.get("name"), c.get("source")
            if not name or not src:
                raise SSPError(f"{path}: {SSD_NAME}: ssd:Component without name or source")
            if src not in z.namelist():
                raise SSPError(f"{path}: component {name}: source {src} not in the archive")
            z.extract(src, dest)
            params = {}
            for ps in c.iter(_q("ssv", "Parameter")):
                params[ps.get("name")] = _parse_value(ps, f"{path}: component {name}: parameter {ps.get('name')}")
            comps.append(Component(name, str(dest / src), params))
    conns = []
    ce = system_el.find(_q("ssd", "Connections"))
    for c in (ce if ce is not None else []):
        conns.append(Connection(c.get("startElement"), c.get("startConnector"),
                                c.get("endElement"), c.get("endConnector")))
    de = root.find(_q("ssd", "DefaultExperiment"))
    start = float(de.get("startTime", 0.0)) if de is not None else 0.0
    stop = float(de.get("stopTime", 1.0)) if de is not None else 1.0
    step = None
    fs = root.find(f".//{_q('osp', 'FixedStepAlgorithm')}")
    if fs is not None:
        step = float(fs.get("baseStepSize"))
    settings: dict[str, Any] = {"algorithm": "jacobi", "loop": "delay", "scenario_text": ""}
    m = root.find(f".//{_q('cs', 'Master')}")
    if m is not None:
        settings["algorithm"] = m.get("algorithm", "jacobi")
        settings["loop"] = m.get("loop", "delay")
        step = step or float(m.get("step"))
        sc = m.find(_q("cs", "Scenario"))
        settings["scenario_text"] = sc.text or "" if sc is not None else ""
    if step is None:
        raise SSPError(f"{path}: no step size (osp:FixedStepAlgorithm baseStepSize)")
    settings["name"] = root.get("name", path.stem)
    return System(comps, conns, start, stop, step), settings


def fmpy_parameter_set(system: System, skip_strings: bool = True):
    """A fmpy.ssp ParameterSet ("Component.name" = typed value) for simulate_ssp."""
    from fmpy.ssp.ssd import Parameter, ParameterSet
    ps = ParameterSet(name="crashsim")
    for comp in system.components:
        for k, v in comp.parameters.items():
            if isinstance(v, str) and skip_strings:
                continue
            p = Parameter(name=f"{comp.name}.{k}")
            p.value = v
            ps.parameters.append(p)
    return ps
