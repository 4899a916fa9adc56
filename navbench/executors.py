"""Executing a batch of planned runs (navbench.runs.plan): run_batch skips the complete runs,
reuses identical runs done under another experiment name, and executes the rest
in-process (serial) or on dask.distributed (an embedded LocalCluster on 127.0.0.1, or an
existing scheduler), in chunks through navbench.execute.run_tasks. The driver owns the store: a task
returns its run's files, and the driver writes them under the batch's folder as results arrive
(store.write_run: claimed atomically, a complete run never replaced). A run that raises, or
whose folder cannot be written, leaves error.txt where it can and the batch goes on. A lost or
unreachable scheduler, or no live workers for no_worker_timeout_s, stops the batch (BatchStopped).
Progress is reported to a NoProgress-like object (the CLI passes a rich progress bar).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

from navbench import provenance, results_table, store
from navbench.execute import run_tasks
from navbench.runs import Task, completed_index, config_key, copy_run, folder_complete, is_complete, make_way, structure, write_manifests


class BatchStopped(RuntimeError):
    """The batch cannot go on (scheduler lost, no live workers); the message is one line."""


class SchedulerUnreachable(BatchStopped):
    """--scheduler names no scheduler that answers (or is malformed)."""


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
    damaged: dict = field(default_factory=dict)  # label -> what failed verification (redone)
    interrupted: bool = False
    stopped: str = ""  # why the batch stopped early (BatchStopped), else ""

    @property
    def not_run(self) -> list[Task]:
        finished = {t.folder for t in self.skipped + self.reused + self.done}
        return [t for t in self.tasks if t.folder not in finished and t.label not in self.failed]

    def summary(self) -> str:
        parts = [f"{len(self.done)} done", f"{len(self.skipped)} already complete"]
        if self.reused:
            parts.append(f"{len(self.reused)} reused from identical runs")
        parts.append(f"{len(self.failed)} failed")
        if self.damaged:
            parts.append(f"{len(self.damaged)} damaged and redone")
        if self.interrupted or self.stopped:
            on_disk = sum(is_complete(t) for t in self.tasks)
            parts.append(f"{'interrupted' if self.interrupted else 'stopped'}: {on_disk} of {len(self.tasks)} "
                         f"complete on disk, {len(self.tasks) - on_disk} left")
        return ", ".join(parts)


# runs per vmapped call. 1 by default, by measurement (docs/performance.md): a batch of 4 saves
# about a quarter of a paper run's time once compiled, but its runs differ from the same runs
# alone by rounding (up to 6e-9 m on the metrics, 2e-5 m in the first seconds) and with their
# position in the chunk, which a resumed batch forms anew; and each batch size compiles afresh
# (20-50 s). --batch 4 for large Monte Carlo batches.
DEFAULT_BATCH = 1
FAST_BATCH = 4  # the best per-run time of the fused loop measured (docs/performance.md)


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def run_batch(tasks: list[Task], executor: str = "local", workers: int | None = None, scheduler: str | None = None,
              progress: NoProgress | None = None, reuse: bool = True, cache_dir: str | None = "default",
              no_worker_timeout_s: float = 60.0, connect_timeout_s: float = 10.0, batch: int | None = None) -> BatchResult:
    """Run every task not yet complete (checksum-verified: a damaged run is redone, result.damaged),
    after setting aside the complete runs of other configs in their folders (runs.make_way).
    executor: 'local' (a dask LocalCluster on 127.0.0.1, `workers` single-threaded processes), 'dask'
    (the cluster at `scheduler`, tcp://HOST:PORT) or 'serial' (in this process). Runs of one compile
    structure are fused `batch` at a time (chunks(); default DEFAULT_BATCH) by one vmapped call,
    each written on its own with its provenance. KeyboardInterrupt: result.interrupted; BatchStopped
    (result.stopped): the scheduler is lost, or no worker lived for no_worker_timeout_s;
    SchedulerUnreachable is raised before anything runs. store.StoreError: the store cannot be written."""
    progress = progress or NoProgress()
    result = BatchResult(list(tasks))
    connection = _connect(scheduler, workers, connect_timeout_s) if executor == "dask" else None  # refused first
    made = provenance.batch(executor, {"serial": 1, "local": workers or default_workers()}.get(executor), batch or DEFAULT_BATCH)
    try:
        for t in tasks:  # a complete run of another config set aside: never replaced, never listed
            make_way(t)
        write_manifests(tasks)
    except BaseException:
        _close(connection)
        raise
    for parent in dict.fromkeys(t.folder.parent for t in tasks):
        store.remove_stale(parent)
    todo = []
    for t in tasks:
        if is_complete(t, checksums=True):
            result.skipped.append(t)
            continue
        problem = store.verify_run(t.folder, checksums=True) if (t.folder / store.MARKER).exists() else None
        if problem:
            result.damaged[t.label] = problem
        todo.append(t)
    index = completed_index({t.folder.parent.parent for t in tasks}) if reuse else {}
    primaries, aliases = [], {}
    for t in todo:
        key = (config_key(t.exp), t.run_index)
        if key in index and _copied(index[key], t):
            result.reused.append(t)
        elif key in aliases:
            aliases[key].append(t)
        else:
            aliases[key] = []
            primaries.append(t)
    primaries.sort(key=lambda t: structure(t.exp))
    n_alias = sum(len(v) for v in aliases.values())
    state = {"done": 0, "failed": 0, "running": 0}
    table = results_table.Writer(tasks)  # runs/<experiment>/results.parquet and .csv, kept as runs finish

    def fail(t: Task, error: str, text: str) -> None:
        result.failed[t.label] = error
        state["failed"] += 1
        try:
            store.write_error(t.folder, text)
        except store.StoreError:
            pass  # already in the message of a write failure, or the run's own error
        progress.message(f"[red]failed[/] {t.label}: {error}")

    def finished(task: Task, status: dict) -> None:
        followers = aliases.get((config_key(task.exp), task.run_index), [])
        if status["status"] == "done":
            status["marker"]["provenance"] = provenance.of_run(made, status)
            try:
                store.write_run(task.folder, status["files"], status["marker"],
                                lambda folder: folder_complete(folder, task.exp, checksums=True))
            except store.StoreError as exc:
                status = {"status": "failed", "error": str(exc), "traceback": f"{exc}\n"}
        if status["status"] == "done":
            result.done.append(task)
            state["done"] += 1
            for alias in followers:
                try:
                    copied = copy_run(task.folder, alias)
                except store.StoreError as exc:
                    fail(alias, str(exc), f"{exc}\n")
                    continue
                if copied:
                    result.done.append(alias)
                    state["done"] += 1
                else:
                    fail(alias, f"{task.label} did not verify for copying", "")
        else:
            for t in [task] + followers:
                error = status["error"] if t is task else f"same config as {task.label}: {status['error']}"
                fail(t, error, status.get("traceback") or f"{error}\n")
        progress.update(state["done"], state["failed"], state["running"])
        table.record([task] + followers, result.failed)

    if primaries:
        note = (f"{len(tasks)} runs: {len(result.skipped)} already complete, {len(result.reused)} copied from identical "
                f"runs, {len(primaries) + n_alias} to do" + (f" ({n_alias} by copying an identical run)" if n_alias else ""))
    else:
        note = f"nothing to do: {len(tasks)} runs complete" + (
            f" ({len(result.reused)} of them copied from identical runs now)" if result.reused else "")
    if primaries and executor == "local":
        connection = _connect(None, workers, connect_timeout_s)
    elif not primaries:
        _close(connection)
    progress.start(len(primaries) + n_alias, note)
    try:
        if not primaries:
            pass
        elif executor == "serial":
            _run_serial(chunks(primaries, batch), finished, state, progress, cache_dir)
        else:
            _run_dask(chunks(primaries, batch), finished, state, progress, connection, scheduler, cache_dir,
                      no_worker_timeout_s)
    except KeyboardInterrupt:
        result.interrupted = True
    except BatchStopped as exc:
        result.stopped = str(exc)
    finally:
        progress.stop()
        table.close(result.failed)  # every run of the batch, re-read from its folder
    return result


def _copied(src, task: Task) -> bool:
    """copy_run, with a store that cannot be written reported as not copied (the run is done)."""
    try:
        return copy_run(src, task)
    except store.StoreError:
        return False


def chunks(tasks: list[Task], batch: int | None = None) -> list[list[Task]]:
    """The tasks (ordered by structure) in consecutive chunks of at most `batch` runs of one
    compile structure (runs.structure), each fused by one vmapped call (navbench.batched).
    It depends on the tasks and `batch` only, so a run's numbers are the same on every executor."""
    batch = DEFAULT_BATCH if batch is None else batch
    out: list[list[Task]] = []
    for t in tasks:
        if out and len(out[-1]) < batch and structure(out[-1][0].exp) == structure(t.exp):
            out[-1].append(t)
        else:
            out.append([t])
    return out


def _run_serial(chunked, finished, state, progress, cache_dir) -> None:
    for chunk in chunked:
        state["running"] = len(chunk)
        progress.update(state["done"], state["failed"], len(chunk))
        statuses = run_tasks(chunk, cache_dir)
        state["running"] = 0
        for t, status in zip(chunk, statuses):
            finished(t, status)


QUIET_LOGGERS = ("distributed", "distributed.client", "distributed.gc", "tornado", "tornado.application")  # dask's defaults


def _connect(scheduler: str | None, workers: int | None, connect_timeout_s: float):
    import logging

    from distributed import Client, LocalCluster

    # faults (a lost scheduler, an interrupt, a killed worker) are reported in one line, not by dask's logs:
    # silenced here, and in the local cluster's worker processes, which read DASK_LOGGING when they start
    for name in ["distributed", "tornado", *logging.root.manager.loggerDict]:
        if name.split(".")[0] in ("distributed", "tornado"):
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    if not scheduler:
        os.environ.setdefault("DASK_LOGGING", repr(dict.fromkeys(QUIET_LOGGERS, "critical")))
        cluster = LocalCluster(n_workers=workers or default_workers(), threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL)
        return cluster, Client(cluster)
    try:
        return None, Client(scheduler, timeout=f"{connect_timeout_s}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerUnreachable(f"--scheduler {scheduler}: no dask scheduler answered within "
                                   f"{connect_timeout_s:g} s ({type(exc).__name__})") from None


def _lost(client) -> bool:
    return client.status not in ("running", "newly-created")


def _scheduler_errors() -> tuple:
    """What the dask client raises when its scheduler is gone: a closed comm (CommClosedError, an
    OSError), a future cancelled under it, or a client already closed (ClosedClientError)."""
    from concurrent.futures import CancelledError

    from distributed.client import ClosedClientError

    return OSError, CancelledError, ClosedClientError


def _scheduler_lost(where: str, left: int, exc: BaseException | None = None) -> BatchStopped:
    why = f" ({type(exc).__name__})" if exc is not None else ""
    return BatchStopped(f"lost the dask scheduler at {where}{why}: {left} run(s) left not done")


def _statuses(fut, n_runs: int) -> list[dict]:
    """The statuses of a done chunk's runs: its result, or its error for each run when the worker
    died (KilledWorker after the scheduler's retries). Fetching either talks to the scheduler."""
    if fut.status == "finished":
        return fut.result()
    exc = fut.exception()
    return [{"status": "failed", "error": f"{type(exc).__name__}: {exc}"}] * n_runs


def _run_dask(chunked, finished, state, progress, connection, scheduler, cache_dir, no_worker_timeout_s=60.0) -> None:
    import uuid

    cluster, client = connection
    where = scheduler or "the local cluster"
    try:
        batch = uuid.uuid4().hex[:8]
        futures = {}
        lost = _scheduler_errors()  # any of them, at submission or fetching a result, stops the batch in one line
        for i, chunk in enumerate(chunked):
            try:
                fut = client.submit(run_tasks, chunk, cache_dir, key=f"navbench-{batch}-{i:05d}-{chunk[0].folder.name}",
                                    priority=len(chunked) - i, pure=False)
            except lost as exc:
                raise _scheduler_lost(where, sum(map(len, chunked)), exc) from None
            futures[fut] = chunk
        keys = {f.key: len(c) for f, c in futures.items()}  # a chunk's key -> its runs
        last_poll, workers_seen = 0.0, time.monotonic()
        while futures:
            time.sleep(0.2)
            for fut in [f for f in futures if f.done()]:
                if fut.status != "finished" and _lost(client):
                    break  # cancelled because the scheduler went away: not a failure of the run
                try:
                    statuses = _statuses(fut, len(futures[fut]))
                except lost as exc:
                    raise _scheduler_lost(where, sum(map(len, futures.values())), exc) from None
                chunk = futures.pop(fut)
                fut.release()  # the driver holds the runs now; dask may forget them
                for task, status in zip(chunk, statuses):
                    finished(task, status)
            if _lost(client):
                raise _scheduler_lost(where, sum(map(len, futures.values())))
            if time.monotonic() - last_poll > 1.0:
                last_poll = time.monotonic()
                try:
                    nthreads = client.nthreads()
                    state["running"] = sum(sum(sorted((keys[k] for k in ks if k in keys), reverse=True)[:nthreads.get(w, 1)])
                                           for w, ks in client.processing().items())
                except Exception:  # noqa: BLE001  (a progress count is not worth failing the batch)
                    nthreads = {"?": 1}
                if nthreads:
                    workers_seen = last_poll
                elif last_poll - workers_seen > no_worker_timeout_s:
                    raise BatchStopped(f"no live dask worker at {where} for {no_worker_timeout_s:g} s: "
                                       f"{sum(map(len, futures.values()))} run(s) left not done")
                progress.update(state["done"], state["failed"], state["running"])
        state["running"] = 0
        progress.update(state["done"], state["failed"], 0)
    finally:
        _close(connection)


def _close(connection) -> None:
    """Close a (cluster, client) pair of _connect; None: nothing to close."""
    if connection is None:
        return
    cluster, client = connection
    try:
        client.close(timeout=5)
    except Exception:  # noqa: BLE001  (closing a client of a lost scheduler may fail; nothing is left to save)
        pass
    finally:
        if cluster is not None:
            cluster.close(timeout=10)
