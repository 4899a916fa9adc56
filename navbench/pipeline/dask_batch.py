"""A batch's chunks on dask.distributed (navbench.pipeline.executors.run_batch's dask executor): connect to
an embedded LocalCluster on 127.0.0.1 or an existing scheduler, submit each chunk of runs as one
future of navbench.pipeline.execute.run_tasks, hand each run's status to the driver as its chunk is done,
submit again a chunk that dask cancels under a live scheduler, and stop in one line
(BatchStopped) when the scheduler is lost or no worker is left."""

from __future__ import annotations

import os
import time
import uuid
from concurrent.futures import CancelledError
from dataclasses import dataclass, field
from typing import Any

from navbench.pipeline import interrupts
from navbench.pipeline.execute import failed, run_tasks


class BatchStopped(RuntimeError):
    """The batch cannot go on (scheduler lost, no live workers); the message is one line."""


class SchedulerUnreachable(BatchStopped):
    """--scheduler names no scheduler that answers (or is malformed)."""


QUIET_LOGGERS = (
    "distributed",
    "distributed.client",
    "distributed.gc",
    "tornado",
    "tornado.application",
)  # dask's defaults


def connect(scheduler: str | None, workers: int | None, connect_timeout_s: float):
    """(cluster, client): a LocalCluster of `workers` single-threaded processes on 127.0.0.1 and its
    client, or (None, a client of `scheduler`); SchedulerUnreachable when that does not answer."""
    import logging

    from distributed import Client, LocalCluster

    # faults (a lost scheduler, an interrupt, a killed worker) are reported in one line, not by dask's logs:
    # silenced here, and in the local cluster's worker processes, which read DASK_LOGGING when they start
    for name in ["distributed", "tornado", *logging.root.manager.loggerDict]:
        if name.split(".")[0] in ("distributed", "tornado"):
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    if not scheduler:
        os.environ.setdefault("DASK_LOGGING", repr(dict.fromkeys(QUIET_LOGGERS, "critical")))
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.CRITICAL,
        )
        return cluster, Client(cluster)
    try:
        return None, Client(scheduler, timeout=f"{connect_timeout_s}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SchedulerUnreachable(
            f"--scheduler {scheduler}: no dask scheduler answered within {connect_timeout_s:g} s ({type(exc).__name__})"
        ) from None


def _lost(client) -> bool:
    return client.status not in ("running", "newly-created")


def _scheduler_errors() -> tuple:
    """What the dask client raises when its scheduler is gone: a closed comm (CommClosedError, an
    OSError), a future cancelled under it, or a client already closed (ClosedClientError)."""
    from distributed.client import ClosedClientError

    return OSError, CancelledError, ClosedClientError


def _scheduler_lost(where: str, left: int, exc: BaseException | None = None) -> BatchStopped:
    why = f" ({type(exc).__name__})" if exc is not None else ""
    return BatchStopped(f"lost the dask scheduler at {where}{why}: {left} run(s) left not done")


def _statuses(fut, n_runs: int) -> list:
    """The statuses of a done chunk's runs: its result, or its error for each run when the worker
    died (KilledWorker after the scheduler's retries). Fetching either talks to the scheduler."""
    if fut.status == "finished":
        return fut.result()
    exc = fut.exception()
    return [failed(f"{type(exc).__name__}: {exc}")] * n_runs


SCHEDULER_GONE = ("scheduler-connection-lost", "scheduler-restart")  # dask's reasons for a cancel by a lost scheduler
RESUBMITS = 3  # how often a chunk that dask cancels under a live scheduler is submitted again


def _cancel_reason(fut) -> str:
    """Why dask cancelled a future (FutureCancelledError.reason, raised by its result)."""
    try:
        fut.result()
    except CancelledError as exc:
        return getattr(exc, "reason", "unknown")
    return "unknown"


