"""The plant layer (servolab.Plant): typed access, extraction once per process with
clean-up (also in pool workers and on error paths), reset reuse, log collection,
the model description's units and descriptions.

Expected values come from the Modelica sources (declared units, descriptions,
types) and from fresh instances run side by side, never from Plant itself.
"""

import glob
import math
import multiprocessing
import os
import shutil
import tempfile

import numpy as np
import pytest

from servolab import ConfigurationError, FMUError, Plant

VOLTAGE, GATE = "ServoLab.Plants.VoltageDrive", "ServoLab.Plants.GateDrive"
OUTPUTS = ["i", "w_m", "phi_l"]


def extracted_dirs():
    return set(glob.glob(os.path.join(tempfile.gettempdir(), "servolab_fmu_*")))


def run(plant, start_values, times=(0.01, 0.02, 0.05)):
    plant.initialize(start_values)
    return plant.sample(times, OUTPUTS)


def test_units_descriptions_and_types_come_from_the_model(fmu):
    with Plant(fmu(GATE)) as plant:
        # declared in ServoLab.Machines.DCMotor / Plants.GateDrive / SIunits
        assert plant.info("R").unit == "Ohm" and plant.info("R").causality == "parameter"
        assert plant.info("Kt").unit == "N.m/A"
        assert plant.info("w_l").unit == "rad/s" and plant.info("w_l").causality == "output"
        assert plant.info("i").description == "Armature current"
        assert plant.info("gates").type == "Integer" and plant.info("gates").causality == "input"
        assert plant.info("freewheeling").type == "Boolean"
        assert plant.names("input") == ["tau_ext", "gates"]
        assert plant.names("input", "Real") == ["tau_ext"]
        with pytest.raises(ConfigurationError, match="'nosuch'"):
            plant.info("nosuch")


@pytest.mark.parametrize("name,value,message", [
    ("gates", 1.5, "not a whole number"),
    ("gates", 2**31, "32-bit"),
    ("gates", -2**31 - 1, "32-bit"),
    ("freewheeling", 2, "neither 0/False nor 1/True"),
    ("R", "abc", "must be a number"),
    ("R", math.nan, "finite"),
    ("R", math.inf, "finite"),
])
def test_values_that_do_not_fit_the_type_are_refused(fmu, name, value, message):
    with Plant(fmu(GATE)) as plant:
        with pytest.raises(ConfigurationError, match=message) as info:
            plant.initialize({name: value})
        assert info.value.name == name and repr(name) in str(info.value)


def test_typed_values_are_set_and_read_with_their_type(fmu):
    with Plant.open(fmu(GATE), {"gates": 2.0, "freewheeling": 0, "R": 3}) as plant:
        assert plant.get_value("gates") == 2 and isinstance(plant.get_value("gates"), int)
        assert plant.get_value("freewheeling") is False
        assert plant.get(["R"])[0] == 3.0
        with pytest.raises(ConfigurationError, match="Integer"):
            plant.get(["gates"])


def test_outputs_and_states_have_no_settable_start_value(fmu):
    with Plant(fmu(VOLTAGE)) as plant:
        with pytest.raises(ConfigurationError, match="'w_l'.*no settable start value"):
            plant.initialize({"w_l": 1.0})


def test_reset_reuses_the_instance_bit_for_bit(fmu):
    """fmi2Reset, then other parameters: equal to fresh instances run with the same ones."""
    path = fmu(VOLTAGE)
    with Plant(path) as reused:
        first = run(reused, {"u": 12.0})
        reused.reset()
        second = run(reused, {"u": 6.0, "R": 2.5})
        reused.reset()
        third = run(reused, {"u": 12.0})
    with Plant(path) as fresh:
        expected_first = run(fresh, {"u": 12.0})
    with Plant(path) as fresh:
        expected_second = run(fresh, {"u": 6.0, "R": 2.5})
    np.testing.assert_array_equal(first, expected_first)
    np.testing.assert_array_equal(second, expected_second)
    np.testing.assert_array_equal(third, expected_first)
    assert not np.array_equal(first, second)


