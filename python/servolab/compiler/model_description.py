"""``modelDescription.xml`` for FMI 2.0 (Model Exchange and Co-Simulation in one FMU)."""

import math
import re
import xml.etree.ElementTree as ET

__all__ = ["LOG_CATEGORIES", "log_categories_c", "model_description_xml", "base_unit",
           "DEFAULT_INTERVALS"]

#: Communication intervals of the default experiment when the model's
#: ``experiment`` annotation gives no ``Interval``: stepSize = (stop - start) / 500
#: (as Modelica tools default), or 1e-3 s without a StopTime.
DEFAULT_INTERVALS = 500

_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
#: SI exponents (kg, m, s, A, K, mol, cd, rad) and factor of the unit symbols
#: the library uses (Modelica unit syntax: ``N.m.s/rad``, ``kg.m2``, ``rad/s2``).
_SYMBOLS = {
    "kg": ((1, 0, 0, 0, 0, 0, 0, 0), 1.0), "g": ((1, 0, 0, 0, 0, 0, 0, 0), 1e-3),
    "m": ((0, 1, 0, 0, 0, 0, 0, 0), 1.0), "s": ((0, 0, 1, 0, 0, 0, 0, 0), 1.0),
    "A": ((0, 0, 0, 1, 0, 0, 0, 0), 1.0), "K": ((0, 0, 0, 0, 1, 0, 0, 0), 1.0),
    "mol": ((0, 0, 0, 0, 0, 1, 0, 0), 1.0), "cd": ((0, 0, 0, 0, 0, 0, 1, 0), 1.0),
    "rad": ((0, 0, 0, 0, 0, 0, 0, 1), 1.0), "deg": ((0, 0, 0, 0, 0, 0, 0, 1), math.pi / 180),
    "Hz": ((0, 0, -1, 0, 0, 0, 0, 0), 1.0), "N": ((1, 1, -2, 0, 0, 0, 0, 0), 1.0),
    "J": ((1, 2, -2, 0, 0, 0, 0, 0), 1.0), "W": ((1, 2, -3, 0, 0, 0, 0, 0), 1.0),
    "C": ((0, 0, 1, 1, 0, 0, 0, 0), 1.0), "V": ((1, 2, -3, -1, 0, 0, 0, 0), 1.0),
    "Ohm": ((1, 2, -3, -2, 0, 0, 0, 0), 1.0), "S": ((-1, -2, 3, 2, 0, 0, 0, 0), 1.0),
    "H": ((1, 2, -2, -2, 0, 0, 0, 0), 1.0), "F": ((-1, -2, 4, 2, 0, 0, 0, 0), 1.0),
    "1": ((0, 0, 0, 0, 0, 0, 0, 0), 1.0),
}
#: Quantity of a unit, as ServoLab.SIunits declares it.  rumoca 0.10.2's DAE
#: gives a variable's unit but neither its declared type nor its quantity, so
#: the type definitions are derived from the unit (one type per quantity).
_QUANTITIES = {
    "s": "Time", "Hz": "Frequency", "V": "ElectricPotential", "A": "ElectricCurrent",
    "Ohm": "Resistance", "S": "Conductance", "H": "Inductance", "F": "Capacitance", "W": "Power",
    "rad": "Angle", "rad/s": "AngularVelocity", "rad/s2": "AngularAcceleration", "N.m": "Torque",
    "kg.m2": "MomentOfInertia", "N.m.s/rad": "RotationalDampingConstant",
    "N.m/A": "ElectricalTorqueConstant", "m": "Length", "m/s": "Velocity", "m/s2": "Acceleration",
    "kg": "Mass", "N": "Force", "N.s/m": "TranslationalDampingConstant", "J": "Energy",
}


def base_unit(unit):
    """The SI base-unit exponents and factor of a Modelica unit string.

    Parameters
    ----------
    unit : str
        E.g. ``"N.m.s/rad"``, ``"kg.m2"``, ``"rad/s2"``, ``"1"``.

    Returns
    -------
    dict or None
        The ``BaseUnit`` attributes (nonzero exponents of kg, m, s, A, K, mol,
        cd, rad; ``factor`` if not 1) as strings; None for a symbol outside
        the table.
    """
    exponents, factor = [0] * len(_BASE), 1.0
    numerator, *denominators = re.sub(r"[()]", "", unit).split("/")
    parts = [(p, 1) for p in numerator.split(".")] + [(p, -1) for d in denominators for p in d.split(".")]
    for part, sign in parts:
        m = re.fullmatch(r"([A-Za-z]+|1)([+-]?\d+)?", part)
        if not m or m.group(1) not in _SYMBOLS:
            return None
        power = sign * int(m.group(2) or 1)
        symbol_exponents, symbol_factor = _SYMBOLS[m.group(1)]
        exponents = [e + power * k for e, k in zip(exponents, symbol_exponents, strict=True)]
        factor *= symbol_factor ** power
    attrs = {name: str(e) for name, e in zip(_BASE, exponents, strict=True) if e}
    if factor != 1.0:
        attrs["factor"] = repr(factor)
    return attrs