@dataclass
class _Chunks:
    """A batch's chunks on a dask client: each future's chunk and (index, attempt), each key's
    number of runs (the running count), and when a worker was last seen alive."""

    chunked: list
    client: Any
    where: str  # the scheduler's address, or "the local cluster"
    cache_dir: Any
    no_worker_timeout_s: float
    batch: str = field(default_factory=lambda: uuid.uuid4().hex[:8])
    futures: dict = field(default_factory=dict)
    placed: dict = field(default_factory=dict)
    keys: dict = field(default_factory=dict)
    lost: tuple = field(default_factory=_scheduler_errors)  # at submission or fetching a result: one line
    last_poll: float = 0.0
    workers_seen: float = 0.0

    def left(self) -> int:
        """The runs of the chunks not collected yet."""
        return sum(map(len, self.futures.values()))

    def submit(self, i: int, attempt: int, left: int) -> None:
        """Submit chunk i (again, for attempt > 0) as one future of run_tasks."""
        chunk = self.chunked[i]
        try:
            key = f"navbench-{self.batch}-{i:05d}-{chunk[0].folder.name}" + (f"-{attempt}" if attempt else "")
            fut = self.client.submit(
                run_tasks, chunk, self.cache_dir, key=key, priority=len(self.chunked) - i, pure=False
            )
        except self.lost as exc:
            raise _scheduler_lost(self.where, left, exc) from None
        self.futures[fut], self.placed[fut], self.keys[fut.key] = chunk, (i, attempt), len(chunk)

    def submit_all(self) -> None:
        """Submit every chunk; the wait for a live worker starts now."""
        for i in range(len(self.chunked)):
            self.submit(i, 0, sum(map(len, self.chunked)))
        self.workers_seen = time.monotonic()

    def collect_done(self, finished) -> None:
        """Hand the runs of each done chunk to `finished`, up to one that the scheduler's loss
        cancelled (not a failure of its runs: run then stops the batch)."""
        for fut in [f for f in self.futures if f.done()]:
            if fut.status != "finished" and _lost(self.client):
                break
            self._collect(fut, finished)

    def _collect(self, fut, finished) -> None:
        """A done chunk's statuses to `finished`; one dask cancelled under a live scheduler
        submitted again, up to RESUBMITS times, its runs failed after that."""
        left = self.left()
        try:
            reason = _cancel_reason(fut) if fut.status == "cancelled" else ""
            if reason in SCHEDULER_GONE:
                raise _scheduler_lost(self.where, left, CancelledError(reason))
            statuses = _statuses(fut, len(self.futures[fut])) if not reason else None
        except self.lost as exc:
            raise _scheduler_lost(self.where, left, exc) from None
        chunk, (i, attempt) = self.futures.pop(fut), self.placed.pop(fut)
        fut.release()  # the driver holds the runs now; dask may forget them
        if reason and attempt < RESUBMITS:
            self.submit(i, attempt + 1, left)
            return
        cancelled = failed(f"cancelled by dask ({reason}), {attempt + 1} times")
        for task, status in zip(chunk, statuses or [cancelled] * len(chunk)):
            finished(task, status)

    def watch(self, state, progress) -> None:
        """Once a second: the runs running for the progress line, and BatchStopped when no worker
        has lived for no_worker_timeout_s."""
        if time.monotonic() - self.last_poll <= 1.0:
            return
        self.last_poll = time.monotonic()
        try:
            nthreads = self.client.nthreads()
            state["running"] = sum(
                sum(sorted((self.keys[k] for k in ks if k in self.keys), reverse=True)[: nthreads.get(w, 1)])
                for w, ks in self.client.processing().items()
            )
        except Exception:  # noqa: BLE001  (a progress count is not worth failing the batch)
            nthreads = {"?": 1}
        if nthreads:
            self.workers_seen = self.last_poll
        elif self.last_poll - self.workers_seen > self.no_worker_timeout_s:
            raise BatchStopped(
                f"no live dask worker at {self.where} for {self.no_worker_timeout_s:g} s: "
                f"{self.left()} run(s) left not done"
            )
        progress.update(state["done"], state["failed"], state["running"])


def run(chunked, finished, state, progress, connection, scheduler, cache_dir, no_worker_timeout_s=60.0) -> None:
    """Run the chunks on dask: each a future; a chunk dask cancels while its scheduler is alive
    (it forgot the task, as after a worker's death) is submitted again, up to RESUBMITS times,
    and its runs fail after that; a lost scheduler stops the batch in one line (BatchStopped)."""
    cluster, client = connection
    try:
        chunks = _Chunks(chunked, client, scheduler or "the local cluster", cache_dir, no_worker_timeout_s)
        chunks.submit_all()
        while chunks.futures:
            time.sleep(0.2)
            interrupts.check()
            chunks.collect_done(finished)
            if _lost(client):
                raise _scheduler_lost(chunks.where, chunks.left())
            chunks.watch(state, progress)
        state["running"] = 0
        progress.update(state["done"], state["failed"], 0)
    finally:
        close(connection)


def close(connection) -> None:
    """Close a (cluster, client) pair of connect; None: nothing to close."""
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
