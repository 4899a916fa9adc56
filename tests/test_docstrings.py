"""The docstring gate of the public API (issue 24 item 5, in part): every public module-level
function and class of filters/, models/, sensors/ and physics/ says what it is, and the package
docstring holds the frames-and-naming table once."""

import ast

import pytest

import navbench
from helpers import ROOT

PACKAGES = ("filters", "models", "sensors", "physics")
MODULES = sorted(p for pkg in PACKAGES for p in (ROOT / "navbench" / pkg).glob("*.py"))


def undocumented(source: str) -> list[str]:
    """The public module-level functions and classes of `source` without a docstring."""
    return [
        n.name
        for n in ast.parse(source).body
        if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and not n.name.startswith("_") and not ast.get_docstring(n)
    ]


@pytest.mark.parametrize("path", MODULES, ids=[str(p.relative_to(ROOT)) for p in MODULES])
def test_every_public_function_and_class_has_a_docstring(path):
    assert not undocumented(path.read_text()), f"{path.relative_to(ROOT)}: {undocumented(path.read_text())}"


def test_the_gate_finds_a_missing_docstring():
    assert undocumented('def f():\n    """Said."""\n\ndef g():\n    return 1\n\nclass C:\n    x: int\n') == ["g", "C"]
    assert undocumented("def _private():\n    return 1\n") == []


def test_the_package_docstring_names_the_frames_once():
    doc = navbench.__doc__
    for name in ("c_bn = C_b^n", "c_nn = C_n'^n", "c_ne = C_n^e", "*_c, *_t", "nom ", "Right-Forward-Up"):
        assert name in doc, name
