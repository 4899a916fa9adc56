"""Fault tests of the pipeline (issue 13): worker kills after completion and during a run, driver
kill -9 (one run at a time and in chunks), SIGTERM, two drivers on one store, damaged files in
complete runs, no live workers, an unreachable scheduler, every way dask shows a lost scheduler
(a fake client), a run folder that cannot be written (the scheduler killed mid-batch:
tests/test_cluster.py, on its standalone cluster). Each asserts that no complete run is lost, the
exit code and the one-line message, and that a rerun completes exactly the rest.

Runs are 120 s of the paper's scenario (about 3 s each once compiled), 4-6 per batch; every
cluster listens on 127.0.0.1 only, every subprocess is bounded in time and killed at the end.
"""

import errno
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
import yaml

from helpers import SHORT_RUN, navbench
from navbench import store
from navbench.pipeline import batch_file, runs
from navbench.pipeline.execute import RunStatus


def config(path: Path, name: str, n: int, **keys) -> Path:
    path = path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({**SHORT_RUN, "name": name, "monte_carlo": n, **keys}, sort_keys=False))
    return path


class Procs:
    """Processes started by a test (and their children), all killed at the end."""

    def __init__(self):
        self.procs: list[subprocess.Popen] = []
        self.seen: set = set()

    def start(self, args, env, cwd=None, log: Path | None = None) -> subprocess.Popen:
        out = open(log, "w") if log else subprocess.DEVNULL
        p = subprocess.Popen(
            args, env=env, cwd=cwd, stdout=out, stderr=subprocess.STDOUT if log else subprocess.DEVNULL
        )
        self.procs.append(p)
        return p

    def children(self, p) -> list[psutil.Process]:
        try:
            kids = psutil.Process(p.pid).children(recursive=True)
        except psutil.NoSuchProcess:
            return []
        self.seen.update(kids)
        return kids

    def workers(self, p) -> list[psutil.Process]:
        return [k for k in self.children(p) if "spawn_main" in " ".join(_cmdline(k))]

    def close(self):
        for p in self.procs:
            self.children(p)
        for p in self.procs:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=30)
        for k in self.seen:
            try:
                k.kill()
            except psutil.NoSuchProcess:
                pass


def _cmdline(p) -> list[str]:
    try:
        return p.cmdline()
    except (psutil.NoSuchProcess, psutil.ZombieProcess):
        return []


@pytest.fixture
def procs():
    ps = Procs()
    yield ps
    ps.close()


def tasks_of(cfg: Path, out: Path):
    return runs.plan(batch_file.load(cfg), out)


def complete(tasks) -> list:
    return [t for t in tasks if runs.is_complete(t, checksums=True)]


def inodes(tasks) -> dict:
    """metrics.json's (inode, mtime) of every complete run: unchanged means never rewritten."""
    out = {}
    for t in complete(tasks):
        st = (t.folder / "metrics.json").stat()
        out[t.folder.name] = (st.st_ino, st.st_mtime_ns)
    return out


def wait_for(cond, proc=None, timeout=240.0, what="the batch"):
    t0 = time.monotonic()
    while not cond():
        assert proc is None or proc.poll() is None, f"{what} ended early"
        assert time.monotonic() - t0 < timeout, f"{what} made no progress"
        time.sleep(0.05)


def no_partial(folder: Path) -> None:
    assert not [p for p in folder.rglob("*") if p.name.endswith(".tmp")], "a partial file or folder was left"


def one_line(stderr: str, needle: str) -> str:
    lines = [line for line in stderr.splitlines() if needle in line]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


def rerun_does_the_rest(cfg, out, env, before: dict, n: int, executor="serial"):
    """A rerun completes exactly the runs not complete and leaves the complete ones untouched."""
    tasks = tasks_of(cfg, out)
    proc = navbench("run", cfg, "--executor", executor, "--out", out, env=env)
    assert proc.returncode == 0, proc.stderr
    assert f"{n - len(before)} done, {len(before)} already complete" in proc.stderr, proc.stderr
    assert len(complete(tasks)) == n
    assert {k: v for k, v in inodes(tasks).items() if k in before} == before
    no_partial(out)


