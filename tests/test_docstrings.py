"""The docstring gate of the public API (issue 24 item 5): every public module-level function and
class of filters/, models/, sensors/ and physics/ says what it is; every public module-level
function, and every method of a Protocol (the aiding sensors' interface, documented once there),
has numpydoc Parameters (naming each argument) and Returns sections; and the package docstring
holds the frames-and-naming table once."""

import ast

import pytest

import navbench
from helpers import ROOT

PACKAGES = ("filters", "models", "sensors", "physics")
MODULES = sorted(p for pkg in PACKAGES for p in (ROOT / "navbench" / pkg).glob("*.py"))
IDS = [str(p.relative_to(ROOT)) for p in MODULES]


def undocumented(source: str) -> list[str]:
    """The public module-level functions and classes of `source` without a docstring."""
    return [
        n.name
        for n in ast.parse(source).body
        if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and not n.name.startswith("_") and not ast.get_docstring(n)
    ]


def sections(doc: str) -> dict[str, list[str]]:
    """The numpydoc sections of a docstring (a title line over a line of dashes) and the names of
    their entries (the unindented lines: `a, b : shape` names a and b)."""
    out, current, lines = {}, None, doc.splitlines()
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and line.strip() and set(lines[i + 1].strip()) == {"-"}:
            current = out.setdefault(line.strip(), [])
        elif current is not None and line.strip() and not line[0].isspace() and not set(line.strip()) <= {"-"}:
            current += [name.strip().lstrip("*") for name in line.split(" : ")[0].split(",")]
    return out


def _arguments(fn) -> list[str]:
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs] + [x.arg for x in (a.vararg, a.kwarg) if x]
    return [n for n in names if n not in ("self", "cls")]


def _gated(tree):
    """The public module-level functions and the methods of the Protocol classes."""
    for n in tree.body:
        if isinstance(n, ast.FunctionDef) and not n.name.startswith("_"):
            yield n.name, n
        elif isinstance(n, ast.ClassDef) and any(getattr(b, "id", None) == "Protocol" for b in n.bases):
            yield from ((f"{n.name}.{m.name}", m) for m in n.body if isinstance(m, ast.FunctionDef))


def incomplete(source: str) -> list[str]:
    """What the gated functions of `source` lack: a Parameters section naming every argument
    (when it takes any), a Returns section (unless annotated `-> None`)."""
    missing = []
    for name, fn in _gated(ast.parse(source)):
        found = sections(ast.get_docstring(fn) or "")
        args = _arguments(fn)
        if args and "Parameters" not in found:
            missing.append(f"{name}: Parameters")
        elif absent := [a for a in args if a not in found.get("Parameters", [])]:
            missing.append(f"{name}: Parameters of {', '.join(absent)}")
        returns_none = isinstance(fn.returns, ast.Constant) and fn.returns.value is None
        if not returns_none and "Returns" not in found:
            missing.append(f"{name}: Returns")
    return missing


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_every_public_function_and_class_has_a_docstring(path):
    assert not undocumented(path.read_text()), f"{path.relative_to(ROOT)}: {undocumented(path.read_text())}"


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_every_public_function_has_parameters_and_returns(path):
    assert not incomplete(path.read_text()), f"{path.relative_to(ROOT)}: {incomplete(path.read_text())}"


def test_the_gate_finds_a_missing_docstring():
    assert undocumented('def f():\n    """Said."""\n\ndef g():\n    return 1\n\nclass C:\n    x: int\n') == ["g", "C"]
    assert undocumented("def _private():\n    return 1\n") == []


DOCUMENTED = '''
def f(x, P, *args):
    """Said.

    Parameters
    ----------
    x : (n,)
        A vector.
    P : (n, n)
    *args
        More.

    Returns
    -------
    (n,)
        x again.
    """
'''


def test_the_gate_finds_a_missing_section():
    assert incomplete(DOCUMENTED) == []
    assert incomplete(DOCUMENTED.replace("Returns\n    -------", "Yields\n    ------")) == ["f: Returns"]
    assert incomplete(DOCUMENTED.replace("Parameters\n    ----------", "Arguments\n    ---------")) == ["f: Parameters"]
    assert incomplete(DOCUMENTED.replace("    P : (n, n)\n", "")) == ["f: Parameters of P"]
    assert incomplete('def g() -> None:\n    """Said."""\n') == []
    assert incomplete('def g():\n    """Said."""\n\ndef _h(x):\n    return x\n') == ["g: Returns"]
    protocol = "class A(Protocol):\n    def m(self, a): ...\n"
    assert incomplete(protocol) == ["A.m: Parameters", "A.m: Returns"]


def test_the_package_docstring_names_the_frames_once():
    doc = navbench.__doc__
    for name in ("c_bn = C_b^n", "c_nn = C_n'^n", "c_ne = C_n^e", "*_c, *_t", "nom ", "Right-Forward-Up"):
        assert name in doc, name
