"""Running experiments: one run = one (table row, sweep point, Monte Carlo run index), written to its folder.

runs/<experiment>/<run-id>/ holds config.yaml (the resolved run), series.npz, the logs and
metrics.json, each written atomically; metrics.json is written last and marks the run complete.
A batch (navbench.runner.run_batch) plans the runs of one or more experiments, skips the
complete ones, reuses identical runs done under another experiment name, and executes the rest
in-process (serial) or on dask.distributed (an embedded LocalCluster on 127.0.0.1, or an existing
scheduler). A run that raises leaves error.txt (the traceback) in its folder; the batch goes on.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from navbench import series, simulation, store
from navbench.config import ConfigError, Experiment
from navbench.integration import run_experiment
from navbench.trajectory import Motion

# Keys of an experiment that describe the batch, not one run: left out of a run's config.yaml.
BATCH_KEYS = {"monte_carlo", "sweep", "rows"}


def run_config(exp: Experiment) -> str:
    """The resolved config of one run (config.yaml): the experiment without its batch keys."""
    return yaml.safe_dump(exp.model_dump(mode="json", exclude=BATCH_KEYS), sort_keys=False)


def config_key(exp: Experiment) -> str:
    """A hash of what determines a run's numbers: its config less the experiment and row names."""
    data = exp.model_dump(mode="json", exclude=BATCH_KEYS | {"name", "row"})
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def point_slug(point: dict | None) -> str:
    """A stable folder-name form of a sweep point: 'phi-z-deg-30' + a hash of its keys and values
    (so two points never share a name); '' for no point."""
    if not point:
        return ""
    readable = store.slug("-".join(f"{k.split('.')[-1]}-{v}" for k, v in point.items()))[:48].strip("-")
    digest = hashlib.sha256(json.dumps(point, sort_keys=True, default=str).encode()).hexdigest()[:6]
    return f"{readable}-{digest}"


def run_id(exp: Experiment, run_index: int, point: dict | None = None) -> str:
    """'<row slug>[_<point slug>]_r<run index>': the same for the same row, point and index."""
    parts = [store.slug(exp.row or exp.name), point_slug(point), f"r{run_index:03d}"]
    return "_".join(p for p in parts if p)


_IDEAL: dict = {}


def ideal_increments(exp: Experiment, motion: Motion):
    """The error-free IMU increments of the trajectory (the same for every Monte Carlo run; about
    2.5 s for the paper's run), kept for the next run of this process with the same trajectory."""
    from navbench.sensors.imu import ideal_increments as compute

    key = json.dumps([exp.trajectory.model_dump(mode="json"), exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2])
    if key not in _IDEAL:
        _IDEAL.clear()  # one trajectory at a time (about 60 MB for the paper's run)
        _IDEAL[key] = compute(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)
    return _IDEAL[key]


def execute(exp: Experiment, run_index: int, out_dir: Path, point: dict | None = None) -> dict:
    """Simulate and fuse one run and write its folder; returns what metrics.json holds."""
    t0 = time.perf_counter()
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, run_index, ideal=ideal_increments(exp, motion))
    result = run_experiment(exp, run_index, motion, s)
    ser = series.series(exp, result, s)
    out = {"experiment": exp.name, "row": exp.row, "run_index": run_index, "seed": exp.seed,
           "run_id": run_id(exp, run_index, point), "point": point or {}, "config_key": config_key(exp)}
    out.update(series.run_metrics(exp, result, ser))
    out["wall_s"] = time.perf_counter() - t0
    out_dir = Path(out_dir)
    store.atomic_write_bytes(out_dir / "config.yaml", run_config(exp).encode())
    store.write_npz(out_dir / "series.npz", ser)
    from navbench.logs import write_logs  # log.mcap / log.rrd (exp.log), before metrics.json marks completion
    write_logs(out_dir, exp, ser, s, run_index=run_index)
    store.write_json(out_dir / "metrics.json", out)
    return out


# ----------------------------------------------------------------------------- batches

@dataclass(frozen=True)
class Task:
    """One run of a batch: experiment (one row at one sweep point), Monte Carlo index, folder."""

    exp: Experiment
    run_index: int
    point: dict
    folder: Path

    @property
    def label(self) -> str:
        return f"{self.folder.parent.name}/{self.folder.name}"