# ------------------------------------------------------------------------------------ workers


@pytest.mark.slow
def test_worker_killed_after_completion_and_during_a_run(tmp_path, env, procs):
    """kill -9 a worker once runs are complete (the one holding finished results) and again while
    runs are going: no complete run is deleted or rewritten, every run ends complete."""
    n, out = 6, tmp_path / "runs"
    cfg = config(tmp_path, "wk", n)
    tasks = tasks_of(cfg, out)
    driver = procs.start(
        [sys.executable, "-m", "navbench", "run", cfg, "--workers", "2", "--out", out], env, log=tmp_path / "driver.log"
    )
    wait_for(lambda: len(complete(tasks)) >= 2, driver)
    first = inodes(tasks)
    workers = procs.workers(driver)
    assert len(workers) == 2
    for w in workers[:1]:
        w.kill()  # it has finished (and returned) runs and is in the middle of the next one
    wait_for(lambda: len(complete(tasks)) >= len(first) + 1, driver)
    later = procs.workers(driver)
    if later:
        later[-1].kill()  # a worker started by its nanny, killed during its run
    rc = driver.wait(timeout=300)
    log = (tmp_path / "driver.log").read_text()
    assert rc == 0, log
    assert len(complete(tasks)) == n
    now = inodes(tasks)
    assert {k: now[k] for k in first} == first, "a complete run was rewritten"
    no_partial(out)
    rerun_does_the_rest(cfg, out, env, now, n)


# ------------------------------------------------------------------------------------ the driver


@pytest.mark.slow
@pytest.mark.parametrize("batch", [1, 4])
def test_driver_kill_9_then_rerun_completes_the_rest(tmp_path, env, procs, batch):
    """kill -9 of the driver, one run at a time and in chunks of 4 (killed between the runs of a
    written chunk): every run is complete or absent, a rerun does the rest and removes what the
    killed driver left."""
    n, out = 5, tmp_path / "runs"
    cfg = config(tmp_path, "dk", n)
    tasks = tasks_of(cfg, out)
    driver = procs.start(
        [sys.executable, "-m", "navbench", "run", cfg, "--executor", "serial", "--batch", str(batch), "--out", out], env
    )
    wait_for(lambda: len(complete(tasks)) >= 2, driver)
    driver.kill()
    driver.wait(timeout=30)
    before = inodes(tasks)
    assert 2 <= len(before) < n
    for t in tasks:  # the others hold no marker: a folder is complete or absent
        assert t.folder.name in before or not (t.folder / "metrics.json").exists()
    rerun_does_the_rest(cfg, out, env, before, n)  # and removes the killed driver's hidden folder


@pytest.mark.slow
@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)], ids=["sigterm", "sigint"])
def test_signal_reports_the_runs_on_disk(tmp_path, env, procs, sig, code):
    n, out = 5, tmp_path / "runs"
    cfg = config(tmp_path, "sg", n)
    tasks = tasks_of(cfg, out)
    driver = subprocess.Popen(
        [sys.executable, "-m", "navbench", "run", str(cfg), "--workers", "2", "--out", str(out)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    procs.procs.append(driver)
    wait_for(lambda: len(complete(tasks)) >= 2, driver)
    procs.children(driver)
    driver.send_signal(sig)
    _, err = driver.communicate(timeout=120)
    assert driver.returncode == code, err
    before = inodes(tasks)
    line = one_line(err, "interrupted:")
    assert f"interrupted: {len(before)} of {n} complete on disk, {n - len(before)} left" in line, err
    assert "Traceback" not in err
    time.sleep(1.0)
    assert not [k for k in procs.seen if k.is_running() and k.status() != psutil.STATUS_ZOMBIE], "workers left running"
    no_partial(out)
    if len(before) < n:
        rerun_does_the_rest(cfg, out, env, before, n)


def _stderr_lines(proc) -> list[str]:
    """proc's stderr lines as they come (a reader thread appends them)."""
    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline, "")), daemon=True).start()
    return lines


