"""servolab regress on the project's own cases: perturbed plants fail, a changed reference
fails the command with a report, JUnit XML, --update rules, clear errors for bad input."""

import dataclasses
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from servolab import ConfigurationError
from servolab.regression import load_cases, read_reference, run_cases, write_reference, write_report

ROOT = Path(__file__).resolve().parents[2]
CASES = ROOT / "regression" / "cases.toml"
VD = "ServoLab.Plants.VoltageDrive"
VD_CASES = ["VoltageDrive_step", "VoltageDrive_PD_delay_half", "VoltageDrive_PID_delay_half"]


@pytest.fixture(scope="module")
def vd_cases(fmu):
    cases = load_cases(CASES, VD_CASES)
    for case in cases:
        case.fmu = fmu(VD)
    return cases


def test_voltage_drive_cases_pass(vd_cases):
    results = run_cases(vd_cases)
    assert [r.error for r in results] == [""] * 3
    assert all(r.ok for r in results), [c.describe() for r in results for c in r.comparisons]


def test_resistance_times_1_01_fails_the_cases_and_the_report_names_them(vd_cases, tmp_path):
    perturbed = [dataclasses.replace(c, start_values={**c.start_values, "R": 1.9 * 1.01})
                 for c in vd_cases]
    results = run_cases(perturbed)
    assert [r.case.name for r in results if not r.ok] == VD_CASES
    page = write_report(results, tmp_path).read_text()
    for name in VD_CASES:
        assert name in page
    assert page.count('class="fail"') >= 3 and list(tmp_path.glob("*.png"))


def test_delay_ts_instead_of_half_fails(vd_cases):
    case = next(c for c in vd_cases if c.name == "VoltageDrive_PD_delay_half")
    (result,) = run_cases([dataclasses.replace(case, delay=1e-3)])
    bad = {c.signal for c in result.comparisons if not c.ok}
    assert bad == {"phi_l", "u"}


def project_copy(tmp_path, fmu_path, names):
    """regression/ copied to tmp_path, the VoltageDrive cases pointing at `fmu_path`."""
    shutil.copytree(ROOT / "regression" / "reference", tmp_path / "reference")
    text = CASES.read_text().replace(f'model = "{VD}"', f'fmu = "{fmu_path}"')
    (tmp_path / "cases.toml").write_text(text)
    return [sys.executable, "-m", "servolab", "regress", str(tmp_path / "cases.toml"), "--only", *names]


def run(cmd, *extra):
    return subprocess.run([*cmd, *extra], capture_output=True, text=True, cwd=ROOT)


def test_scaled_reference_signal_fails_regress_with_report_and_junit(fmu, tmp_path):
    cmd = project_copy(tmp_path, fmu(VD), VD_CASES)
    out = run(cmd, "--junit", str(tmp_path / "ok.xml"))
    assert out.returncode == 0, out.stdout + out.stderr
    path = tmp_path / "reference" / "VoltageDrive_PD_delay_half.csv"
    ref = read_reference(path)
    ref.signals["phi_l"] *= 1.01
    write_reference(path, ref.time, ref.signals, ref.provenance)
    out = run(cmd, "--report", str(tmp_path / "report"), "--junit", str(tmp_path / "junit.xml"))
    assert out.returncode == 1
    assert "Traceback" not in out.stderr
    assert re.search(r"VoltageDrive_PD_delay_half\s+phi_l\s+\S+\s+\S+\s+FAIL", out.stdout), out.stdout
    assert "VoltageDrive_PD_delay_half: phi_l: outside the tube" in out.stdout
    assert not re.search(r"VoltageDrive_step\s+\w+\s+\S+\s+\S+\s+FAIL", out.stdout)
    assert (tmp_path / "report" / "VoltageDrive_PD_delay_half__phi_l.png").stat().st_size > 10_000
    page = (tmp_path / "report" / "index.html").read_text()
    assert 'src="VoltageDrive_PD_delay_half__phi_l.png"' in page and "VoltageDrive_step" in page
    root = ET.parse(tmp_path / "junit.xml").getroot()
    cases = root.findall(".//testcase")
    assert len(cases) == 3 + 2 + 2 == int(root.get("tests"))
    failed = [(c.get("classname"), c.get("name")) for c in cases if c.find("failure") is not None]
    assert failed == [("VoltageDrive_PD_delay_half", "phi_l")] and root.get("failures") == "1"
    assert ET.parse(tmp_path / "ok.xml").getroot().get("failures") == "0"


