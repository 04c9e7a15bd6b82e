"""The runtime's logger calls pass their text as an argument of a "%s" format, so a "%" in an
importer-supplied GUID or instance name or in a Modelica assert message is printed, not
interpreted (it crashed the process with fmpy's default callbacks)."""

import subprocess
import sys

FORMAT_PROBE = r"""
import sys
import fmpy
from fmpy.fmi2 import FMU2Slave
from fmpy.model_description import read_model_description

path = sys.argv[1]
md = read_model_description(path)
unzip = fmpy.extract(path)
messages = []
def logger(*args):
    messages.append(args)
for guid, name in (("{%s%s%s%s%s%s%s%s%n}", "plain"), (md.guid, "inst%s%n%s%s%s")):
    slave = FMU2Slave(guid=guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    try:
        slave.instantiate(loggingOn=True)
        slave.setupExperiment()
        slave.setReal([next(v.valueReference for v in md.modelVariables if v.name == "L")], [0.0])
        slave.enterInitializationMode()      # rejects L = 0 with an error message naming it
    except Exception:
        pass
print("survived")
"""


def test_percent_signs_in_guid_instance_name_and_messages_do_not_crash(fmu):
    out = subprocess.run([sys.executable, "-c", FORMAT_PROBE, str(fmu("ServoLab.Plants.VoltageDrive"))],
                         capture_output=True, text=True)
    assert out.returncode == 0 and "survived" in out.stdout, (out.returncode, out.stderr[-2000:])
