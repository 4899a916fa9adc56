"""What each test starts, read from the test files with `ast` (nothing imported, nothing run): a
process (kind `subprocess`) or a dask cluster (kind `cluster`). conftest.py marks each test with
its kinds, so that `make test-unit` (-m "not subprocess and not cluster") runs the rest and no
test can be left unmarked (issue 24 item 9).

What a test does is what its body does, with every function and class it names (its module's,
helpers.py's, conftest.py's) and every fixture it asks for (its module's, else conftest.py's),
followed to the end. A process: a call of subprocess's or os's functions that start one, or
sys.executable named (a command line for one). A cluster: LocalCluster, Client,
dask_batch.connect, executors.run_batch on an executor other than 'serial', or a command line
with --workers, --scheduler, dask or distributed.cli. Not seen: what navbench starts itself (the
git of a run's provenance; a `navbench run` on its default executor, a local cluster, without
--workers: the suite gives every run that runs --executor serial or --workers) and values in
decorators (test_bad_input's refused `--scheduler tcp://127.0.0.1:1`, nobody listening).
"""

import ast
from pathlib import Path

KINDS = ("subprocess", "cluster")
SHARED = ("helpers", "conftest")  # the modules every test file reaches (names, fixtures)

PROCESS_CALLS = {
    "subprocess": {"run", "Popen", "call", "check_call", "check_output", "getoutput", "getstatusoutput"},
    "os": {
        "system",
        "popen",
        "fork",
        "forkpty",
        "posix_spawn",
        "posix_spawnp",
        "execv",
        "execve",
        "execvp",
        "execvpe",
        "execl",
        "execle",
        "execlp",
        "execlpe",
        "spawnv",
        "spawnve",
        "spawnvp",
        "spawnvpe",
        "spawnl",
        "spawnle",
        "spawnlp",
        "spawnlpe",
    },
}
CLUSTER_CALLS = {"LocalCluster", "Client"}  # distributed's, however imported
CLUSTER_WORDS = {"--workers", "--scheduler", "dask"}  # a driver on a local cluster or a scheduler; dask's command
CLUSTER_MODULES = "distributed.cli"  # python -m distributed.cli.dask_scheduler (or dask_worker)


def _dotted(node) -> str:
    """'a.b.c' for the expression a.b.c, '' for anything else."""
    if isinstance(node, ast.Name):
        return node.id
    head = _dotted(node.value) if isinstance(node, ast.Attribute) else ""
    return f"{head}.{node.attr}" if head else ""


def _executor(call: ast.Call):
    """The executor a run_batch call names (its second argument or executor=; 'local' when none),
    None when it is not a constant."""
    arg = next((k.value for k in call.keywords if k.arg == "executor"), call.args[1] if len(call.args) > 1 else None)
    return "local" if arg is None else arg.value if isinstance(arg, ast.Constant) else None


def _is_fixture(node) -> bool:
    return isinstance(node, ast.FunctionDef) and any(
        _dotted(d.func if isinstance(d, ast.Call) else d) in ("pytest.fixture", "fixture") for d in node.decorator_list
    )


class _Module:
    """One file: its top-level functions and classes, its fixtures, and what its imports name
    (`import subprocess as sp`: sp is subprocess; `from helpers import cli`: cli is helpers.cli)."""

    def __init__(self, name: str, source: str):
        tree = ast.parse(source)
        self.name = name
        self.defs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
        self.fixtures = {k for k, n in self.defs.items() if _is_fixture(n)}
        self.imported = {}
        for n in ast.walk(tree):
            if isinstance(n, ast.Import):
                self.imported.update({a.asname: a.name for a in n.names if a.asname})
            elif isinstance(n, ast.ImportFrom) and n.module and not n.level:
                self.imported.update({a.asname or a.name: f"{n.module}.{a.name}" for a in n.names})

    def full(self, node) -> str:
        """The dotted name node stands for, its first part read through the imports."""
        head, dot, rest = _dotted(node).partition(".")
        return f"{self.imported.get(head, head)}{dot}{rest}" if head else ""

    def starts(self, nodes) -> tuple[set[str], list[tuple[str, str]]]:
        """The kinds the code of nodes starts itself, and the (module, name) of each name in it
        that may be a function or class of this module or a shared one."""
        kinds, names = set(), []
        for n in (m for node in nodes for m in ast.walk(node)):
            called = self.full(n.func) if isinstance(n, ast.Call) else ""
            where, _, function = called.rpartition(".")
            if function in PROCESS_CALLS.get(where, ()) or self.full(n) == "sys.executable":
                kinds.add("subprocess")
            if (
                function in CLUSTER_CALLS
                or called.endswith("dask_batch.connect")
                or (function == "run_batch" and _executor(n) != "serial")
            ):
                kinds.add("cluster")
            if (
                isinstance(n, ast.Constant)
                and isinstance(n.value, str)
                and (n.value in CLUSTER_WORDS or n.value.startswith(CLUSTER_MODULES))
            ):
                kinds.add("cluster")
            if isinstance(n, (ast.Name, ast.Attribute)):
                where, _, name = self.full(n).rpartition(".")
                names += [(where or self.name, name)] if where in ("", *SHARED) else []
        return kinds, names


class Suite:
    """Test files as source texts (module name -> text, the shared modules among them)."""

    def __init__(self, sources: dict[str, str]):
        self.sources = sources
        self._modules: dict[str, _Module | None] = {}
        self._own: dict[tuple[str, str], tuple[set[str], list]] = {}

    def module(self, name: str) -> _Module | None:
        """The module of that name, parsed when first asked for (a run of one file parses three)."""
        if name not in self._modules:
            self._modules[name] = _Module(name, self.sources[name]) if name in self.sources else None
        return self._modules[name]

    def _fixtures(self, module: _Module, node) -> list[tuple[str, str]]:
        """The (module, name) of each fixture a test or a fixture asks for: its module's, else conftest's."""
        if not (isinstance(node, ast.FunctionDef) and (node.name.startswith("test_") or _is_fixture(node))):
            return []
        homes = [m for m in (module, self.module("conftest")) if m]
        return [
            next((m.name, a.arg) for m in homes if a.arg in m.fixtures)
            for a in node.args.args
            if any(a.arg in m.fixtures for m in homes)
        ]

    def _starts_itself(self, key: tuple[str, str]) -> tuple[set[str], list[tuple[str, str]]]:
        """What the function or class key = (module, name) starts itself, and what it names or asks for."""
        if key not in self._own:
            module = self.module(key[0])
            node = module.defs.get(key[1]) if module else None
            if node is None:
                self._own[key] = set(), []
            else:
                kinds, names = module.starts(node.body if isinstance(node, ast.FunctionDef) else [node])
                self._own[key] = kinds, names + self._fixtures(module, node)
        return self._own[key]

    def kinds(self, module: str, name: str) -> set[str]:
        """What the function or class `name` of a module starts, with all the code it reaches."""
        found, seen, todo = set(), set(), [(module, name)]
        while todo:
            key = todo.pop()
            if key not in seen:
                seen.add(key)
                kinds, names = self._starts_itself(key)
                found |= kinds
                todo += names
        return found


def suite(folder: Path) -> Suite:
    """The test files of folder (test_*.py) with the shared modules."""
    paths = sorted(folder.glob("test_*.py")) + [folder / f"{m}.py" for m in SHARED]
    return Suite({p.stem: p.read_text() for p in paths if p.exists()})
