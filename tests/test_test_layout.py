"""The suite's layout (issue 24 item 9): every test carries the marks of what it starts, a process
(`subprocess`) or a dask cluster (`cluster`), set by conftest.py from what layout.py reads in
the source, so that `make test-unit` (-m "not subprocess and not cluster") runs the unit tests
only. Checked here on made-up files (each way the suite starts one, and what is not a start), on
the suite's own files, and on the tests this session collected."""

import ast

import pytest

from helpers import ROOT
from layout import KINDS, Suite, suite

TESTS = ROOT / "tests"

HELPERS = """
import subprocess, sys
def cli(*args):
    return subprocess.run([sys.executable, "-m", "navbench", *args])
def quiet():
    return 1
"""
CONFTEST = """
import subprocess as sp
import pytest
@pytest.fixture
def server():
    return Server()
class Server:
    def start(self):
        return sp.Popen(["x"])
@pytest.fixture
def cluster_env(server):
    return {}
"""


@pytest.mark.parametrize(
    "test, kinds",
    [
        ("from helpers import cli\ndef test_a():\n    cli('table')", {"subprocess"}),
        ("import helpers\ndef test_a():\n    helpers.cli('table')", {"subprocess"}),
        (
            "import sys\ndef test_a(monkeypatch):\n    monkeypatch.setattr(v, 'command', lambda: [sys.executable])",
            {"subprocess"},
        ),
        (
            "from subprocess import check_output as out\ndef _go():\n    out(['ls'])\ndef _via():\n    _go()\n"
            "def test_a():\n    _via()",
            {"subprocess"},
        ),
        (
            "def _b():\n    _a()\ndef _a():\n    _b()\n    import os\n    os.system('true')\ndef test_a():\n    _b()",
            {"subprocess"},
        ),
        ("def test_a(cluster_env):\n    pass", {"subprocess"}),
        ("import pytest\n@pytest.fixture\ndef server():\n    return 0\ndef test_a(server):\n    pass", set()),
        ("from navbench.pipeline import executors\ndef test_a():\n    executors.run_batch([], workers=1)", {"cluster"}),
        ("from navbench.pipeline import executors\ndef test_a(e):\n    executors.run_batch([], e)", {"cluster"}),
        ("from navbench.pipeline import executors\ndef test_a():\n    executors.run_batch([], 'serial')", set()),
        (
            "def test_a():\n    from navbench.pipeline import dask_batch\n    dask_batch.connect(None, 1, 10.0)",
            {"cluster"},
        ),
        ("from distributed import LocalCluster\ndef test_a():\n    LocalCluster(n_workers=1)", {"cluster"}),
        (
            "from helpers import cli\ndef test_a():\n    cli('run', 'x.yaml', '--workers', '2')",
            {"cluster", "subprocess"},
        ),
        (
            "import pytest, subprocess\n@pytest.mark.parametrize('x', [subprocess.run(['true'])])\n"
            "def test_a(x):\n    pass",
            set(),
        ),
        ("import subprocess\ndef test_a(monkeypatch):\n    monkeypatch.setattr(subprocess, 'Popen', None)", set()),
        ("from helpers import quiet\ndef test_a():\n    quiet()", set()),
    ],
    ids=[
        "helper",
        "helpers-dot",
        "sys-executable",
        "own-helpers-imported-as",
        "mutual-recursion",
        "fixture-chain",
        "own-fixture-first",
        "run-batch-default",
        "run-batch-variable",
        "run-batch-serial",
        "connect",
        "local-cluster",
        "workers",
        "decorator-only",
        "patched-only",
        "quiet-helper",
    ],
)
def test_what_a_test_starts_is_read_from_its_source(test, kinds):
    """Each way the suite starts a process or a cluster, however deep in helpers and fixtures, is
    seen; naming subprocess without calling it, or calling it in a decorator, is not a start."""
    assert Suite({"helpers": HELPERS, "conftest": CONFTEST, "test_x": test}).kinds("test_x", "test_a") == kinds


def test_the_suites_own_tests_are_read_as_they_are():
    """Anchors in the real files: the standalone cluster starts both, the in-process local
    cluster a cluster only, a CLI in a process a process only, a pure function neither."""
    tests = suite(TESTS)
    assert tests.kinds("test_cluster", "test_a_standalone_cluster_returns_every_run_to_the_driver") == {
        "subprocess",
        "cluster",
    }
    assert tests.kinds("test_faults", "test_the_local_clusters_workers_write_no_dask_log_lines") == {"cluster"}
    assert tests.kinds("test_validation", "test_validate_checks_every_row") == {"subprocess"}
    assert tests.kinds("test_schedule", "test_every_fusing_rule_is_a_rule") == set()


def test_no_test_file_writes_the_marks_by_hand():
    """A hand-written @pytest.mark.subprocess or cluster would take a unit test out of the unit
    set (or say what conftest already says): the marks come from the source only."""
    by_hand = [
        f"{p.name}:{n.lineno}"
        for p in sorted(TESTS.glob("test_*.py"))
        for n in ast.walk(ast.parse(p.read_text()))
        if isinstance(n, ast.Attribute) and n.attr in KINDS and ast.unparse(n.value) == "pytest.mark"
    ]
    assert not by_hand, by_hand


def test_the_collected_tests_carry_their_kinds(request):
    """Every test this session collected carries exactly the marks of what it starts."""
    tests = suite(TESTS)
    wrong = [
        item.nodeid
        for item in request.session.items
        if {m.name for m in item.iter_markers() if m.name in KINDS}
        != tests.kinds(item.path.stem, getattr(item, "originalname", item.name))
    ]
    assert not wrong, wrong