@pytest.mark.slow
def test_repeated_interrupts_of_a_serial_batch_at_random_moments(tmp_path, env, procs):
    """Issue 23 item 6 (one SIGINT in three once ended in a segmentation fault, exit 139): a serial
    batch interrupted at seeded random moments once it has begun (while JAX compiles and runs),
    some times twice in quick succession, exits 130 with its one line and no traceback every time,
    leaves nothing partial, and the reruns complete the rest without rewriting a complete run."""
    n, out, rng = 8, tmp_path / "runs", random.Random(23)
    cfg = config(tmp_path, "si", n, duration_s=1200.0)  # 2-3 s a run once compiled: the moments fall inside the batch
    tasks = tasks_of(cfg, out)
    for attempt in range(5):
        before = inodes(tasks)
        if len(before) == n:
            break
        driver = subprocess.Popen(
            [sys.executable, "-m", "navbench", "run", str(cfg), "--executor", "serial", "--out", str(out)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        procs.procs.append(driver)
        lines = _stderr_lines(driver)
        wait_for(lambda: any("to do" in line for line in lines), driver, what=f"attempt {attempt}")
        time.sleep(rng.uniform(0.0, 6.0))
        if driver.poll() is not None:  # it finished first: nothing left to interrupt
            assert driver.returncode == 0, "".join(lines)
            break
        driver.send_signal(signal.SIGINT)
        if rng.random() < 0.5:
            time.sleep(rng.uniform(0.0, 0.3))
            driver.send_signal(signal.SIGINT)
        driver.wait(timeout=120)
        time.sleep(0.2)  # the reader's last lines
        err = "".join(lines)
        assert driver.returncode == 130, (attempt, driver.returncode, err)
        assert "Exception ignored" not in err, err
        one_line(err, "interrupted:")
        no_partial(out)
        assert {k: v for k, v in inodes(tasks).items() if k in before} == before
    before = inodes(tasks_of(cfg, out))
    if len(before) < n:
        rerun_does_the_rest(cfg, out, env, before, n)


@pytest.mark.slow
def test_two_drivers_on_one_store(tmp_path, env, procs):
    n, out = 4, tmp_path / "runs"
    cfg = config(tmp_path, "two", n)
    a = procs.start(
        [sys.executable, "-m", "navbench", "run", cfg, "--executor", "serial", "--out", out],
        env,
        log=tmp_path / "a.log",
    )
    b = procs.start(
        [sys.executable, "-m", "navbench", "run", cfg, "--executor", "serial", "--out", out],
        env,
        log=tmp_path / "b.log",
    )
    assert a.wait(timeout=300) == 0, (tmp_path / "a.log").read_text()
    assert b.wait(timeout=300) == 0, (tmp_path / "b.log").read_text()
    tasks = tasks_of(cfg, out)
    assert len(complete(tasks)) == n  # whoever wrote last, every run verifies (checksums)
    no_partial(out)
    rerun_does_the_rest(cfg, out, env, inodes(tasks), n)


# ------------------------------------------------------------------------------------ damaged runs


@pytest.mark.slow
def test_truncated_and_garbled_files_are_found_and_redone(tmp_path, env):
    n, out = 4, tmp_path / "runs"
    cfg = config(tmp_path, "dm", n)
    assert navbench("run", cfg, "--executor", "serial", "--out", out, env=env).returncode == 0
    tasks = tasks_of(cfg, out)
    mcap = tasks[0].folder / "log.mcap"
    mcap.write_bytes(os.urandom(mcap.stat().st_size))  # same size: only the checksum finds it
    npz = tasks[1].folder / "series.npz"
    npz.write_bytes(npz.read_bytes()[:100])  # truncated: the size finds it
    marker = tasks[2].folder / "metrics.json"
    marker.write_text(marker.read_text()[:50])  # a truncated marker
    table = navbench("table", out / "dm", env=env)
    assert table.returncode == 2 and "Traceback" not in table.stderr
    assert len(table.stderr.splitlines()) == 1 and tasks[1].folder.name in table.stderr, table.stderr
    verify = navbench("verify", out / "dm", env=env)
    assert verify.returncode == 1, verify.stderr
    for t, name in ((tasks[0], "log.mcap"), (tasks[1], "series.npz"), (tasks[2], "metrics.json")):
        assert str(t.folder / name) in verify.stderr, verify.stderr
    assert "4 run(s) checked, 3 damaged" in verify.stderr
    good = {tasks[3].folder.name: inodes(tasks)[tasks[3].folder.name]}
    rerun = navbench("run", cfg, "--executor", "serial", "--out", out, env=env)
    assert rerun.returncode == 0, rerun.stderr
    assert "3 done, 1 already complete" in rerun.stderr and "3 damaged and redone" in rerun.stderr, rerun.stderr
    assert inodes(tasks)[tasks[3].folder.name] == good[tasks[3].folder.name]
    assert navbench("verify", out / "dm", env=env).returncode == 0
    assert navbench("table", out / "dm", env=env).returncode == 0


def test_reused_runs_are_copied_verified(tmp_path, env):
    out = tmp_path / "runs"
    a, b = config(tmp_path, "ra", 2), config(tmp_path, "rb", 2)
    proc = navbench("run", a, b, "--executor", "serial", "--out", out, env=env)
    assert proc.returncode == 0, proc.stderr
    for t in tasks_of(b, out):
        assert runs.is_complete(t, checksums=True)
        assert json.loads((t.folder / "metrics.json").read_text())["reused_from"]
    assert navbench("verify", out / "ra", out / "rb", env=env).returncode == 0


# ------------------------------------------------------------------------------------ clusters


def _scheduler(procs, tmp_path, env):
    sfile = tmp_path / "scheduler.json"
    sched = procs.start(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--dashboard-address",
            "127.0.0.1:0",
            "--scheduler-file",
            str(sfile),
        ],
        env,
        log=tmp_path / "scheduler.log",
    )
    wait_for(lambda: sfile.exists() and sfile.stat().st_size > 0, sched, timeout=60, what="the scheduler")
    return sched, json.loads(sfile.read_text())["address"], sfile


@pytest.mark.slow
def test_no_live_worker_stops_the_batch(tmp_path, env, procs):
    _, address, _ = _scheduler(procs, tmp_path, env)
    cfg, out = config(tmp_path, "nw", 2), tmp_path / "runs"
    t0 = time.monotonic()
    proc = navbench(
        "run", cfg, "--scheduler", address, "--out", out, "--no-worker-timeout-s", "3", env=env, timeout=120
    )
    assert proc.returncode == 3, proc.stderr
    line = one_line(proc.stderr, "error: ")
    assert "no live dask worker" in line and "3 s" in line and "2 run(s) left" in line, proc.stderr
    assert time.monotonic() - t0 < 60


class _Future:
    """A dask future as _run_dask sees it: done, with a status, a result and an exception."""

    def __init__(self, key, chunk, status, fetch):
        self.key, self.chunk, self.status, self._fetch = key, chunk, status, fetch

    def done(self):
        return True

    def result(self):
        return self._fetch()

    def exception(self):
        return self._fetch()

    def release(self):
        pass


class _Client:
    """A client whose scheduler is lost, one of the ways dask shows it, after the first chunk."""

    def __init__(self, loss):
        self.loss, self.status, self.submitted = loss, "running", 0

    def submit(self, fn, chunk, cache_dir, key, priority, pure):
        if self.loss == "before-submission":  # lost while the driver verified the complete runs
            from distributed.client import ClosedClientError

            self.status = "closed"
            raise ClosedClientError("Client is closed. Can't send update-graph message.")
        self.submitted += 1
        if self.submitted == 1:
            return _Future(key, chunk, "finished", lambda: [RunStatus(True, marker={"ok": "marker"})] * len(chunk))
        if self.loss == "gather":  # done on the scheduler, then lost while the driver fetches the result
            from distributed.comm.core import CommClosedError

            def fetch():
                raise CommClosedError("in <TCP (closed) ConnectionPool.gather>: ConnectionResetError")

            return _Future(key, chunk, "finished", fetch)
        if self.loss == "cancelled":  # cancelled by the lost scheduler before the client says it is lost
            from distributed.client import FutureCancelledError

            def fetch():
                raise FutureCancelledError(key, "scheduler-connection-lost")

            return _Future(key, chunk, "cancelled", fetch)
        self.status = "closed"  # the client already knows
        return _Future(key, chunk, "cancelled", lambda: None)

    def nthreads(self):
        return {"w": 1}

    def processing(self):
        return {"w": []}

    def close(self, timeout):
        pass


@pytest.mark.parametrize("loss", ["before-submission", "gather", "cancelled", "closed"])
def test_every_way_a_lost_scheduler_shows_stops_the_batch_in_one_line(tmp_path, loss):
    """However dask reports the scheduler's loss (a client closed before the runs are submitted,
    an OSError fetching a result that was done, a future cancelled under a client still running, a
    closed client), the batch stops with BatchStopped and its one line; a chunk finished before it
    is kept."""
    from navbench.pipeline import dask_batch, executors

    tasks = runs.plan(batch_file.load(config(tmp_path, "lost", 3)), tmp_path / "runs")
    got = []
    with pytest.raises(dask_batch.BatchStopped) as stopped:
        dask_batch.run(
            executors.chunks(tasks, 1),
            lambda t, s: got.append((t.run_index, s.done)),
            {"done": 0, "failed": 0, "running": 0},
            executors.NoProgress(),
            (None, _Client(loss)),
            "tcp://127.0.0.1:1",
            None,
        )
    message = str(stopped.value)
    assert "\n" not in message and message.startswith("lost the dask scheduler at tcp://127.0.0.1:1"), message
    first = [] if loss == "before-submission" else [(0, True)]
    assert message.endswith(f" {3 - len(first)} run(s) left not done"), message
    assert got == first


class _ForgettingClient(_Client):
    """A live scheduler that cancels ("already forgotten", as after a worker's death) the first
    `forgets` submissions of chunk 1, and runs everything else."""

    def __init__(self, forgets):
        super().__init__("none")
        self.forgets, self.keys = forgets, []

    def submit(self, fn, chunk, cache_dir, key, priority, pure):
        from distributed.client import FutureCancelledError

        self.keys.append(key)
        if chunk[0].run_index == 1 and self.forgets:
            self.forgets -= 1

            def fetch():
                raise FutureCancelledError(key, "already forgotten")

            return _Future(key, chunk, "cancelled", fetch)
        return _Future(key, chunk, "finished", lambda: [RunStatus(True, marker={"ok": "marker"})] * len(chunk))


@pytest.mark.parametrize("forgets", [1, 4])
def test_a_chunk_dask_cancels_under_a_live_scheduler_is_submitted_again(tmp_path, forgets):
    """A future dask cancels while its scheduler is alive (a worker killed while it held the chunk
    made test_worker_killed_after_completion_and_during_a_run fail now and then: its runs were
    reported failed) is submitted again under a new key, up to dask_batch.RESUBMITS times; after
    that its runs fail with dask's reason, and the other chunks complete either way."""
    from navbench.pipeline import dask_batch, executors

    tasks = runs.plan(batch_file.load(config(tmp_path, "forgot", 3)), tmp_path / "runs")
    got, client = [], _ForgettingClient(forgets)
    dask_batch.run(
        executors.chunks(tasks, 1),
        lambda t, s: got.append((t.run_index, s.done, s.error)),
        {"done": 0, "failed": 0, "running": 0},
        executors.NoProgress(),
        (None, client),
        None,
        None,
    )
    again = min(forgets, dask_batch.RESUBMITS)
    assert len(client.keys) == 3 + again and len(set(client.keys)) == len(client.keys)
    if forgets <= dask_batch.RESUBMITS:
        assert sorted(got) == [(k, True, "") for k in range(3)]
    else:
        failed = "cancelled by dask (already forgotten), 4 times"
        assert sorted(got) == [(0, True, ""), (1, False, failed), (2, True, "")]


def _log_errors() -> int:
    """On a worker: log an error as dask would (a failed heartbeat, a tornado callback); the least
    level its loggers let through."""
    import logging

    for name in ("distributed.worker", "distributed.nanny", "tornado.application"):
        logging.getLogger(name).error("navbench-test: dask log line from %s", name)
    return min(logging.getLogger(n).getEffectiveLevel() for n in ("distributed.worker", "tornado.application"))


def test_the_local_clusters_workers_write_no_dask_log_lines(monkeypatch, capfd):
    """The class behind dask tracebacks in a run's stderr (heartbeats failing as the local cluster
    closes on an interrupt): the worker processes' dask and tornado loggers let nothing through,
    seen at the file descriptor the workers inherit."""
    import logging

    from navbench.pipeline import dask_batch

    monkeypatch.delenv("DASK_LOGGING", raising=False)
    connection = dask_batch.connect(None, 1, 10.0)
    try:
        levels = connection[1].run(_log_errors)
    finally:
        dask_batch.close(connection)
    assert levels and all(level > logging.ERROR for level in levels.values()), levels
    assert "navbench-test" not in capfd.readouterr().err


def test_unreachable_scheduler_is_one_line(tmp_path, env):
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cfg, out = config(tmp_path, "ur", 2), tmp_path / "runs"
    proc = navbench("run", cfg, "--scheduler", f"tcp://127.0.0.1:{port}", "--out", out, env=env, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "no dask scheduler answered" in proc.stderr, (
        proc.stderr
    )
    assert not out.exists()


# ------------------------------------------------------------------------------------ write errors


def test_a_run_that_cannot_be_written_is_named_and_the_serial_batch_goes_on(tmp_path, env, monkeypatch):
    """A full disk (ENOSPC) while writing one run: the error names the path, the batch goes on
    with the next run, exit status 1, and a rerun does only that run."""
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    n, out = 3, tmp_path / "runs"
    cfg = config(tmp_path, "wr", n)
    tasks = tasks_of(cfg, out)
    blocked = tasks[1].folder.name
    real_rename = os.rename

    def rename(src, dst):
        if Path(dst).name == blocked:
            raise OSError(errno.ENOSPC, "No space left on device", str(dst))
        return real_rename(src, dst)

    monkeypatch.setattr(store.os, "rename", rename)
    monkeypatch.setenv("NAVBENCH_JAX_CACHE", env["NAVBENCH_JAX_CACHE"])
    res = CliRunner().invoke(cli.app, ["run", str(cfg), "--executor", "serial", "--out", str(out)])
    assert res.exit_code == 1, (res.stderr, res.exception)
    assert f"failed: wr/{blocked}: cannot write {out / 'wr' / blocked}: No space left on device" in res.stderr, (
        res.stderr
    )
    assert "2 done" in res.stderr and "1 failed" in res.stderr
    before = inodes(tasks)
    assert set(before) == {t.folder.name for t in tasks} - {blocked}
    no_partial(out)
    monkeypatch.setattr(store.os, "rename", real_rename)
    rerun_does_the_rest(cfg, out, env, before, n)


# ------------------------------------------------------------------------------------ the viewer


def test_view_binds_loopback_in_both_modes():
    from navbench.cli import viewer

    for web in (False, True):
        cmd = viewer.command(Path("x.rrd"), web, 9090, 9876)
        assert cmd[cmd.index("--bind") + 1] == "127.0.0.1"


@pytest.mark.slow
def test_view_stops_its_viewer_on_sigterm(tmp_path, env, procs):
    import socket

    cfg, out = config(tmp_path, "vw", 1), tmp_path / "runs"
    assert navbench("run", cfg, "--executor", "serial", "--out", out, env=env).returncode == 0
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    view = procs.start(
        [sys.executable, "-m", "navbench", "view", out / "vw" / "vw_r000", "--web", "--port", str(port)],
        env,
        log=tmp_path / "view.log",
    )

    def listening():
        found = []
        for q in [psutil.Process(view.pid)] + procs.children(view):
            try:
                found += [c.laddr for c in q.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
            except (psutil.NoSuchProcess, psutil.AccessDenied):
                pass
        return found

    wait_for(lambda: any(a.port == port for a in listening()), view, timeout=90, what="the viewer")
    assert all(a.ip == "127.0.0.1" for a in listening()), listening()
    viewer = procs.children(view)
    view.send_signal(signal.SIGTERM)
    assert view.wait(timeout=30) == 143
    time.sleep(0.5)
    assert not [k for k in viewer if k.is_running() and k.status() != psutil.STATUS_ZOMBIE], "the viewer kept serving"
