"""Executing one run: simulate, fuse, score and write its folder (navbench.pipeline.runs).

compute() does one run in memory and execute() writes it; both raise what the run raises;
run_tasks() is what a worker (or the serial executor) calls for a chunk of runs: it returns each
run's files (or its failure) to the driver, which alone writes the store
(navbench.pipeline.executors). Three per-process caches are explicit here: the error-free IMU
increments of the last trajectory (ideal_increments, an lru_cache of one entry), JAX's persistent compilation
cache, configured once per process and directory (configure_jax_cache), and JAX's compiled loops
in memory, released before they exhaust the process's memory maps (release_compiled_code).
"""

from __future__ import annotations

import functools
import json
import os
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from navbench import store
from navbench.config import ConfigError, Experiment
from navbench.fusion.runner import run_experiment, run_experiments
from navbench.physics.trajectory import Motion
from navbench.pipeline import provenance
from navbench.pipeline.runs import Task, config_key, run_config, run_id
from navbench.recordings import replay, tracks
from navbench.scoring import series
from navbench.sensors import simulation


@dataclass
class RunStatus:
    """One run's outcome for the driver (run_tasks): done, with metrics.json's content (marker) and
    its other files ({name: bytes}), or failed, with its error (one line) and traceback; its wall
    time and process, the worker's host part (provenance.host) and its place in its vmapped call
    (chunk: chunk_runs, chunk_position)."""

    done: bool
    marker: dict | None = None
    files: dict | None = None
    error: str = ""
    traceback: str = ""
    wall_s: float | None = None
    pid: int | None = None
    host: dict = field(default_factory=dict)
    chunk: dict = field(default_factory=dict)


def failed(error: str, traceback_text: str = "", **more) -> RunStatus:
    """The status of a run that did not complete: its one-line error (and traceback)."""
    return RunStatus(False, error=error, traceback=traceback_text, **more)


@dataclass(frozen=True)
class IdealInputs:
    """What the ideal IMU increments depend on, hashable: the trajectory config (as JSON), the
    IMU rate, the duration and g0. The Motion that computes them is carried along but is not
    part of the key (it is a function of the trajectory)."""

    trajectory: str
    rate_hz: float
    duration_s: float
    g0_mps2: float
    motion: Motion = field(compare=False, repr=False)

    @classmethod
    def of(cls, exp: Experiment, motion: Motion) -> IdealInputs:
        return cls(
            json.dumps(exp.trajectory.model_dump(mode="json")),
            exp.imu.rate_hz,
            exp.duration_s,
            exp.earth.g0_mps2,
            motion,
        )


@functools.lru_cache(maxsize=1)  # one trajectory at a time (about 60 MB for the paper's run)
def _ideal(inputs: IdealInputs):
    from navbench.sensors.imu import ideal_increments as compute

    return compute(inputs.motion, inputs.rate_hz, inputs.duration_s, inputs.g0_mps2)


def ideal_increments(exp: Experiment, motion: Motion):
    """The error-free IMU increments of the trajectory (the same for every Monte Carlo run; about
    2.5 s for the paper's run), kept for the next run of this process with the same trajectory."""
    return _ideal(IdealInputs.of(exp, motion))


def run_inputs(exp: Experiment, run_index: int) -> tuple[Motion, simulation.Streams]:
    """The trajectory and the sensor streams of one run (the ideal IMU increments cached), or the
    reference and the recorded streams of a run replaying a recording (navbench.recordings.replay)."""
    if exp.recording is not None:
        return replay.streams(exp, run_index)
    motion = tracks.motion(exp)
    return motion, simulation.streams(exp, motion, run_index, ideal=ideal_increments(exp, motion))


def compute(exp: Experiment, run_index: int, point: dict | None = None, fused=None) -> tuple[dict, dict[str, bytes]]:
    """Simulate and fuse one run: (what metrics.json holds, {file name: bytes} of its other files).
    Nothing is written to the store: the driver writes the files (navbench.store.write_run).
    fused: (streams, RunResult, seconds spent on them) of a run simulated and fused in a batch."""
    t0 = time.perf_counter()
    if fused is None:
        motion, s = run_inputs(exp, run_index)
        fused = (s, run_experiment(exp, run_index, motion, s), 0.0)
    s, result, t_fused = fused
    t0 -= t_fused
    out = {
        "experiment": exp.name,
        "row": exp.row,
        "run_index": run_index,
        "seed": exp.seed,
        "run_id": run_id(exp, run_index, point),
        "point": point or {},
        "config_key": config_key(exp),
    }
    from navbench.logs import write_logs  # log.mcap / log.rrd (exp.log, log.runs), written then read back

    # a diverged run's overflows and NaNs are its numbers (it is marked diverged; float32 gives
    # inf, the logs null): numpy's warnings about them would only clutter stderr
    with np.errstate(over="ignore", invalid="ignore"), tempfile.TemporaryDirectory(prefix="navbench-logs-") as tmp:
        ser = series.series(exp, result, s)
        out.update(series.run_metrics(exp, result, ser))
        kept = series.stored(ser)  # float32 where the rounding is far below a millimetre (docs/series.md)
        files = {"config.yaml": run_config(exp).encode(), "series.npz": store.npz_bytes(kept)}
        for path in write_logs(tmp, exp, kept, s, run_index=run_index):
            files[Path(path).name] = Path(path).read_bytes()
    out["wall_s"] = time.perf_counter() - t0
    return out, files


