"""Executing a batch of planned runs (navbench.runs.plan): run_batch skips the complete runs,
reuses identical runs done under another experiment name, and executes the rest
in-process (serial) or on dask.distributed (an embedded LocalCluster on 127.0.0.1, or an
existing scheduler), each through navbench.execute.run_task. A run that raises leaves error.txt
(the traceback) in its folder; the batch goes on. Progress is reported to a NoProgress-like
object (the CLI passes a rich progress bar, navbench.progress).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

from navbench import store
from navbench.execute import run_task
from navbench.runs import Task, completed_index, config_key, copy_run, is_complete, remove_partial, structure, write_manifests


class NoProgress:
    """The progress interface run_batch reports to; this one shows nothing
    (navbench.progress.RichProgress draws a bar)."""

    def start(self, total: int, note: str = "") -> None: ...
    def update(self, done: int, failed: int, running: int) -> None: ...
    def message(self, text: str) -> None: ...
    def stop(self) -> None: ...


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
            _run_serial(primaries, finished, state, progress, cache_dir)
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


def _run_serial(tasks, finished, state, progress, cache_dir) -> None:
    for t in tasks:
        state["running"] = 1
        progress.update(state["done"], state["failed"], 1)
        status = run_task(t, cache_dir)
        state["running"] = 0
        finished(t, status)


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