def _derivative_unit(unit):
    """The unit of der(x) for x in `unit` (``rad`` -> ``rad/s``, ``rad/s`` -> ``rad/s2``)."""
    if not unit or unit == "1":
        return "1/s"
    if unit.endswith("/s"):
        return unit + "2"
    numerator, slash, denominator = unit.partition("/")
    return f"{numerator}/({denominator}.s)" if slash else unit + "/s"

#: The log categories of the runtime, defined here only: FMI name, the C
#: enumerator runtime/fmi2.c uses, description.  modelDescription.xml lists
#: them and :func:`log_categories_c` generates the C side (``config.h``).
_LOG_CATEGORY_TABLE = (
    ("logEvents", "LOG_EVENTS", "Events: relations changing, time and state events"),
    ("logSingularLinearSystems", "LOG_SINGULAR", "Singular linear systems"),
    ("logNonlinearSystems", "LOG_NONLINEAR", "Nonlinear systems"),
    ("logStatusWarning", "LOG_WARNING", "Warnings"),
    ("logStatusError", "LOG_ERROR", "Errors"),
    ("logAll", "LOG_ALL", "Everything"),
)

#: Log categories of the runtime: FMI name -> description.
LOG_CATEGORIES = {name: text for name, _, text in _LOG_CATEGORY_TABLE}


def log_categories_c():
    """The C definition of the log categories, for ``config.h``.

    Returns
    -------
    list of str
        Lines defining the X-macro ``SL_LOG_CATEGORIES(X)`` with one
        ``X(enumerator, "fmiName")`` per category, in the order of
        :data:`LOG_CATEGORIES`; runtime/fmi2.c builds its enum and name table
        from it.
    """
    lines = ["/* FMI log categories (servolab.compiler.model_description.LOG_CATEGORIES) */",
             "#define SL_LOG_CATEGORIES(X) \\"]
    entries = [f'    X({cid}, "{name}")' for name, cid, _ in _LOG_CATEGORY_TABLE]
    lines += [entry + " \\" for entry in entries[:-1]] + entries[-1:]
    return lines


def _fmt(x):
    return repr(float(x))


def _start_text(var):
    if var.type == "Boolean":
        return "true" if var.start else "false"
    if var.type == "Integer":
        return str(int(round(var.start)))
    return _fmt(var.start)


