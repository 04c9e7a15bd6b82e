"""``modelDescription.xml`` for FMI 2.0 (Model Exchange and Co-Simulation in one FMU)."""

import xml.etree.ElementTree as ET

__all__ = ["LOG_CATEGORIES", "log_categories_c", "model_description_xml"]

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


def model_description_xml(model, guid, source_files, generation_tool):
    """The ``modelDescription.xml`` of a compiled model.

    Parameters
    ----------
    model : CompiledModel
    guid : str
        Derived from the generated sources, so identical sources give identical FMUs.
    source_files : list of str
        C files under ``sources/`` to compile.
    generation_tool : str
        The ``generationTool`` attribute (servolab's and rumoca's versions).

    Returns
    -------
    str
        The XML text (UTF-8 declaration, two-space indentation).
    """
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": model.name,
        "guid": guid,
        "description": model.description or f"{model.name} (servolab)",
        "generationTool": generation_tool,
        "variableNamingConvention": "flat",
        "numberOfEventIndicators": str(len(model.relations)),
    })
    for tag, extra in (("ModelExchange", {}),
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

    units = sorted({v.unit for v in model.variables if v.unit})
    if units:
        ud = ET.SubElement(root, "UnitDefinitions")
        for u in units:
            ET.SubElement(ud, "Unit", {"name": u})

    cats = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        ET.SubElement(cats, "Category", {"name": name, "description": text})

    exp = {"startTime": _fmt(model.experiment.get("StartTime", 0.0))}
    if "StopTime" in model.experiment:
        exp["stopTime"] = _fmt(model.experiment["StopTime"])
    if "Tolerance" in model.experiment:
        exp["tolerance"] = _fmt(model.experiment["Tolerance"])
    if "Interval" in model.experiment:
        exp["stepSize"] = _fmt(model.experiment["Interval"])
    ET.SubElement(root, "DefaultExperiment", exp)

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
        if v.type == "Real" and v.unit:
            type_attrs["unit"] = v.unit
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


def _unknown(parent, var, dependencies):
    attrs = {"index": str(var.vr + 1)}
    if var.vr in dependencies:
        attrs["dependencies"] = " ".join(str(d + 1) for d in dependencies[var.vr])
    ET.SubElement(parent, "Unknown", attrs)