def test_update_rewrites_only_when_asked_keeps_provenance_refuses_independent(fmu, tmp_path):
    cmd = project_copy(tmp_path, fmu(VD), ["VoltageDrive_step"])
    path = tmp_path / "reference" / "VoltageDrive_step.csv"
    original = path.read_text()
    ref = read_reference(path)
    assert ref.independent
    ref.signals["i"] *= 1.01
    write_reference(path, ref.time, ref.signals, ref.provenance)
    changed = path.read_text()
    assert run(cmd).returncode == 1 and path.read_text() == changed       # no --update: untouched
    out = run(cmd, "--update")
    assert out.returncode == 1 and "use --force" in out.stdout and path.read_text() == changed
    assert run(cmd, "--force").returncode != 0                            # --force needs --update
    out = run(cmd, "--update", "--force")
    assert out.returncode == 0, out.stdout + out.stderr
    assert re.search(r"i: max difference \S+ \(0\.0099", out.stdout), out.stdout
    new = read_reference(path)
    assert new.kind == "regression" and new.provenance["case"] == "VoltageDrive_step"
    assert new.provenance["replaces"].startswith("independent reference: closed form")
    assert new.provenance["fmu_sha256"] and "servolab" in new.provenance["source"]
    assert original != path.read_text()
    # a regression reference is rewritten by --update alone; unchanged when nothing changed
    out = run(cmd, "--update")
    assert out.returncode == 0 and "VoltageDrive_step.csv unchanged" in out.stdout


def write_cases(tmp_path, text):
    path = tmp_path / "cases.toml"
    path.write_text(text)
    return path


GOOD = '''
[[case]]
name = "a"
fmu = "x.fmu"
stop_time = 1.0
output_interval = 0.1
signals = ["y"]
'''


@pytest.mark.parametrize("edit,message", [
    (lambda s: s.replace('name = "a"', 'name = "a"\ncolour = 3'),
     r":3 \(case 'a'\): unknown key\(s\) \['colour'\]"),
    (lambda s: s.replace('signals = ["y"]', ""), r":3 \(case 'a'\): signals is required"),
    (lambda s: s.replace("stop_time = 1.0", "stop_time = -1"), r"case 'a'\): stop_time must be > 0"),
    (lambda s: s + s, r":10: case 'a' is already defined at line 3"),
    (lambda s: s.replace("stop_time = 1.0", "stop_time = = 1"), r"TOML syntax error.*line 5"),
    (lambda s: s.replace('signals = ["y"]', 'signals = { y = { rell = 1 } }'),
     r"signal 'y': unknown key\(s\) \['rell'\]"),
    (lambda s: s + '[case.controller]\nkp = 1\n', r"controller.type is required"),
])
def test_bad_cases_file_names_file_line_case(tmp_path, edit, message):
    path = write_cases(tmp_path, edit(GOOD))
    with pytest.raises(ConfigurationError, match=message) as info:
        load_cases(path)
    assert str(path) in str(info.value)


def test_cli_errors_are_one_line(fmu, tmp_path):
    path = write_cases(tmp_path, GOOD.replace("x.fmu", str(fmu(VD))).replace('"y"', '"nosuch"'))
    out = run([sys.executable, "-m", "servolab", "regress", str(path), "--junit", str(tmp_path / "j.xml")])
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert f"{path}:3 (case 'a'): signal 'nosuch' is not a variable of" in out.stdout
    assert ET.parse(tmp_path / "j.xml").getroot().find(".//error") is not None
    out = run([sys.executable, "-m", "servolab", "regress", str(path), "--only", "b"])
    assert out.returncode == 1 and out.stderr.startswith("servolab: error: ")
    assert "no case named 'b'" in out.stderr
    assert "Traceback" not in out.stderr


def test_missing_reference_and_controller_arguments(fmu, tmp_path):
    text = GOOD.replace("x.fmu", str(fmu(VD))).replace('"y"', '"phi_l"')
    (result,) = run_cases(load_cases(write_cases(tmp_path, text)))
    assert "does not exist (record it with servolab regress --update)" in result.error
    text += '[case.controller]\ntype = "PD"\nkp = 1.0\nkd = 0.1\nsample_period = 0.01\nkx = 2\n'
    (result,) = run_cases(load_cases(write_cases(tmp_path, text)))
    assert "case 'a'): controller PD:" in result.error and "kx" in result.error
    assert np.all(np.isfinite([0.0]))