def model_description_xml(model, guid, source_files, generation_tool, version=None, nominals=None):
    """The ``modelDescription.xml`` of a compiled model.

    Long because it writes every element of the file in its order; each is
    a few lines.

    Parameters
    ----------
    model : CompiledModel
    guid : str
        Derived from the generated sources, so identical sources give identical FMUs.
    source_files : list of str
        C files under ``sources/`` to compile.
    generation_tool : str
        The ``generationTool`` attribute (servolab's and rumoca's versions).
    version : str, optional
        The ``version`` attribute: the version annotation of the model's library.
    nominals : dict, optional
        Variable name -> the ``nominal`` its declaration gives.

    Returns
    -------
    str
        The XML text (UTF-8 declaration, two-space indentation).
    """
    nominals = nominals or {}
    units = {v.vr: v.unit for v in model.variables if v.type == "Real" and v.unit}
    for v in model.variables:       # der(x) in the unit of x per second
        if v.derivative_of is not None:
            state = next(s for s in model.variables if s.vr == v.derivative_of)
            units[v.vr] = _derivative_unit(state.unit)
    header = {
        "fmiVersion": "2.0",
        "modelName": model.name,
        "guid": guid,
        "description": model.description or f"{model.name} (servolab)",
        "generationTool": generation_tool,
        "variableNamingConvention": "flat",
        "numberOfEventIndicators": str(len(model.relations)),
    }
    if version:
        header["version"] = version
    root = ET.Element("fmiModelDescription", header)
    # fmi2CompletedIntegratorStep never asks for an event (no step events, no dynamic state
    # selection): importers may skip it
    for tag, extra in (("ModelExchange", {"completedIntegratorStepNotNeeded": "true"}),
                       ("CoSimulation", {"canHandleVariableCommunicationStepSize": "true"})):
        el = ET.SubElement(root, tag, {
            "modelIdentifier": model.identifier,
            "needsExecutionTool": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "false",
            "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true",
            "providesDirectionalDerivative": "false",
            **extra,
        })
        files = ET.SubElement(el, "SourceFiles")
        for name in source_files:
            ET.SubElement(files, "File", {"name": name})

    if units:
        ud = ET.SubElement(root, "UnitDefinitions")
        for u in sorted(set(units.values())):
            unit_el = ET.SubElement(ud, "Unit", {"name": u})
            base = base_unit(u)
            if base is not None:
                ET.SubElement(unit_el, "BaseUnit", base)
    quantities = sorted({_QUANTITIES[u] for u in units.values() if u in _QUANTITIES})
    if quantities:
        td = ET.SubElement(root, "TypeDefinitions")
        unit_of = {q: u for u, q in _QUANTITIES.items()}
        for q in quantities:
            st = ET.SubElement(td, "SimpleType", {"name": q})
            ET.SubElement(st, "Real", {"quantity": q, "unit": unit_of[q]})

    cats = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        ET.SubElement(cats, "Category", {"name": name, "description": text})
    ET.SubElement(root, "DefaultExperiment", _default_experiment(model.experiment))

    mv = ET.SubElement(root, "ModelVariables")
    for v in model.variables:
        attrs = {"name": v.name, "valueReference": str(v.vr)}
        if v.description:
            attrs["description"] = v.description
        attrs["causality"] = v.causality
        attrs["variability"] = v.variability
        if v.initial and not (v.causality == "parameter" and v.initial == "exact") \
                and not (v.causality == "calculatedParameter" and v.initial == "calculated"):
            attrs["initial"] = v.initial
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        type_attrs = {}
        unit = units.get(v.vr)
        if unit in _QUANTITIES:
            type_attrs["declaredType"] = _QUANTITIES[unit]
        if unit:
            type_attrs["unit"] = unit
        if v.derivative_of is not None:
            type_attrs["derivative"] = str(v.derivative_of + 1)
        has_start = v.causality in ("parameter", "input") or v.initial == "exact"
        if has_start:
            type_attrs["start"] = _start_text(v)
        if v.type != "Boolean":
            if v.min is not None:
                type_attrs["min"] = _fmt(v.min) if v.type == "Real" else str(int(v.min))
            if v.max is not None:
                type_attrs["max"] = _fmt(v.max) if v.type == "Real" else str(int(v.max))
        if v.type == "Real" and nominals.get(v.name) is not None:
            type_attrs["nominal"] = _fmt(nominals[v.name])
        ET.SubElement(sv, v.type, type_attrs)

    ms = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in model.variables if v.causality == "output"]
    if outputs:
        el = ET.SubElement(ms, "Outputs")
        for v in outputs:
            _unknown(el, v, model.dependencies)
    if model.derivatives:
        el = ET.SubElement(ms, "Derivatives")
        for v in model.derivatives:
            _unknown(el, v, model.dependencies)
    initial = [v for v in model.variables if v.vr in model.initial_dependencies]
    if initial:
        el = ET.SubElement(ms, "InitialUnknowns")
        for v in initial:
            _unknown(el, v, model.initial_dependencies)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _default_experiment(experiment):
    start = float(experiment.get("StartTime", 0.0))
    exp = {"startTime": _fmt(start)}
    if "StopTime" in experiment:
        exp["stopTime"] = _fmt(experiment["StopTime"])
    if "Tolerance" in experiment:
        exp["tolerance"] = _fmt(experiment["Tolerance"])
    if "Interval" in experiment:
        exp["stepSize"] = _fmt(experiment["Interval"])
    elif "StopTime" in experiment and float(experiment["StopTime"]) > start:
        exp["stepSize"] = _fmt((float(experiment["StopTime"]) - start) / DEFAULT_INTERVALS)
    else:
        exp["stepSize"] = _fmt(1e-3)
    return exp


def _unknown(parent, var, dependencies):
    attrs = {"index": str(var.vr + 1)}
    if var.vr in dependencies:
        attrs["dependencies"] = " ".join(str(d + 1) for d in dependencies[var.vr])
    ET.SubElement(parent, "Unknown", attrs)
