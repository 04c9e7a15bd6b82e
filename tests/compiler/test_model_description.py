"""modelDescription.xml of the plants (issue 12, item 13): units with their SI base units,
type definitions, units of derivatives, the model's description, default experiment,
nominal values and the library version.  Expected values are written out by hand."""

import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.validation import validate_fmu

import servolab

PLANTS = ["VoltageDrive", "PWMDrive", "AveragedDrive", "GateDrive", "TwoLinkArm", "TwoAxisRobot"]


def description(path):
    with zipfile.ZipFile(path) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def variable(root, name):
    return next(sv for sv in root.iter("ScalarVariable") if sv.get("name") == name)


@pytest.fixture(scope="module")
def voltage(fmu):
    return description(fmu("ServoLab.Plants.VoltageDrive"))


def test_base_units(voltage):
    base = {u.get("name"): dict(u.find("BaseUnit").attrib) for u in voltage.iter("Unit")}
    assert base["Ohm"] == {"kg": "1", "m": "2", "s": "-3", "A": "-2"}
    assert base["N.m.s/rad"] == {"kg": "1", "m": "2", "s": "-1", "rad": "-1"}
    assert base["kg.m2"] == {"kg": "1", "m": "2"}
    assert base["rad/s2"] == {"s": "-2", "rad": "1"}
    assert base["H"] == {"kg": "1", "m": "2", "s": "-2", "A": "-2"}
    assert base["1"] == {}
    assert all(u.find("BaseUnit") is not None for u in voltage.iter("Unit"))


def test_declared_types_and_derivative_units(voltage):
    types = {t.get("name"): t.find("Real").attrib for t in voltage.iter("SimpleType")}
    assert types["AngularVelocity"] == {"quantity": "AngularVelocity", "unit": "rad/s"}
    assert types["Resistance"] == {"quantity": "Resistance", "unit": "Ohm"}
    w = variable(voltage, "w_l").find("Real")
    assert w.get("declaredType") == "AngularVelocity" and w.get("unit") == "rad/s"
    units = {}
    for sv in voltage.iter("ScalarVariable"):
        real = sv.find("Real")
        if real is not None and real.get("derivative"):
            state = list(voltage.iter("ScalarVariable"))[int(real.get("derivative")) - 1]
            units[state.get("name")] = real.get("unit")
    assert units == {"load.phi": "rad/s", "load.w": "rad/s2", "motor.inductor.i": "A/s"}


def test_description_version_and_default_experiment(voltage, fmu):
    assert voltage.get("description") == ("Voltage-driven DC motor, ideal gear and damped load "
                                          "inertia (single-axis joint drive)")
    assert voltage.get("version") == "0.1.0"            # ServoLab/package.mo's version annotation
    assert voltage.find("DefaultExperiment").attrib == {
        "startTime": "0.0", "stopTime": "0.1", "tolerance": "1e-06", "stepSize": "0.0001"}
    pwm = description(fmu("ServoLab.Plants.PWMDrive"))     # no Interval: (0.02 - 0) / 500
    assert pwm.find("DefaultExperiment").get("stepSize") == "4e-05"
    assert variable(pwm, "m").find("Real").get("unit") == "1"


def test_nominal_from_the_declaration(tmp_path):
    (tmp_path / "Nominal.mo").write_text(
        'model Nominal "A state with a nominal value"\n'
        '  Real x(start = 1, nominal = 10, unit = "m");\nequation\n  der(x) = -x;\nend Nominal;\n')
    root = description(servolab.build_fmu(tmp_path / "Nominal.mo", "Nominal", tmp_path))
    assert variable(root, "x").find("Real").get("nominal") == "10.0"
    assert root.get("description") == "A state with a nominal value"
    assert root.get("version") is None                  # not part of a package
    assert root.find("DefaultExperiment").get("stepSize") == "0.001"


@pytest.mark.parametrize("model", PLANTS)
def test_every_plant_validates_and_has_a_step_size(fmu, model):
    path = fmu(f"ServoLab.Plants.{model}")
    assert validate_fmu(str(path)) == []
    root = description(path)
    assert float(root.find("DefaultExperiment").get("stepSize")) > 0
    assert root.get("version") == "0.1.0"


def test_capability_flags(voltage):
    """What the runtime implements is declared (issue 12, item 12): FMU states and their
    serialization, and that fmi2CompletedIntegratorStep never asks for an event."""
    me, cs = voltage.find("ModelExchange"), voltage.find("CoSimulation")
    assert me.get("completedIntegratorStepNotNeeded") == "true"
    for interface in (me, cs):
        assert interface.get("canGetAndSetFMUstate") == "true"
        assert interface.get("canSerializeFMUstate") == "true"
