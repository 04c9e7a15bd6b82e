"""Properties of the code base itself: one plant layer, light import, no sys.path
tricks, short functions, numpydoc docstrings on the public API, one version."""

import ast
import dataclasses
import importlib
import inspect
import pkgutil
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import servolab

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "servolab"
PLANT_LAYER = PACKAGE / "sim" / "plant.py"
MAX_FUNCTION_LINES = 100


def python_files(*folders):
    return sorted(p for folder in folders for p in (ROOT / folder).rglob("*.py"))


def test_only_the_plant_layer_opens_fmus():
    """fmpy's FMU classes, extract and simulate_fmu appear in python/ and experiments/
    only in the plant layer."""
    pattern = re.compile(r"\b(FMU2Slave|FMU2Model|FMU1Slave|FMU1Model|FMU3Slave|FMU3Model|"
                         r"fmpy\.extract|from fmpy import[^\n]*\b(extract|simulate_fmu)\b|"
                         r"simulate_fmu|instantiate_fmu)\b")
    offenders = [f"{p.relative_to(ROOT)}:{n}" for p in python_files("python", "experiments")
                 if p != PLANT_LAYER
                 for n, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert offenders == []
    assert pattern.search(PLANT_LAYER.read_text())      # the check sees what it looks for


def test_no_sys_path_manipulation():
    offenders = [f"{p.relative_to(ROOT)}:{n}"
                 for p in python_files("python", "experiments", "tests", "benchmarks")
                 for n, line in enumerate(p.read_text().splitlines(), 1)
                 if re.search(r"sys\.path\.(insert|append|extend)|PYTHONPATH", line)
                 and p != Path(__file__)]
    assert offenders == []


LIGHT = """
import sys
import servolab
servolab.cosimulate, servolab.Plant
heavy = [m for m in ("sympy", "rumoca", "servolab.compiler", "scipy", "control") if m in sys.modules]
assert not heavy, heavy
if len(sys.argv) > 1:
    from servolab.control import PD
    result = servolab.cosimulate(sys.argv[1], PD(20.0, 0.4, 1e-3, setpoint=0.1), stop_time=0.05)
    assert len(result.samples) == 51
    heavy = [m for m in ("sympy", "rumoca", "servolab.compiler") if m in sys.modules]
    assert not heavy, heavy
print("light")
"""


def test_import_servolab_and_a_cosimulation_stay_light(fmu):
    """``import servolab`` loads neither sympy, rumoca, the compiler, scipy nor
    python-control; a whole cosimulate run loads neither sympy, rumoca nor the compiler."""
    for argv in ([], [str(fmu("ServoLab.Plants.VoltageDrive"))]):
        out = subprocess.run([sys.executable, "-c", LIGHT, *argv], capture_output=True,
                             text=True, cwd=ROOT)
        assert out.returncode == 0 and out.stdout.strip() == "light", out.stderr


def test_build_functions_are_still_reachable():
    assert servolab.build_fmu is importlib.import_module("servolab.compiler.packaging").build_fmu
    assert servolab.build_all is importlib.import_module("servolab.compiler.manifest").build_all
    assert servolab.analysis.linearize.__module__ == "servolab.analysis.linearization"
    with pytest.raises(AttributeError, match="nosuch"):
        servolab.nosuch  # noqa: B018


def _functions(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def test_functions_are_short_or_say_why():
    """No function in python/servolab is longer than ~100 lines (code, not counting its
    docstring) unless its docstring states why ("Long because ...")."""
    long = []
    for path in python_files("python"):
        for node in _functions(ast.parse(path.read_text())):
            doc = ast.get_docstring(node) or ""
            first = node.body[1 if doc and len(node.body) > 1 else 0].lineno if doc else node.lineno
            lines = node.end_lineno - first + 1
            if lines > MAX_FUNCTION_LINES and "Long because" not in doc:
                long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines} lines)")
    assert long == []


def _public_modules():
    for info in pkgutil.walk_packages(servolab.__path__, "servolab."):
        if not info.name.rsplit(".", 1)[-1].startswith("_"):
            yield importlib.import_module(info.name)


def _public_callables():
    seen = set()
    for module in _public_modules():
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if inspect.isfunction(obj) and obj not in seen:
                seen.add(obj)
                yield f"{module.__name__}.{name}", obj
            elif inspect.isclass(obj) and obj not in seen and not issubclass(obj, BaseException):
                seen.add(obj)
                for attr, member in vars(obj).items():
                    if inspect.isfunction(member) and (not attr.startswith("_") or attr == "__init__"):
                        yield f"{module.__name__}.{name}.{attr}", member


def _documented_parameters(doc, sections=("Parameters", "Other Parameters")):
    from numpydoc.docscrape import NumpyDocString

    parsed = NumpyDocString(doc)
    return {name.strip().lstrip("*") for section in sections for param in parsed[section]
            for name in param.name.split(",")}


@pytest.mark.parametrize("qualified,function", list(_public_callables()), ids=lambda x: x
                         if isinstance(x, str) else "")
def test_public_api_has_numpydoc_docstrings(qualified, function):
    """Every public function and method has a docstring; every parameter of its signature
    is in a numpydoc ``Parameters`` section (the check python-control runs on its API)."""
    sections = ("Parameters", "Other Parameters")
    if function.__name__ == "__init__":
        owner = vars(sys.modules[function.__module__])[function.__qualname__.split(".")[0]]
        doc = inspect.getdoc(owner) or ""
        if dataclasses.is_dataclass(owner):     # the fields are its parameters
            sections += ("Attributes",)
    else:
        doc = inspect.getdoc(function) or ""
    assert doc.strip(), f"{qualified} has no docstring"
    parameters = [p for p in inspect.signature(function).parameters.values()
                  if p.name not in ("self", "cls")]
    if not parameters:
        return
    documented = _documented_parameters(doc, sections)
    missing = [p.name for p in parameters if p.name not in documented]
    assert missing == [], f"{qualified}: parameters not documented: {missing}"


def test_one_version():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in pyproject["project"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "servolab.__version__"}
    from importlib.metadata import version

    assert version("servolab") == servolab.__version__
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert re.search(rf"^## {re.escape(servolab.__version__)}\b", changelog, re.M)


def _layout_section():
    readme = (ROOT / "README.md").read_text()
    return readme.split("## Layout\n", 1)[1].split("\n## ", 1)[0]


def test_readme_layout_matches_the_tree():
    """Every module of the package and every benchmark is named in README's Layout section,
    and every file name the section gives exists."""
    layout = _layout_section()
    named = set(re.findall(r"`([\w./]+\.(?:py|toml|md))`", layout))
    modules = {p.name for p in PACKAGE.rglob("*.py") if p.name not in ("__init__.py", "__main__.py")}
    benchmarks = {p.name for p in (ROOT / "benchmarks").glob("*.py")}
    assert sorted((modules | benchmarks) - {Path(n).name for n in named}) == []
    everything = {p.name for p in ROOT.rglob("*") if ".git" not in p.parts}
    assert sorted(n for n in named if Path(n).name not in everything) == []
