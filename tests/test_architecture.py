"""Module structure: the filterpy oracle stays a test dependency, and no import cycles.

The import graph is read from the source with `ast` (nothing is imported): an edge M -> T for
every navbench module T that module M imports, absolute or relative, plus the packages above T
whose __init__ the import runs (not M's own packages: they are initialised before M runs).
Imports inside functions are lazy edges, kept apart; a cycle through top-level imports only
must not exist at all.
"""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "navbench"


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_package(module: str) -> bool:
    return MODULES[module].name == "__init__.py"


def _known(name: str) -> str | None:
    """The navbench module `name` names, or the innermost module above it (a name in it)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _ancestors(module: str):
    parts = module.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _targets(node, package: str):
    """The navbench modules an import statement of a module in `package` names (None: not navbench)."""
    if isinstance(node, ast.Import):
        return [_known(a.name) for a in node.names]
    if node.level:
        base_parts = package.split(".")
        base = ".".join(base_parts[: len(base_parts) - (node.level - 1)])
        base = f"{base}.{node.module}" if node.module else base
    else:
        base = node.module
    return [_known(f"{base}.{a.name}") if f"{base}.{a.name}" in MODULES else _known(base) for a in node.names]


def _bodies(node):
    """The statement lists inside a compound statement (body, orelse, finalbody, handlers, cases)."""
    for field in ("body", "orelse", "finalbody", "handlers", "cases"):
        inner = getattr(node, field, None)
        if isinstance(inner, list) and inner and isinstance(inner[0], ast.AST):
            yield inner


def _walk(body, lazy: bool, package: str):
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for t in _targets(node, package):
                if t is not None:
                    yield t, node.lineno, lazy
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield from _walk(node.body, True, package)
        elif isinstance(node, ast.If) and _is_type_checking(node.test):
            yield from _walk(node.orelse, lazy, package)  # the body runs for type checkers only
        else:
            for inner in _bodies(node):
                yield from _walk(inner, lazy, package)


def _imports(module: str):
    """(target module names, line, lazy) for every import statement of `module`."""
    tree = ast.parse(MODULES[module].read_text(), str(MODULES[module]))
    package = module if _is_package(module) else module.rpartition(".")[0]
    yield from _walk(tree.body, False, package)


def import_graph():
    """{(M, T): where} for top-level and for lazy (in-function) imports, where = 'file:line'."""
    top, lazy = {}, {}
    for m in MODULES:
        own = _ancestors(m) | {m}
        for t, line, is_lazy in _imports(m):
            where = f"{MODULES[m].relative_to(ROOT)}:{line}"
            for target in ({t} | _ancestors(t)) - own:
                (lazy if is_lazy else top).setdefault((m, target), where)
    return top, lazy


def _pop_component(stack: list, on: set, root) -> set:
    """The modules on the stack down to the component's root, popped."""
    comp = set()
    while True:
        w = stack.pop()
        on.discard(w)
        comp.add(w)
        if w == root:
            return comp


def _strong_components(succ: dict) -> list[set]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in succ.get(v, []):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = _pop_component(stack, on, v)
            if len(comp) > 1:
                comps.append(comp)

    for v in sorted(succ):
        if v not in index:
            visit(v)
    return comps


def _cycle_through(comp: set, succ: dict) -> list:
    """One cycle through a component: walk inside it until a module repeats."""
    start = min(comp)
    path, seen = [start], {start}
    while True:
        nxt = min(w for w in succ[path[-1]] if w in comp)
        if nxt in seen:
            path = path[path.index(nxt) :] + [nxt]
            return list(zip(path, path[1:]))
        path.append(nxt)
        seen.add(nxt)


def cycles(edges):
    """The strongly connected components of more than one module (Tarjan), each as one cycle
    through it: a list of (module, next module) edges."""
    succ = {}
    for a, b in edges:
        succ.setdefault(a, []).append(b)
    return [_cycle_through(comp, succ) for comp in _strong_components(succ)]


def test_importing_the_integration_does_not_import_filterpy():
    for module in ("navbench.fusion.runner", "navbench.filters"):
        code = f"import sys, {module}; assert 'filterpy' not in sys.modules, '{module} imported filterpy'"
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
        assert proc.returncode == 0, proc.stderr


def test_the_import_graph_is_read_from_the_source():
    top, lazy = import_graph()
    assert ("navbench.models.measurements", "navbench.physics.gnss") in top  # from navbench import gnss
    assert ("navbench.filters.factory", "navbench.filters.ckf") in top  # from . import ckf
    assert ("navbench.filters.sequence", "navbench.filters.state") in top  # from .state import Track
    assert ("navbench.fusion.runner", "navbench.filters.reference") in lazy  # the oracle, when asked for
    assert ("navbench.fusion.runner", "navbench.filters.reference") not in top
    for m, t in top:  # importing a module runs the packages above it, other than the importer's own
        for p in _ancestors(t) - _ancestors(m) - {m}:
            assert (m, p) in top, (m, t, p)


