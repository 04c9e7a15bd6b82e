"""SSP (System Structure and Parameterization 1.0) packages of a :class:`~servolab.sim.system.System`.

:func:`write_ssp` writes ``SystemStructure.ssd`` and the FMUs under ``resources/``
(one file per distinct FMU, shared by the instances of it) into a zip archive:

* one ``ssd:Component`` per instance (``type="application/x-fmu-sharedlibrary"``,
  ``source="resources/<file>.fmu"``) with a ``ssd:Connector`` per input and output
  (kind, ``ssc:Real``/``Integer``/``Boolean`` type and unit, as the FMU declares
  them), and the instance's start values as an inline ``ssv:ParameterSet``;
* one ``ssd:Connection`` per connection (``startElement.startConnector`` is the
  output);
* the units used, with their SI base-unit exponents (``ssd:Units``);
* the power bonds, which SSP has no element for, as an ``ssc:Annotation`` of type
  ``org.servolab.power``.

The result validates against the SSP 1.0 schema and :func:`fmpy.ssp.ssd.read_ssd`
reads it.  :func:`read_ssp` reads such a package (servolab's or another tool's, as
long as it is one flat system of FMU components connected without transformations)
back into a System whose FMUs are extracted next to it.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..errors import ConfigurationError
from .system import System, _Coupling, _SystemPlant

__all__ = ["write_ssp", "read_ssp"]

_NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
_POWER = "org.servolab.power"
_FMU_TYPE = "application/x-fmu-sharedlibrary"
#: SI base-unit exponents of the units servolab's FMUs use (ssc:BaseUnit attributes).
_BASE_UNITS = {
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1}, "A": {"A": 1}, "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2}, "m": {"m": 1}, "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2}, "s": {"s": 1}, "W": {"kg": 1, "m": 2, "s": -3},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2}, "kg.m2": {"kg": 1, "m": 2}, "kg": {"kg": 1},
    "Hz": {"s": -1}, "S": {"kg": -1, "m": -2, "s": 3, "A": 2}, "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1}, "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1}, "J": {"kg": 1, "m": 2, "s": -2},
}

for _prefix, _uri in _NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(prefix, tag):
    return f"{{{_NS[prefix]}}}{tag}"


def _text(value, kind):
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Real":
        return repr(float(value))
    return str(value)


def _component(elements, name, source, plant, values, units):
    comp = ET.SubElement(elements, _q("ssd", "Component"),
                         {"name": name, "source": source, "type": _FMU_TYPE})
    connectors = ET.SubElement(comp, _q("ssd", "Connectors"))
    for info in plant.variables.values():
        if info.causality not in ("input", "output"):
            continue
        con = ET.SubElement(connectors, _q("ssd", "Connector"),
                            {"name": info.name, "kind": info.causality})
        if info.type in ("Real", "Integer", "Boolean"):
            attrs = {"unit": info.unit} if info.type == "Real" and info.unit else {}
            ET.SubElement(con, _q("ssc", info.type), attrs)
            if attrs:
                units.add(info.unit)
    if values:
        bindings = ET.SubElement(comp, _q("ssd", "ParameterBindings"))
        binding = ET.SubElement(bindings, _q("ssd", "ParameterBinding"),
                                {"type": "application/x-ssp-parameter-set"})
        inline = ET.SubElement(binding, _q("ssd", "ParameterValues"))
        pset = ET.SubElement(inline, _q("ssv", "ParameterSet"),
                             {"version": "1.0", "name": f"{name}.parameters"})
        params = ET.SubElement(pset, _q("ssv", "Parameters"))
        for var, value in values.items():
            kind = plant.info(var).type
            kind = kind if kind in ("Real", "Integer", "Boolean", "String") else "Real"
            param = ET.SubElement(params, _q("ssv", "Parameter"), {"name": var})
            ET.SubElement(param, _q("ssv", kind), {"value": _text(plant.typed(var, value), kind)})


def write_ssp(system: System, path: str | os.PathLike, name: str = "system") -> Path:
    """Write `system` as an SSP 1.0 package (``.ssp``: SSD, FMUs, parameter values).

    Parameters
    ----------
    system : System
        Checked first (the instances are opened, nothing is stepped).
    path : str or pathlib.Path
        The ``.ssp`` file to write (replaced if it exists).
    name : str
        Name of the SSD and its system.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigurationError
        As :meth:`System.check`, or a missing FMU file.
    """
    path = Path(path)
    opened = _SystemPlant(system, _Coupling.default())
    try:
        root = ET.Element(_q("ssd", "SystemStructureDescription"),
                          {"version": "1.0", "name": name})
        top = ET.SubElement(root, _q("ssd", "System"), {"name": name})
        elements = ET.SubElement(top, _q("ssd", "Elements"))
        sources, units = {}, set()
        for inst, fmu in system.instances.items():
            key = Path(fmu).resolve()
            if key not in sources:
                stem, n = Path(fmu).stem, 1
                while f"resources/{stem}.fmu" in sources.values():
                    stem, n = f"{Path(fmu).stem}_{n}", n + 1
                sources[key] = f"resources/{stem}.fmu"
            _component(elements, inst, sources[key], opened.plants[inst],
                       system.start_values.get(inst, {}), units)
    finally:
        opened.free()
    if system.connections:
        conns = ET.SubElement(top, _q("ssd", "Connections"))
        for c in system.connections:
            (a, y), (b, u) = c.source.split(".", 1), c.target.split(".", 1)
            ET.SubElement(conns, _q("ssd", "Connection"), {"startElement": a, "startConnector": y,
                                                          "endElement": b, "endConnector": u})
    if system.power:
        annotations = ET.SubElement(top, _q("ssd", "Annotations"))
        note = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": _POWER})
        bonds = ET.SubElement(note, "PowerBonds")
        for bond, names in system.power.items():
            ET.SubElement(bonds, "Bond", {"name": bond, "effortA": names[0], "flowA": names[1],
                                          "effortB": names[2], "flowB": names[3]})
    _units(root, units)
    ET.indent(root)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd",
                    ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for fmu, source in sources.items():
            zf.write(fmu, source)
    os.replace(tmp, path)
    return path


def _units(root, units):
    known = sorted(u for u in units if u in _BASE_UNITS)
    if not known:
        return
    element = ET.SubElement(root, _q("ssd", "Units"))
    for unit in known:
        u = ET.SubElement(element, _q("ssc", "Unit"), {"name": unit})
        ET.SubElement(u, _q("ssc", "BaseUnit"), {k: str(v) for k, v in _BASE_UNITS[unit].items()})


_EXTRACTED: list[str] = []


@atexit.register
def _cleanup():  # pragma: no cover - at exit
    for directory in _EXTRACTED:
        shutil.rmtree(directory, ignore_errors=True)


def _value(param, name):
    for kind in ("Real", "Integer", "Boolean", "String"):
        element = param.find(f"ssv:{kind}", _NS)
        if element is not None:
            text = element.get("value")
            if kind == "Real":
                return float(text)
            if kind == "Integer":
                return int(text)
            if kind == "Boolean":
                return text in ("true", "1")
            return text
    raise ConfigurationError(f"parameter {name!r} has no Real, Integer, Boolean or String value",
                             name=name)


def _parameters(component, name):
    values = {}
    for pset in component.iterfind("ssd:ParameterBindings/ssd:ParameterBinding/"
                                   "ssd:ParameterValues/ssv:ParameterSet", _NS):
        for param in pset.iterfind("ssv:Parameters/ssv:Parameter", _NS):
            values[param.get("name")] = _value(param, f"{name}.{param.get('name')}")
    for binding in component.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", _NS):
        if binding.get("source"):
            raise ConfigurationError(f"component {name!r}: parameter sets in separate files "
                                     f"(source={binding.get('source')!r}) are not supported",
                                     name=name)
    return values


def read_ssp(path: str | os.PathLike, directory: str | os.PathLike | None = None) -> System:
    """Read an SSP package into a :class:`System` (its FMUs extracted to `directory`).

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.ssp`` file.
    directory : str or pathlib.Path, optional
        Where the FMUs are extracted; default a temporary directory removed at exit.

    Returns
    -------
    System
        Instances (components), connections, start values (inline parameter sets) and
        servolab's power bonds (annotation).

    Raises
    ------
    ConfigurationError
        Not an SSP, a component that is not an FMU, a nested system, a connection with
        a transformation or to the system's own connectors.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            root = ET.fromstring(zf.read("SystemStructure.ssd"))
            if directory is None:
                directory = tempfile.mkdtemp(prefix="servolab_ssp_")
                _EXTRACTED.append(directory)
            directory = Path(directory)
            top = root.find("ssd:System", _NS)
            instances, start_values = {}, {}
            if top.find("ssd:Elements/ssd:System", _NS) is not None:
                raise ConfigurationError(f"{path}: nested systems are not supported", name="System")
            for comp in top.iterfind("ssd:Elements/ssd:Component", _NS):
                name, source = comp.get("name"), comp.get("source")
                if comp.get("type", _FMU_TYPE) != _FMU_TYPE or not source.endswith(".fmu"):
                    raise ConfigurationError(f"component {name!r} ({source}) is not an FMU",
                                             name=name)
                target = directory / source
                if not target.exists():
                    target.parent.mkdir(parents=True, exist_ok=True)
                    target.write_bytes(zf.read(source))
                instances[name] = target
                start_values[name] = _parameters(comp, name)
    except (zipfile.BadZipFile, KeyError, ET.ParseError, AttributeError) as exc:
        raise ConfigurationError(f"{path} is not a readable SSP package: {exc}",
                                 name=str(path)) from None
    connections = []
    for c in top.iterfind("ssd:Connections/ssd:Connection", _NS):
        if c.get("startElement") is None or c.get("endElement") is None:
            raise ConfigurationError(f"connection to the system's own connectors "
                                     f"({c.get('startConnector')} -> {c.get('endConnector')}) is "
                                     f"not supported", name=str(c.get("startConnector")))
        text = (f"{c.get('startElement')}.{c.get('startConnector')} -> "
                f"{c.get('endElement')}.{c.get('endConnector')}")
        if any(child.tag.endswith("Transformation") for child in c):
            raise ConfigurationError(f"connection {text}: transformations are not supported",
                                     name=text)
        connections.append(text)
    power = {b.get("name"): (b.get("effortA"), b.get("flowA"), b.get("effortB"), b.get("flowB"))
             for note in top.iterfind("ssd:Annotations/ssc:Annotation", _NS)
             if note.get("type") == _POWER for b in note.iter("Bond")}
    return System(instances, connections, {k: v for k, v in start_values.items() if v}, power)