def structure(exp: Experiment) -> tuple:
    """What the jitted loop is compiled for: runs with the same structure share one compile."""
    return (exp.filter.kind, getattr(exp.filter, "backend", ""), tuple(exp.sensors), exp.fusion.rule or "",
            exp.filter.feedback, exp.beidou.light_time,
            len(exp.beidou.satellites), exp.imu.rate_hz, exp.fusion.sins_interval_s, exp.fusion.tick_s or 0.0,
            exp.beidou.interval_s, exp.beidou.phase_s, exp.dvl.interval_s, exp.dvl.phase_s, exp.duration_s,
            exp.metrics.record_interval_s)


def plan(experiments: list[tuple[Experiment, dict]], out_root: Path) -> list[Task]:
    """Every run of the (experiment, sweep point) pairs (config.expand) under out_root, in order:
    runs/<experiment>/<run-id>/ with run indices 0 .. monte_carlo - 1."""
    tasks, folders = [], set()
    for exp, point in experiments:
        for k in range(exp.monte_carlo):
            folder = Path(out_root) / store.slug(exp.name) / run_id(exp, k, point)
            if folder in folders:
                raise ConfigError(f"{exp.name}: two runs would share the folder {folder} (two experiments or rows of one name?)")
            folders.add(folder)
            tasks.append(Task(exp, k, dict(point), folder))
    return tasks


def is_complete(task: Task) -> bool:
    """metrics.json present and config.yaml equal to the run's resolved config."""
    try:
        return (task.folder / "metrics.json").is_file() and (task.folder / "config.yaml").read_text() == run_config(task.exp)
    except OSError:
        return False


def remove_partial(folder: Path) -> None:
    """Temporary files left by a write that never finished (a killed process)."""
    for tmp in Path(folder).glob(".*.tmp"):
        tmp.unlink(missing_ok=True)


def prepare(folder: Path) -> None:
    """Before a run writes its folder: no completion marker, no old error, no partial files."""
    for name in ("metrics.json", "error.txt"):
        (Path(folder) / name).unlink(missing_ok=True)
    remove_partial(folder)


def default_jax_cache() -> str | None:
    """NAVBENCH_JAX_CACHE (empty or 'off': none), else ~/.cache/navbench/jax."""
    value = os.environ.get("NAVBENCH_JAX_CACHE")
    if value is None:
        return str(Path.home() / ".cache" / "navbench" / "jax")
    return None if value.strip().lower() in ("", "off", "0", "none") else value


_JAX_CACHE_SET: list = []


def configure_jax_cache(cache_dir: str | None) -> None:
    """Turn on JAX's persistent compilation cache (once per process, before the first compile),
    so that a fresh worker loads the loop compiled by another instead of compiling it again."""
    if _JAX_CACHE_SET or not cache_dir:
        return
    import jax

    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(cache_dir))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    _JAX_CACHE_SET.append(cache_dir)


def _one_line(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, ConfigError) else f"{type(exc).__name__}: {exc}"
    return (text.strip().splitlines() or [type(exc).__name__])[0]


def run_task(task: Task, cache_dir: str | None = "default") -> dict:
    """Execute one run (on a worker or in-process). A run that raises leaves error.txt (its
    traceback) in its folder and returns status 'failed'; nothing raises out of here."""
    configure_jax_cache(default_jax_cache() if cache_dir == "default" else cache_dir)
    t0 = time.perf_counter()
    prepare(task.folder)
    try:
        m = execute(task.exp, task.run_index, task.folder, task.point)
        return {"status": "done", "wall_s": m["wall_s"], "diverged": m["diverged"], "pid": os.getpid()}
    except Exception as exc:  # noqa: BLE001  (any failure of one run is recorded, the batch goes on)
        store.atomic_write_bytes(task.folder / "error.txt", traceback.format_exc().encode())
        return {"status": "failed", "error": _one_line(exc), "wall_s": time.perf_counter() - t0, "pid": os.getpid()}