def test_initialization_failure_is_an_fmu_error_with_the_log(fmu):
    with Plant(fmu(VOLTAGE)) as plant:
        with pytest.raises(FMUError) as info:
            plant.initialize({"L": 0.0})
    err = info.value
    assert err.function == "fmi2EnterInitializationMode" and err.status == 3
    assert any("inductance L" in line for line in err.log), err.log
    assert "FMU log" in str(err) and err.time == 0.0


def test_failing_statuses_of_the_loop_calls_are_fmu_errors(fmu):
    """step_to, RealVector.read and write call the FMU directly: a status above
    fmi2Warning is the FMUError fmpy's wrapper led to (function, status, log, chained
    FMICallException).  SqrtPlant's der(xs) = sqrt(u) fails for u < 0, and the runtime
    then refuses every call of the instance."""
    from fmpy.fmi1 import FMICallException

    with Plant.open(fmu("SqrtPlant")) as plant:
        outputs, u = plant.real_vector(plant.names("output", "Real")), plant.real_vector(["u"])
        u.write([-1.0])
        calls = [("fmi2DoStep", "(step to t = 0.01 s)", lambda: plant.step_to(0.01)),
                 ("fmi2GetReal", "(fmi2GetReal)", outputs.read),
                 ("fmi2SetReal", "(setting inputs)", u.write)]
        for function, what, call in calls:
            with pytest.raises(FMUError) as info:
                call()
            err = info.value
            assert (err.function, err.status) == (function, 3)
            assert str(err).startswith(f"{function} failed with status 3 (error) at t = 0 s {what}")
            assert isinstance(err.__cause__, FMICallException)
        assert any("der(xs)" in line for line in err.log) and "der(xs)" in str(err)


def test_step_to_needs_a_co_simulation_instance(fmu):
    with Plant(fmu(VOLTAGE), "ModelExchange") as plant:
        with pytest.raises(ConfigurationError, match="Co-Simulation"):
            plant.step_to(0.01)


def test_extracted_once_per_content(fmu, tmp_path):
    """Two instances and a copy of the file under another name share one extraction;
    a different FMU gets its own."""
    path = fmu(VOLTAGE)
    copy = tmp_path / "copy.fmu"
    shutil.copyfile(path, copy)
    before = extracted_dirs()
    with Plant(path), Plant(path), Plant(copy):
        pass
    with Plant(fmu(GATE)):
        pass
    assert len(extracted_dirs() - before) <= 2


def test_a_file_rewritten_in_place_is_hashed_again(fmu, tmp_path, monkeypatch):
    """The digest kept for a file's stat signature is not reused once the file changes
    (every file counts as settled here, so the kept digest would be used if it matched)."""
    from servolab.sim import plant as plant_module
    monkeypatch.setattr(plant_module, "_SETTLED_NS", -1)
    path = tmp_path / "drive.fmu"
    shutil.copyfile(fmu(VOLTAGE), path)
    with Plant(path) as first:
        assert first.model_name == VOLTAGE
    with Plant(path) as again:
        assert again.model_name == VOLTAGE
    path.write_bytes(open(fmu(GATE), "rb").read())   # same inode, new contents
    with Plant(path) as rewritten:
        assert rewritten.model_name == GATE
    before = path.stat()
    path.write_bytes(b"\0" * before.st_size)          # same inode and size, a later mtime
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns + 1_000_000_000))
    with pytest.raises(ConfigurationError, match="drive.fmu"):
        Plant(path)


def test_a_broken_fmu_leaves_nothing_behind(tmp_path):
    bad = tmp_path / "bad.fmu"
    bad.write_bytes(b"PK\x03\x04 not really a zip file")
    before = extracted_dirs()
    with pytest.raises(ConfigurationError, match="bad.fmu"):
        Plant(bad)
    with pytest.raises(ConfigurationError, match="not found"):
        Plant(tmp_path / "missing.fmu")
    assert extracted_dirs() == before


def _extract_in_worker(path):
    with Plant(path) as plant:
        plant.initialize({"gates": 1})
        return sorted(extracted_dirs())


