"""Batched Monte Carlo (navbench.fusion.vmapped, execute.run_tasks, executors.chunks, --batch): a batch
of runs against the same runs one at a time, for every filter kind and fusion rule and with
latency compensation; the serial and the dask executor; a run that fails inside a batch.

Batched runs are not bit-for-bit the single runs: XLA compiles the vmapped loop with other
fusions, and the filter amplifies the rounding differences (docs/performance.md, measured up
to 2e-5 m over 60 s of the paper's 55 km initial error). They are asserted to TOL_M, far below
the Monte Carlo spread (0.2 m); the same chunk gives the same numbers on every executor.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from helpers import PAPER_BASE, write_yaml
from navbench import config
from navbench.fusion.runner import run_experiment, run_experiments
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file, execute, executors, runs
from navbench.sensors import simulation

TOL_M = 1e-4
R_EARTH_M = 6.4e6
SHORT = ["duration_s=60", "metrics.eval_start_s=0"]
CASES = [  # (overrides, id): every filter kind with the default rule, every rule with the CKF, latency compensated
    *[([f"filter.kind={k}"], k) for k in ("ckf", "ekf", "srckf", "ukf", "ekf_linear")],
    *[(["filter.kind=ckf", f"fusion.rule={r}"], r) for r in ("paper", "federated", "centralized")],
    (["filter.kind=ckf", "beidou.latency_s=0.2", "fusion.latency=compensate"], "latency-compensate"),
]


def _position_diff_m(a, b) -> float:
    return float(max(np.abs(a.lat - b.lat).max(), np.abs(a.lon - b.lon).max()) * R_EARTH_M)


@pytest.mark.parametrize(
    "overrides", [pytest.param(c[0], id=c[1], marks=[] if c[1] == "ckf" else [pytest.mark.slow]) for c in CASES]
)  # each case compiles two loops (about 30 s here)
def test_a_batch_equals_its_runs_one_at_a_time(overrides):
    exp = config.load(PAPER_BASE, SHORT + overrides)
    motion = Motion(exp.trajectory)
    streams = [simulation.streams(exp, motion, k) for k in range(2)]
    single = [run_experiment(exp, k, motion, s) for k, s in enumerate(streams)]
    many = run_experiments([(exp, k, motion, s) for k, s in enumerate(streams)])
    for a, b in zip(single, many):
        assert a.failure == b.failure == ""
        assert a.cases == b.cases
        assert _position_diff_m(a, b) < TOL_M
        sigma = np.sqrt(np.einsum("kii->ki", a.records["P"]).max(axis=0))  # each state's largest sigma of the run
        assert (
            np.max(np.abs(a.records["P"] - b.records["P"]) / np.outer(sigma, sigma)) < 1e-6
        )  # (fusion.rule paper collapses P)
    assert _position_diff_m(single[0], single[1]) > 1.0  # the two runs differ (their own draws), by far more than TOL_M


def _short_tasks(tmp_path, name: str, n_runs: int = 3):
    tmp_path.mkdir(parents=True, exist_ok=True)
    cfg = write_yaml(
        tmp_path / f"{name}.yaml",
        {
            "extends": str(PAPER_BASE),
            "name": name,
            "duration_s": 60.0,
            "monte_carlo": n_runs,
            "metrics": {"eval_start_s": 0.0},
        },
    )
    return runs.plan(batch_file.load(cfg), tmp_path / "runs")


def _metrics(tasks):
    return [json.loads((t.folder / "metrics.json").read_text())["metrics"] for t in tasks]


NUMBERS = ("max_north_error_m", "max_east_error_m", "max_position_error_m", "rmse_position_m", "mean_nees_7")


def test_batches_give_the_same_numbers_on_the_serial_and_the_dask_executor(tmp_path):
    """3 runs in chunks of 2 (one batched pair, one single run) on the serial executor and on a
    local dask cluster (127.0.0.1): the same numbers to the last bit; --batch 1 to TOL_M."""
    cache = str(tmp_path / "jax-cache")
    done = {}
    for where, executor, size in (("serial", "serial", 2), ("dask", "local", 2), ("single", "serial", 1)):
        tasks = _short_tasks(tmp_path / where, "mc")
        assert [len(c) for c in executors.chunks(tasks, size)] == ([2, 1] if size == 2 else [1, 1, 1])
        result = executors.run_batch(tasks, executor, workers=1, reuse=False, cache_dir=cache, batch=size)
        assert not result.failed and len(result.done) == 3
        assert all(runs.is_complete(t, checksums=True) for t in tasks)
        done[where] = _metrics(tasks)
    for serial, dask, single in zip(done["serial"], done["dask"], done["single"]):
        for key in NUMBERS:
            assert serial[key] == dask[key], key
            assert abs(serial[key] - single[key]) < TOL_M * (1 if key.endswith("_m") else 10), key


def test_a_run_failing_inside_a_batch_leaves_its_neighbours(tmp_path, monkeypatch):
    """Run 1 of 4 fails in its simulation, run 3 in its scoring: both are recorded failed (one
    line, error.txt), runs 0 and 2 (fused together) complete; the failed ones are redone by the rerun."""
    real_streams, real_series = execute.simulation.streams, execute.series.series

    of_run = {}  # id of a run's streams -> its run index

    def streams(exp, motion, run_index, **kw):
        if run_index == 1:
            raise RuntimeError("injected simulation fault")
        s = real_streams(exp, motion, run_index, **kw)
        of_run[id(s)] = run_index
        return s

    def scored(exp, result, s):
        if of_run[id(s)] == 3:
            raise ValueError("injected scoring fault")
        return real_series(exp, result, s)

    tasks = _short_tasks(tmp_path, "mc", 4)
    monkeypatch.setattr(execute.simulation, "streams", streams)
    monkeypatch.setattr(execute.series, "series", scored)
    result = executors.run_batch(tasks, "serial", reuse=False, cache_dir=None, batch=4)
    assert sorted(result.failed) == [tasks[1].label, tasks[3].label]
    assert "injected simulation fault" in result.failed[tasks[1].label]
    assert "injected scoring fault" in result.failed[tasks[3].label]
    assert [runs.is_complete(t, checksums=True) for t in tasks] == [True, False, True, False]
    assert (tasks[1].folder / "error.txt").is_file() and (tasks[3].folder / "error.txt").is_file()
    monkeypatch.setattr(execute.simulation, "streams", real_streams)
    monkeypatch.setattr(execute.series, "series", real_series)
    again = executors.run_batch(tasks, "serial", reuse=False, cache_dir=None, batch=4)
    assert not again.failed and len(again.done) == 2 and len(again.skipped) == 2


def test_a_batch_that_raises_is_redone_one_run_at_a_time(tmp_path, monkeypatch):
    """If the vmapped fusion itself raises, each run of the chunk is fused alone: all complete,
    with the numbers of --batch 1."""
    real = execute.run_experiments

    def fused(items, *a, **kw):
        if len(items) > 1:
            raise MemoryError("injected: the batch does not fit")
        return real(items, *a, **kw)

    monkeypatch.setattr(execute, "run_experiments", fused)
    tasks = _short_tasks(tmp_path / "fallback", "mc", 2)
    result = executors.run_batch(tasks, "serial", reuse=False, cache_dir=None, batch=2)
    assert not result.failed and len(result.done) == 2
    monkeypatch.setattr(execute, "run_experiments", real)
    ones = _short_tasks(tmp_path / "ones", "mc", 2)
    executors.run_batch(ones, "serial", reuse=False, cache_dir=None, batch=1)
    for a, b in zip(_metrics(tasks), _metrics(ones)):
        assert all(a[k] == b[k] for k in NUMBERS)


def test_chunks_hold_runs_of_one_structure(tmp_path):
    mc = _short_tasks(tmp_path / "a", "mc", 5)
    ekf = [
        runs.Task(
            t.exp.model_copy(update={"filter": t.exp.filter.model_copy(update={"kind": "ekf"})}),
            t.run_index,
            t.point,
            t.folder.with_name(t.folder.name + "-ekf"),
        )
        for t in mc[:2]
    ]
    chunked = executors.chunks(mc + ekf, 2)
    assert [len(c) for c in chunked] == [2, 2, 1, 2]
    assert all(len({runs.structure(t.exp) for t in c}) == 1 for c in chunked)
    d = executors.DEFAULT_BATCH
    assert [len(c) for c in executors.chunks(mc)] == [d] * (5 // d) + ([5 % d] if 5 % d else [])


@pytest.mark.parametrize("value", ["0", "-3", "100001", "two"])
def test_bad_batch_is_one_line_exit_2(tmp_path, value):
    cfg = write_yaml(
        tmp_path / "c.yaml",
        {"extends": str(PAPER_BASE), "name": "c", "duration_s": 60.0, "metrics": {"eval_start_s": 0.0}},
    )
    proc = subprocess.run(
        [sys.executable, "-m", "navbench", "run", str(cfg), "--out", str(tmp_path / "runs"), "--batch", value],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "--batch" in proc.stderr
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").rglob("metrics.json"))


def _memory_maps() -> int:
    with open("/proc/self/maps", "rb") as fh:
        return sum(1 for _ in fh)


@pytest.mark.skipif(sys.platform != "linux", reason="memory maps are counted in Linux's /proc")
def test_compiled_loops_are_released_before_they_exhaust_the_memory_maps():
    exp = config.load(PAPER_BASE, SHORT + ["filter.kind=ukf", "fusion.rule=federated"])
    first = run_experiment(exp, 0)
    held = _memory_maps()
    assert not execute.release_compiled_code(max_maps=held + 10_000)  # below the bound: kept
    assert execute.release_compiled_code(max_maps=100)
    assert _memory_maps() < held - 500  # the loop's machine code is unmapped (about 1,000 maps a loop)
    again = run_experiment(exp, 0)  # compiled again: the same numbers
    assert np.array_equal(first.lat, again.lat) and np.array_equal(first.records["P"], again.records["P"])
