"""The suite's fixtures (what the test files share besides them is in helpers.py), and each test's
marks of what it starts: `subprocess`, `cluster` (layout.py reads them from the source)."""

import copy
import os
import shutil
import signal
from pathlib import Path

import pytest
import yaml

import navbench as _navbench_package  # noqa: F401  (importing navbench turns on JAX float64)
from helpers import GOLDEN_SHORT, PAPER_BASE, STREAM_KEYS, simulate_recording
from layout import suite

# A suite started as an asynchronous command of a non-interactive shell (`make test &`, nohup)
# inherits SIGINT ignored, and so would every driver the interrupt tests start; a handler here
# is reset to the default in each child at exec, so that their SIGINT arrives.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.hookimpl(tryfirst=True)  # before -m deselects by the marks
def pytest_collection_modifyitems(items):
    """Each test marked with what it starts, a process or a dask cluster, read from its source
    (layout.py): `make test-unit` (-m "not subprocess and not cluster") runs the others."""
    started = suite(Path(__file__).parent)
    for item in items:
        for kind in sorted(started.kinds(item.path.stem, getattr(item, "originalname", item.name))):
            item.add_marker(kind)


@pytest.fixture
def base_raw():
    """The paper's base config as a raw mapping (a fresh copy per test)."""
    return copy.deepcopy(yaml.safe_load(PAPER_BASE.read_text()))


@pytest.fixture(scope="session")
def env(tmp_path_factory):
    """Subprocess environment: one JAX compile cache for every test's drivers and workers (a loop
    compiled by one test is loaded by the next, as on a user's machine)."""
    return {**os.environ, "NAVBENCH_JAX_CACHE": str(tmp_path_factory.mktemp("jax-cache"))}


@pytest.fixture(scope="session")
def no_jax(env, tmp_path_factory):
    """The subprocess environment with jax and jaxlib unimportable: packages of those names,
    first on PYTHONPATH, whose import raises."""
    shadow = tmp_path_factory.mktemp("no-jax")
    for name in ("jax", "jaxlib"):
        (shadow / name).mkdir()
        (shadow / name / "__init__.py").write_text(f"raise ImportError('{name}: made unimportable by the test')\n")
    return {**env, "PYTHONPATH": os.pathsep.join([str(shadow), *filter(None, [env.get("PYTHONPATH")])])}


@pytest.fixture(autouse=True)
def _compiled_code_released():
    """The suite compiles some sixty loops in this process; JAX keeps each one's machine code
    mapped, and past vm.max_map_count the next compile crashed the suite (a segfault in XLA near
    89 %). After each test, the executors' own rule frees them (execute.release_compiled_code)."""
    yield
    from navbench.pipeline import execute

    execute.release_compiled_code()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A recording of each (stream overrides, run index) of the golden short run, made once per test module."""
    made = {}

    def get(overrides, run_index=0):
        key = (tuple(o for o in overrides if o.startswith(STREAM_KEYS)), run_index)
        if key not in made:
            made[key] = simulate_recording(tmp_path_factory.mktemp("rec"), GOLDEN_SHORT + list(key[0]), run_index)
        return made[key]

    return get


@pytest.fixture
def small(recorded, tmp_path):
    """A copy of a 60 s recording to damage, and a config replaying it."""
    folder = shutil.copytree(recorded([]), tmp_path / "rec")
    cfg = tmp_path / "replay.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "extends": str(PAPER_BASE),
                "name": "replay",
                "recording": "rec",
                "duration_s": 60.0,
                "metrics": {"eval_start_s": 0.0},
            }
        )
    )
    return folder, cfg
