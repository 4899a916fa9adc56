"""Executing a batch of planned runs (navbench.pipeline.runs.plan): run_batch skips the complete runs,
reuses identical runs done under another experiment name, and executes the rest
in-process (serial) or on dask.distributed (an embedded LocalCluster on 127.0.0.1, or an
existing scheduler), in chunks through navbench.pipeline.execute.run_tasks. The driver owns the store: a task
returns its run's files, and the driver writes them under the batch's folder as results arrive
(store.write_run: claimed atomically, a complete run never replaced). A run that raises, or
whose folder cannot be written, leaves error.txt where it can and the batch goes on. A lost or
unreachable scheduler, or no live workers for no_worker_timeout_s, stops the batch (BatchStopped).
Progress is reported to a NoProgress-like object (the CLI passes a rich progress bar).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from navbench import store
from navbench.pipeline import dask_batch, interrupts, provenance, results_table
from navbench.pipeline.dask_batch import BatchStopped
from navbench.pipeline.execute import RunStatus, failed, run_tasks
from navbench.pipeline.reuse import completed_index, copy_run, make_way
from navbench.pipeline.runs import Task, config_key, folder_complete, is_complete, structure, write_manifests


class NoProgress:
    """The progress interface run_batch reports to; this one shows nothing
    (navbench.cli.progress.RichProgress draws a bar)."""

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
            parts.append(
                f"{'interrupted' if self.interrupted else 'stopped'}: {on_disk} of {len(self.tasks)} "
                f"complete on disk, {len(self.tasks) - on_disk} left"
            )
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


def _prepare(tasks: list[Task], connection) -> None:
    """Before any run: the complete runs of other configs in the tasks' folders set aside (never
    replaced, never listed), the manifests written (the connection closed if either fails), and
    the stale temporaries of the experiment folders removed."""
    try:
        for t in tasks:
            make_way(t)
        write_manifests(tasks)
    except BaseException:
        dask_batch.close(connection)
        raise
    for parent in dict.fromkeys(t.folder.parent for t in tasks):
        store.remove_stale(parent)


def run_batch(
    tasks: list[Task],
    executor: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: NoProgress | None = None,
    reuse: bool = True,
    cache_dir: str | None = "default",
    no_worker_timeout_s: float = 60.0,
    connect_timeout_s: float = 10.0,
    batch: int | None = None,
) -> BatchResult:
    """Run every task not yet complete (checksum-verified: a damaged run is redone, result.damaged),
    after setting aside the complete runs of other configs in their folders (reuse.make_way).
    executor: 'local' (a dask LocalCluster on 127.0.0.1, `workers` single-threaded processes), 'dask'
    (the cluster at `scheduler`, tcp://HOST:PORT) or 'serial' (in this process). Runs of one compile
    structure are fused `batch` at a time (chunks(); default DEFAULT_BATCH) by one vmapped call,
    each written on its own with its provenance. KeyboardInterrupt: result.interrupted; BatchStopped
    (result.stopped): the scheduler is lost, or no worker lived for no_worker_timeout_s;
    SchedulerUnreachable is raised before anything runs. store.StoreError: the store cannot be written."""
    progress = progress or NoProgress()
    result = BatchResult(list(tasks))
    local_workers = workers or default_workers()  # the LocalCluster's processes (executor 'local')
    connection = dask_batch.connect(scheduler, None, connect_timeout_s) if executor == "dask" else None  # refused first
    made = provenance.batch(executor, {"serial": 1, "local": local_workers}.get(executor), batch or DEFAULT_BATCH)
    _prepare(tasks, connection)
    primaries, aliases = _triage(tasks, result, reuse)
    n_alias = sum(len(v) for v in aliases.values())
    recorder = _Recorder(result, aliases, made, progress, results_table.Writer(tasks))
    if primaries and executor == "local":
        connection = dask_batch.connect(None, local_workers, connect_timeout_s)
    elif not primaries:
        dask_batch.close(connection)
    progress.start(len(primaries) + n_alias, _note(tasks, result, len(primaries), n_alias))
    try:
        if not primaries:
            pass
        elif executor == "serial":
            _run_serial(chunks(primaries, batch), recorder.finished, recorder.state, progress, cache_dir)
        else:
            dask_batch.run(
                chunks(primaries, batch),
                recorder.finished,
                recorder.state,
                progress,
                connection,
                scheduler,
                cache_dir,
                no_worker_timeout_s,
            )
    except KeyboardInterrupt:
        result.interrupted = True
    except BatchStopped as exc:
        result.stopped = str(exc)
    finally:
        progress.stop()
        recorder.table.close(result.failed)  # every run of the batch, re-read from its folder
    return result


def _triage(tasks: list[Task], result: BatchResult, reuse: bool) -> tuple[list[Task], dict]:
    """The runs to do, in the order of their compile structure (primaries), and for each
    (config key, run index) the other tasks of the same run that will copy it (aliases). Into
    result: the complete runs (skipped), the damaged ones (redone), and the runs copied now from an
    identical complete run elsewhere (reused, where reuse)."""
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
    return primaries, aliases


def _note(tasks: list[Task], result: BatchResult, n_primaries: int, n_alias: int) -> str:
    """The progress line's note: how many runs there are, complete, copied and to do."""
    if not n_primaries:
        return f"nothing to do: {len(tasks)} runs complete" + (
            f" ({len(result.reused)} of them copied from identical runs now)" if result.reused else ""
        )
    return (
        f"{len(tasks)} runs: {len(result.skipped)} already complete, {len(result.reused)} copied from identical "
        f"runs, {n_primaries + n_alias} to do" + (f" ({n_alias} by copying an identical run)" if n_alias else "")
    )


@dataclass
class _Recorder:
    """The driver's side of a batch: each finished run written (with its provenance) or failed,
    the identical runs that follow it copied, the counts (state: done, failed, running, which the
    executors update too), the progress and the results table kept up to date."""

    result: BatchResult
    aliases: dict
    made: dict  # the batch's part of every run's provenance
    progress: NoProgress
    table: results_table.Writer
    state: dict = field(default_factory=lambda: {"done": 0, "failed": 0, "running": 0})

    def fail(self, t: Task, error: str, text: str) -> None:
        self.result.failed[t.label] = error
        self.state["failed"] += 1
        try:
            store.write_error(t.folder, text)
        except store.StoreError:
            pass  # already in the message of a write failure, or the run's own error
        self.progress.message(f"[red]failed[/] {t.label}: {error}")

    def finished(self, task: Task, status: RunStatus) -> None:
        followers = self.aliases.get((config_key(task.exp), task.run_index), [])
        if status.done:
            status.marker["provenance"] = provenance.of_run(self.made, status.host, status.chunk)
            try:
                store.write_run(
                    task.folder,
                    status.files,
                    status.marker,
                    lambda folder: folder_complete(folder, task.exp, checksums=True),
                )
            except store.StoreError as exc:
                status = failed(str(exc), f"{exc}\n")
        if status.done:
            self._done(task, followers)
        else:
            for t in [task] + followers:
                error = status.error if t is task else f"same config as {task.label}: {status.error}"
                self.fail(t, error, status.traceback or f"{error}\n")
        self.progress.update(self.state["done"], self.state["failed"], self.state["running"])
        self.table.record([task] + followers, self.result.failed)

    def _done(self, task: Task, followers: list[Task]) -> None:
        """A run written: it and the identical runs copied from it are done."""
        self.result.done.append(task)
        self.state["done"] += 1
        for alias in followers:
            try:
                copied = copy_run(task.folder, alias)
            except store.StoreError as exc:
                self.fail(alias, str(exc), f"{exc}\n")
                continue
            if copied:
                self.result.done.append(alias)
                self.state["done"] += 1
            else:
                self.fail(alias, f"{task.label} did not verify for copying", "")


def _copied(src, task: Task) -> bool:
    """copy_run, with a store that cannot be written reported as not copied (the run is done)."""
    try:
        return copy_run(src, task)
    except store.StoreError:
        return False


def chunks(tasks: list[Task], batch: int | None = None) -> list[list[Task]]:
    """The tasks (ordered by structure) in consecutive chunks of at most `batch` runs of one
    compile structure (runs.structure), each fused by one vmapped call (navbench.fusion.vmapped).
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
        interrupts.check()  # a signal whose KeyboardInterrupt CPython swallowed stops the batch here
        state["running"] = len(chunk)
        progress.update(state["done"], state["failed"], len(chunk))
        statuses = run_tasks(chunk, cache_dir)
        state["running"] = 0
        for t, status in zip(chunk, statuses):
            finished(t, status)
