"""SSP packages of systems: fmpy reads what servolab writes; servolab reads it back into a system
that reproduces the run."""

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd
from numpy.lib.recfunctions import structured_to_unstructured as columns

from servolab import ConfigurationError, robot
from servolab.examples import SPLIT_ROBOT_CONNECTIONS, split_robot
from servolab.sim.ssp import read_ssp, write_ssp
from servolab.sim.system import cosimulate_system


def controller():
    move = robot.PointToPoint([0.0, 0.0], [0.3, -0.2], duration=0.03)
    pd = robot.PDGravity([120.0, 40.0], [8.0, 2.5], 1e-3, move,
                         feedback=robot.JointFeedback(("arm.q1", "arm.q2"), ("arm.w1", "arm.w2")))
    return robot.TorqueToVoltage(pd, inputs=("drive1.u", "drive2.u"))


@pytest.fixture(scope="module")
def system(fmu):
    return split_robot(fmu("ServoLab.Plants.CompliantVoltageDrive"),
                       fmu("ServoLab.Plants.SplitTwoLinkArm"),
                       {"drive1": {"c": 2500.0, "R": 2.0}, "arm": {"m2": 0.5, "q1_0": 0.0}})


def test_fmpy_reads_the_ssd_servolab_writes(system, tmp_path):
    path = write_ssp(system, tmp_path / "robot.ssp", name="robot")
    ssd = read_ssd(str(path))                           # validates against the SSP 1.0 schema
    assert ssd.name == "robot" and ssd.system.name == "robot"
    components = {c.name: c for c in ssd.system.elements}
    assert {n: c.source for n, c in components.items()} == {
        "drive1": "resources/CompliantVoltageDrive.fmu",
        "drive2": "resources/CompliantVoltageDrive.fmu", "arm": "resources/SplitTwoLinkArm.fmu"}
    assert {c.type for c in components.values()} == {"application/x-fmu-sharedlibrary"}
    kinds = {c.name: c.kind for c in components["arm"].connectors}
    assert kinds["tau1"] == "input" and kinds["q1"] == "output" and kinds["a1"] == "output"
    connections = [f"{c.startElement}.{c.startConnector} -> {c.endElement}.{c.endConnector}"
                   for c in ssd.system.connections]
    assert connections == list(SPLIT_ROBOT_CONNECTIONS)
    values = {p.name: (p.type, float(p.value)) for p in
              components["drive1"].parameterBindings[0].parameterValues[0].parameters}
    assert values == {"c": ("Real", 2500.0), "R": ("Real", 2.0)}
    assert "N.m" in {u.name for u in ssd.units}


def test_an_ssp_read_back_reproduces_the_run(system, tmp_path):
    path = write_ssp(system, tmp_path / "robot.ssp")
    back = read_ssp(path, tmp_path / "extracted")
    assert list(back.instances) == ["drive1", "drive2", "arm"]
    assert [str(c) for c in back.connections] == list(SPLIT_ROBOT_CONNECTIONS)
    assert back.start_values == system.start_values
    assert back.power == system.power
    runs = [cosimulate_system(s, controller(), stop_time=0.05, macro_step=1e-4,
                              scheme="gauss-seidel", extrapolation="linear")
            for s in (system, back)]
    assert np.array_equal(columns(runs[0].samples), columns(runs[1].samples))
    assert np.array_equal(columns(runs[0].trace), columns(runs[1].trace))
    assert runs[0].energy_error == runs[1].energy_error


def test_unreadable_ssp_is_a_configuration_error(tmp_path):
    bad = tmp_path / "bad.ssp"
    bad.write_text("not a zip")
    with pytest.raises(ConfigurationError, match="not a readable SSP package"):
        read_ssp(bad)