def completed_index(roots) -> dict[tuple[str, int], Path]:
    """(config_key, run_index) -> folder of every complete run under the given runs roots."""
    index = {}
    for root in roots:
        for path in sorted(Path(root).glob("*/*/metrics.json")):
            try:
                m = json.loads(path.read_text())
            except (OSError, ValueError):
                continue
            if "config_key" in m and not m.get("reused_from"):
                index.setdefault((m["config_key"], m["run_index"]), path.parent)
    return index


def copy_run(src: Path, task: Task) -> None:
    """Complete task's folder from an identical run in src (same config but for the names)."""
    prepare(task.folder)
    for f in sorted(Path(src).iterdir()):
        if f.is_file() and not f.name.startswith(".") and f.name not in ("metrics.json", "config.yaml", "error.txt"):
            store.atomic_write_bytes(task.folder / f.name, f.read_bytes())
    store.atomic_write_bytes(task.folder / "config.yaml", run_config(task.exp).encode())
    m = json.loads((Path(src) / "metrics.json").read_text())
    m.update(experiment=task.exp.name, row=task.exp.row, run_id=task.folder.name, point=task.point,
             reused_from=os.path.relpath(src, task.folder.parent.parent))
    store.write_json(task.folder / "metrics.json", m)


class NoProgress:
    """The progress interface run_batch reports to (see RichProgress)."""

    def start(self, total: int, note: str = "") -> None: ...
    def update(self, done: int, failed: int, running: int) -> None: ...
    def message(self, text: str) -> None: ...
    def stop(self) -> None: ...


class RichProgress(NoProgress):
    """A rich progress bar on stderr: runs done, failed, running, elapsed time and ETA."""

    def __init__(self):
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)

        self.console = Console(stderr=True)
        self.bar = Progress(TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("done [green]{task.fields[done]}[/] failed [red]{task.fields[failed]}[/] "
                                       "running [cyan]{task.fields[running]}[/]"),
                            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                            console=self.console, transient=False)
        self.task = None

    def start(self, total, note=""):
        if note:
            self.console.print(note)
        self.bar.start()
        self.task = self.bar.add_task("runs", total=total, done=0, failed=0, running=0)

    def update(self, done, failed, running):
        self.bar.update(self.task, completed=done + failed, done=done, failed=failed, running=running)

    def message(self, text):
        self.console.print(text)

    def stop(self):
        self.bar.stop()


@dataclass
class BatchResult:
    tasks: list[Task]
    skipped: list[Task] = field(default_factory=list)  # complete before the batch
    reused: list[Task] = field(default_factory=list)  # copied from an identical run
    done: list[Task] = field(default_factory=list)  # run (or copied) by this batch
    failed: dict = field(default_factory=dict)  # label -> one-line error
    interrupted: bool = False

    @property
    def not_run(self) -> list[Task]:
        finished = {t.folder for t in self.skipped + self.reused + self.done}
        return [t for t in self.tasks if t.folder not in finished and t.label not in self.failed]

    def summary(self) -> str:
        parts = [f"{len(self.done)} done", f"{len(self.skipped)} already complete"]
        if self.reused:
            parts.append(f"{len(self.reused)} reused from identical runs")
        parts.append(f"{len(self.failed)} failed")
        if self.interrupted:
            parts.append(f"interrupted with {len(self.not_run)} not run")
        return ", ".join(parts)