def test_the_filters_model_and_gnss_geometry_do_not_import_the_simulator():
    top, lazy = import_graph()
    for m in ("navbench.physics.gnss", "navbench.models.measurements"):
        assert not [(a, b) for a, b in {**top, **lazy} if a == m and b.startswith("navbench.sensors")], m


def test_no_import_cycle_among_top_level_imports():
    top, _ = import_graph()
    found = cycles(top)
    assert not found, "import cycles (top-level imports):\n" + "\n".join(
        " -> ".join([c[0][0]] + [b for _, b in c]) + "  [" + ", ".join(top[e] for e in c) + "]" for c in found
    )


@pytest.mark.parametrize(
    "edges, expect",
    [
        ({("a", "b"), ("b", "c")}, 0),
        ({("a", "b"), ("b", "a"), ("b", "c")}, 1),
        ({("a", "b"), ("b", "c"), ("c", "a"), ("d", "e"), ("e", "d")}, 2),
    ],
)
def test_cycle_finder(edges, expect):
    found = cycles(edges)
    assert len(found) == expect
    for c in found:  # each a closed walk along given edges
        assert c[0][0] == c[-1][1] and all(e in edges for e in c)


LAYERS = (  # lowest first: a package imports only from packages of lower layers (docs/architecture.md)
    ("navbench.lazy_jax", "navbench.store"),
    ("navbench.physics",),
    ("navbench.config",),
    ("navbench.models", "navbench.filters"),
    ("navbench.sensors", "navbench.native"),
    ("navbench.fusion", "navbench.recordings", "navbench.logs"),
    ("navbench.scoring", "navbench.imports"),
    ("navbench.pipeline",),
    ("navbench.report",),
    ("navbench.cli",),
    ("navbench.__main__",),
)
LAYER = {package: i for i, packages in enumerate(LAYERS) for package in packages}


def package_of(module: str) -> str:
    """The layer package a navbench module belongs to (navbench.a.b -> navbench.a)."""
    return ".".join(module.split(".")[:2])


def layer_violations(edges):
    """The imports (module, target) that go from a package to one of its own layer or a higher one;
    the package `navbench` itself (its __init__ sets float64 and the version) is below every layer."""
    return sorted(
        (m, t)
        for m, t in edges
        if t != "navbench" and package_of(m) != package_of(t) and LAYER[package_of(m)] <= LAYER[package_of(t)]
    )


def test_every_module_is_in_a_layer():
    assert not {package_of(m) for m in MODULES if m != "navbench"} - set(LAYER)


def test_packages_import_only_from_lower_layers():
    top, lazy = import_graph()
    edges = {**top, **lazy}
    bad = layer_violations(edges)
    assert not bad, "imports against the layers:\n" + "\n".join(f"{m} -> {t}  [{edges[(m, t)]}]" for m, t in bad)


@pytest.mark.parametrize(
    "edge, bad",
    [
        (("navbench.physics.sins", "navbench.config.base"), True),  # up a layer
        (("navbench.fusion.loop", "navbench.recordings.replay"), True),  # across one layer
        (("navbench.fusion.loop", "navbench.fusion.latency"), False),  # inside a package
        (("navbench.report.tables", "navbench.physics.earth"), False),  # down
    ],
)
def test_the_layer_check_finds_an_import_against_the_layers(edge, bad):
    assert bool(layer_violations({edge})) is bad


def test_no_module_is_longer_than_350_lines():
    long = {
        str(p.relative_to(ROOT)): n
        for p in sorted(PACKAGE.rglob("*.py"))
        if (n := len(p.read_text().splitlines())) > 350
    }
    assert not long, long


FLOAT64 = "assert jnp.zeros(1).dtype == 'float64' and jnp.asarray(0.1).dtype == 'float64'"


@pytest.mark.parametrize(
    "code",
    [
        f"import navbench, sys; assert 'jax' not in sys.modules; import jax.numpy as jnp; {FLOAT64}",
        f"import jax.numpy as jnp; import navbench; {FLOAT64}",  # JAX imported first: its config is switched
        "import navbench, subprocess, sys; "
        f"sys.exit(subprocess.call([sys.executable, '-c', {'import jax.numpy as jnp; ' + FLOAT64!r}]))",
    ],
    ids=["navbench-then-jax", "jax-then-navbench", "child-process"],
)
def test_importing_navbench_turns_on_float64_without_importing_jax(code):
    """navbench/__init__.py sets JAX_ENABLE_X64, which JAX reads at import and a child process
    (a local dask worker, `python -m navbench`) inherits; a JAX imported before gets its config switched."""
    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