def test_pool_workers_remove_their_extractions(fmu, tmp_path):
    """A worker (fork) inherits the parent's extraction and extracts a new FMU itself;
    when the pool closes, the worker's directory is gone and the parent's remains."""
    parent_path = fmu(VOLTAGE)
    worker_path = tmp_path / "worker.fmu"
    with open(fmu(GATE), "rb") as src:    # new content: not in the parent's cache
        worker_path.write_bytes(src.read() + b"\0")
    with Plant(parent_path):
        parent_dirs = extracted_dirs()
    before = extracted_dirs()
    with multiprocessing.get_context("fork").Pool(1) as pool:
        seen = pool.apply(_extract_in_worker, (str(worker_path),))
        pool.close()
        pool.join()
    made_by_worker = set(seen) - before
    assert len(made_by_worker) == 1
    assert not any(os.path.exists(d) for d in made_by_worker)
    assert all(os.path.exists(d) for d in parent_dirs)


def test_free_is_idempotent_and_plant_is_a_context_manager(fmu):
    plant = Plant.open(fmu(VOLTAGE), {"u": 1.0})
    plant.step_to(0.01)
    plant.free()
    plant.free()
    with Plant.open(fmu(VOLTAGE)) as again:
        assert again.time == 0.0


ROUTING = """
import gc, sys
import fmpy
from servolab import FMUError, Plant
a, b = Plant(sys.argv[1]), Plant(sys.argv[1])
try:
    a.initialize({"L": 0.0})
except FMUError:
    pass
b.initialize({"u": 1.0})
assert any("inductance L" in m for m in a.log), list(a.log)
assert not any("inductance L" in m for m in b.log), list(b.log)
a.free(); b.free(); del a, b; gc.collect()
# fmpy's printf proxy is process-wide: an FMU logging through other callbacks after the
# plants are gone must not reach a freed callback (it crashed the process before)
fmpy.simulate_fmu(sys.argv[1], fmi_type="CoSimulation", stop_time=0.01, debug_logging=True,
                  logger=lambda *args: None)
print("routed")
"""


def test_each_instance_gets_its_own_messages_and_freed_plants_leave_no_dangling_logger(fmu):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", ROUTING, str(fmu(VOLTAGE))], capture_output=True,
                         text=True)
    assert out.returncode == 0 and out.stdout.strip() == "routed", (out.returncode, out.stderr[-2000:])


SERIALIZED = """
import sys
import numpy as np
from servolab import Plant
with Plant.open(sys.argv[1], {"m": 0.4}) as other:
    state = other.deserialize_fmu_state(open(sys.argv[2], "rb").read())
    other.set_fmu_state(state)
    other.free_fmu_state(state)
    np.save(sys.argv[3], other.sample([3e-3, 4e-3], ["i", "w_m"]))
"""


def test_a_serialized_state_continues_in_another_instance_and_process(fmu, tmp_path):
    """canSerializeFMUstate: the bytes of a PWMDrive state at 2 ms, restored in a fresh instance
    started with other parameters and in another process, continue exactly like the original."""
    import subprocess
    import sys

    path = fmu("ServoLab.Plants.PWMDrive")
    with Plant.open(path, {"m": 0.6}) as plant:
        plant.step_to(2e-3)
        state = plant.get_fmu_state()
        data = plant.serialize_fmu_state(state)
        plant.free_fmu_state(state)
        expected = plant.sample([3e-3, 4e-3], ["i", "w_m"])
    with Plant.open(path, {"m": -0.2}) as fresh:
        restored = fresh.deserialize_fmu_state(data)
        fresh.set_fmu_state(restored)
        fresh.free_fmu_state(restored)
        assert fresh.time == 2e-3
        np.testing.assert_array_equal(fresh.sample([3e-3, 4e-3], ["i", "w_m"]), expected)
    (tmp_path / "state.bin").write_bytes(data)
    out = subprocess.run([sys.executable, "-c", SERIALIZED, str(path), str(tmp_path / "state.bin"),
                          str(tmp_path / "y.npy")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    np.testing.assert_array_equal(np.load(tmp_path / "y.npy"), expected)
    with Plant.open(fmu(VOLTAGE)) as wrong:          # another model's state is refused
        with pytest.raises(FMUError, match="fmi2DeSerializeFMUstate"):
            wrong.deserialize_fmu_state(data)