def write_manifests(tasks: list[Task]) -> None:
    """runs/<experiment>/experiment.json: the batch's rows, sweep points and run ids, in order
    (navbench table and plot read the runs it lists)."""
    by_dir: dict = {}
    for t in tasks:
        d = by_dir.setdefault(t.folder.parent, {"experiment": t.exp.name, "rows": [], "points": [], "runs": []})
        if t.exp.row not in d["rows"]:
            d["rows"].append(t.exp.row)
        if t.point not in d["points"]:
            d["points"].append(t.point)
        d["runs"].append(t.folder.name)
    for folder, d in by_dir.items():
        store.write_json(folder / "experiment.json", d)


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def run_batch(tasks: list[Task], executor: str = "local", workers: int | None = None, scheduler: str | None = None,
              progress: NoProgress | None = None, reuse: bool = True, cache_dir: str | None = "default") -> BatchResult:
    """Run every task not yet complete. executor: 'local' (an embedded dask LocalCluster on
    127.0.0.1 with `workers` single-threaded worker processes), 'dask' (the cluster at
    `scheduler`, tcp://HOST:PORT) or 'serial' (in this process). Tasks are ordered by compile
    structure so that a worker runs runs of one structure back to back. A KeyboardInterrupt
    stops the batch (result.interrupted); complete runs stay complete, the rest are not marked."""
    progress = progress or NoProgress()
    result = BatchResult(list(tasks))
    write_manifests(tasks)
    todo = []
    for t in tasks:
        (result.skipped if is_complete(t) else todo).append(t)
    index = completed_index({t.folder.parent.parent for t in tasks}) if reuse else {}
    primaries, aliases = [], {}
    for t in todo:
        key = (config_key(t.exp), t.run_index)
        if key in index:
            copy_run(index[key], t)
            result.reused.append(t)
        elif key in aliases:
            aliases[key].append(t)
        else:
            aliases[key] = []
            primaries.append(t)
    primaries.sort(key=lambda t: structure(t.exp))
    n_alias = sum(len(v) for v in aliases.values())
    state = {"done": 0, "failed": 0, "running": 0}

    def finished(task: Task, status: dict) -> None:
        followers = aliases.get((config_key(task.exp), task.run_index), [])
        if status["status"] == "done":
            result.done.append(task)
            state["done"] += 1
            for alias in followers:
                copy_run(task.folder, alias)
                result.done.append(alias)
                state["done"] += 1
        else:
            for t in [task] + followers:
                result.failed[t.label] = status["error"] if t is task else f"same config as {task.label}: {status['error']}"
                state["failed"] += 1
            progress.message(f"[red]failed[/] {task.label}: {status['error']}")
        progress.update(state["done"], state["failed"], state["running"])

    note = (f"{len(tasks)} runs: {len(result.skipped)} already complete, {len(result.reused)} reused, "
            f"{len(primaries) + n_alias} to do" + (f" ({n_alias} by copying an identical run)" if n_alias else ""))
    progress.start(len(primaries) + n_alias, note)
    try:
        if not primaries:
            pass
        elif executor == "serial":
            for t in primaries:
                state["running"] = 1
                progress.update(state["done"], state["failed"], 1)
                status = run_task(t, cache_dir)
                state["running"] = 0
                finished(t, status)
        else:
            _run_dask(primaries, finished, state, progress, workers, scheduler if executor == "dask" else None, cache_dir)
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        progress.stop()
        complete = {t.folder for t in result.done}
        for t in todo:
            if t.folder not in complete and t.folder.exists():
                remove_partial(t.folder)
    return result


def _run_dask(tasks, finished, state, progress, workers, scheduler, cache_dir) -> None:
    import logging
    import uuid

    from distributed import Client, LocalCluster

    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="30s")
    else:
        cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
        client = Client(cluster)
    try:
        batch = uuid.uuid4().hex[:8]
        futures = {}
        for i, t in enumerate(tasks):
            fut = client.submit(run_task, t, cache_dir, key=f"navbench-{batch}-{i:05d}-{t.folder.name}",
                                priority=len(tasks) - i, pure=False)
            futures[fut] = t
        keys = {f.key for f in futures}
        pending = set(futures)
        last_poll = 0.0
        while pending:
            time.sleep(0.2)
            for fut in [f for f in pending if f.done()]:
                pending.discard(fut)
                task = futures[fut]
                if fut.status == "finished":
                    status = fut.result()
                else:  # the worker died (KilledWorker after the scheduler's retries) or was cancelled
                    exc = fut.exception()
                    status = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
                    store.atomic_write_bytes(task.folder / "error.txt", f"{status['error']}\n".encode())
                finished(task, status)
            if time.monotonic() - last_poll > 1.0:
                last_poll = time.monotonic()
                try:
                    nthreads = client.nthreads()
                    state["running"] = sum(min(len([k for k in ks if k in keys]), nthreads.get(w, 1))
                                           for w, ks in client.processing().items())
                except Exception:  # noqa: BLE001  (a progress count is not worth failing the batch)
                    pass
                progress.update(state["done"], state["failed"], state["running"])
        state["running"] = 0
        progress.update(state["done"], state["failed"], 0)
    finally:
        try:
            client.close()
        finally:
            if cluster is not None:
                cluster.close()