def execute(exp: Experiment, run_index: int, out_dir: Path, point: dict | None = None) -> dict:
    """compute() one run and write its folder (replacing whatever is there), with its provenance
    (in this process, alone); returns metrics.json."""
    marker, files = compute(exp, run_index, point)
    marker["provenance"] = provenance.of_run(
        provenance.batch("serial", 1, 1), provenance.host(), {"chunk_runs": 1, "chunk_position": 0}
    )
    store.write_run(Path(out_dir), files, marker, is_complete=lambda folder: False)
    return json.loads((Path(out_dir) / store.MARKER).read_text())


def default_jax_cache() -> str | None:
    """NAVBENCH_JAX_CACHE (empty or 'off': none), else ~/.cache/navbench/jax."""
    value = os.environ.get("NAVBENCH_JAX_CACHE")
    if value is None:
        return str(Path.home() / ".cache" / "navbench" / "jax")
    return None if value.strip().lower() in ("", "off", "0", "none") else value


def configure_jax_cache(cache_dir: str | None) -> None:
    """Turn on JAX's persistent compilation cache (before the first compile), so that a fresh
    worker loads the loop compiled by another instead of compiling it again. None: no cache."""
    if cache_dir:
        _turn_on_jax_cache(str(cache_dir))


@functools.cache  # once per process and directory
def _turn_on_jax_cache(cache_dir: str) -> None:
    import jax

    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", cache_dir)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def release_compiled_code(max_maps: int | None = None) -> bool:
    """Clear JAX's in-memory caches when this process holds more than max_maps memory maps
    (default: half of Linux's vm.max_map_count, 65,530 unless raised). Every compiled loop keeps
    its machine code mapped, about 1,000-1,500 maps per filter kind and batch structure (XLA's
    CPU code, several small mappings per kernel), and nothing unmaps it while JAX caches the
    executable; past the limit the next compile's mmap fails and XLA crashes the process (a
    worker after some 50 structures, the test suite near its end). Later loops come from the
    persistent cache or are compiled again. True when it cleared; nothing where /proc is absent."""
    maps, limit = Path("/proc/self/maps"), Path("/proc/sys/vm/max_map_count")
    if not maps.exists():
        return False
    if max_maps is None:
        max_maps = int(limit.read_text()) // 2 if limit.exists() else 32_765
    with maps.open("rb") as fh:
        if sum(1 for _ in fh) <= max_maps:
            return False
    import jax

    jax.clear_caches()
    return True


def one_line(exc: BaseException) -> str:
    """A run's error as one line: a ConfigError's message, else 'Type: message'."""
    text = str(exc) if isinstance(exc, ConfigError) else f"{type(exc).__name__}: {exc}"
    return (text.strip().splitlines() or [type(exc).__name__])[0]


def _status(task: Task, t0: float, fused=None) -> RunStatus:
    """compute() one run as its status for the driver (RunStatus: done, or failed if it raised)."""
    try:
        marker, files = compute(task.exp, task.run_index, task.point, fused)
        return RunStatus(True, marker=marker, files=files, wall_s=marker["wall_s"], pid=os.getpid())
    except Exception as exc:  # noqa: BLE001  (any failure of one run is recorded, the batch goes on)
        return failed(one_line(exc), traceback.format_exc(), wall_s=time.perf_counter() - t0, pid=os.getpid())


def run_tasks(tasks: list[Task], cache_dir: str | None = "default") -> list[RunStatus]:
    """Execute runs (on a worker or in-process), their fusion as one vmapped batch
    (navbench.fusion.vmapped): each run simulated alone (a run whose simulation raises is failed
    alone), the rest fused together (if the batch raises, each run is redone alone, so that its
    neighbours still complete), then each run's series, metrics and logs. One status per task
    (_status, with its host and place in the call: _placed), in order. Nothing raises out of here
    and nothing is written to the store, so a retried or recomputed task cannot touch a complete
    run. cache_dir: JAX's compilation cache
    ('default': default_jax_cache(), None: none)."""
    configure_jax_cache(default_jax_cache() if cache_dir == "default" else cache_dir)
    release_compiled_code()
    if len(tasks) == 1:
        return _placed([_status(tasks[0], time.perf_counter())])
    sims, statuses = {}, {}
    for i, t in enumerate(tasks):
        t0 = time.perf_counter()
        try:
            sims[i] = (*run_inputs(t.exp, t.run_index), time.perf_counter() - t0)
        except Exception:  # noqa: BLE001  (recorded by _status, which raises it again)
            statuses[i] = _status(t, t0)
    t0 = time.perf_counter()
    try:
        results = run_experiments([(tasks[i].exp, tasks[i].run_index, m, s) for i, (m, s, _) in sims.items()])
    except Exception:  # noqa: BLE001  (the batch failed: each run alone records its own outcome)
        results = None
    share = (time.perf_counter() - t0) / max(len(sims), 1)
    for j, (i, (_, s, t_sim)) in enumerate(sims.items()):
        fused = None if results is None else (s, results[j], t_sim + share)
        statuses[i] = _status(tasks[i], time.perf_counter(), fused)
    return _placed([statuses[i] for i in range(len(tasks))])


def _placed(statuses: list[RunStatus]) -> list[RunStatus]:
    """The statuses with what provenance.of_run takes from the worker: this process's host part
    and each run's place in its vmapped call (a batched run's rounding depends on it)."""
    for i, status in enumerate(statuses):
        status.host, status.chunk = provenance.host(), {"chunk_runs": len(statuses), "chunk_position": i}
    return statuses
