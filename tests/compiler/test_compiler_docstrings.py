"""Numpydoc docstrings on the public functions of the compiler and type hints on its data classes.

As python-control checks its docstrings: every name in a compiler module's
``__all__`` has a docstring; every public function documents each of its
parameters in a ``Parameters`` section and what it gives back in a
``Returns`` section (functions annotated ``-> None`` need none); every field
of the compiler's data classes has a type annotation.
"""

import dataclasses
import importlib
import inspect
import re

import pytest

MODULES = ["alias", "causalize", "codegen", "flatmodel", "frontend", "index_reduction", "manifest",
           "model_description", "packaging", "pipeline", "structure"]
DATA_CLASS_MODULES = ["flatmodel", "causalize", "pipeline"]


def _public(kind):
    out = []
    for name in MODULES:
        module = importlib.import_module(f"servolab.compiler.{name}")
        for attr in module.__all__:
            obj = getattr(module, attr)
            if kind == "function" and inspect.isfunction(obj):
                out.append(pytest.param(obj, id=f"{name}.{attr}"))
            if kind == "class" and inspect.isclass(obj):
                out.append(pytest.param(obj, id=f"{name}.{attr}"))
    return out


def _section(doc, title):
    """The body of a numpydoc section (lines up to the next section header), or None."""
    m = re.search(rf"^{title}\n-{{{len(title)}}}\n(.*?)(?=^\w[\w ]*\n-+\n|\Z)", doc, re.S | re.M)
    return m.group(1) if m else None


@pytest.mark.parametrize("function", _public("function"))
def test_public_function_has_numpydoc_sections(function):
    doc = inspect.getdoc(function)
    assert doc, "no docstring"
    assert doc.splitlines()[0].strip(), "the first line must be a summary"
    signature = inspect.signature(function)
    params = [p for p in signature.parameters.values() if p.name not in ("self", "cls")]
    if params:
        section = _section(doc, "Parameters")
        assert section is not None, "no Parameters section"
        documented = set()
        for line in section.splitlines():
            m = re.match(r"^(\*{0,2}\w+(?:\s*,\s*\*{0,2}\w+)*)\s*(?::|$)", line)
            if m and not line.startswith(" "):
                documented |= {n.strip().lstrip("*") for n in m.group(1).split(",")}
        missing = [p.name for p in params if p.name not in documented]
        assert not missing, f"parameters not documented: {missing}"
        extra = documented - {p.name for p in params}
        assert not extra, f"documented parameters that do not exist: {sorted(extra)}"
    if signature.return_annotation not in (None, "None"):
        assert _section(doc, "Returns") is not None or _section(doc, "Yields") is not None, "no Returns section"


@pytest.mark.parametrize("cls", _public("class"))
def test_public_class_has_docstring(cls):
    assert inspect.getdoc(cls) and cls.__doc__ is not None


@pytest.mark.parametrize("module", DATA_CLASS_MODULES)
def test_data_class_fields_have_type_hints(module):
    mod = importlib.import_module(f"servolab.compiler.{module}")
    classes = [getattr(mod, n) for n in mod.__all__ if dataclasses.is_dataclass(getattr(mod, n))]
    assert classes
    for cls in classes:
        hints = inspect.get_annotations(cls, eval_str=True)
        for f in dataclasses.fields(cls):
            assert f.name in hints, f"{cls.__name__}.{f.name}"
            hint = hints[f.name]
            # a bare `object`, `list` or `dict` says nothing: name what they hold
            assert hint not in (object, list, dict), f"{cls.__name__}.{f.name}: {hint}"
