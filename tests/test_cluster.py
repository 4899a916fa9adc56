"""Results come home from a real cluster (issue 14 item 5): a standalone `dask scheduler` and two
`dask worker` processes started in another folder (their cwd, HOME, TMPDIR and JAX cache all
there), a driver in its own folder with a relative --out. Every run folder must be complete
under the driver's --out (and the results table beside them), and nothing of a run may be left
anywhere under the workers' folder: the workers return each run's bytes and the driver writes them.
Then the scheduler is killed in the middle of another batch (issue 13's fault test).

Every socket listens on 127.0.0.1; every process is started in its own session and killed, by
its process group, at the end.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from helpers import SHORT_RUN
from navbench.pipeline import batch_file, runs

N = 4
SHORT = {**SHORT_RUN, "name": "cluster", "monte_carlo": N}
RUN_FILES = {
    "metrics.json",
    "series.npz",
    "log.mcap",
    "log.rrd",
    "config.yaml",
    "error.txt",
    "experiment.json",
    "results.parquet",
    "results.csv",
    ".metrics.json.pending",
}


def _dask(*args) -> list[str]:
    exe = Path(sys.executable).with_name("dask")
    return [str(exe), *args] if exe.exists() else [sys.executable, "-m", "dask", *args]


def _start(args, env, cwd, log: Path, started: list) -> subprocess.Popen:
    p = subprocess.Popen(
        args, env=env, cwd=cwd, stdout=open(log, "w"), stderr=subprocess.STDOUT, start_new_session=True
    )
    started.append(p)
    return p


def _wait(cond, proc, timeout_s, what):
    t0 = time.monotonic()
    while not cond():
        assert proc.poll() is None, f"{what} ended early"
        assert time.monotonic() - t0 < timeout_s, f"{what}: not ready after {timeout_s} s"
        time.sleep(0.1)


def _kill(started: list) -> None:
    for p in started:  # each in its own session: its process group holds its nanny's worker too
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait(timeout=30)


def _command(cfg: str, *args) -> list[str]:
    return [sys.executable, "-m", "navbench", "run", cfg, *args, "--out", "runs"]


DRIVER_ENV = {**os.environ, "NAVBENCH_JAX_CACHE": "off"}


def _driver(driver_dir: Path, cfg: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run(
        _command(cfg, *args), cwd=driver_dir, env=DRIVER_ENV, capture_output=True, text=True, timeout=240
    )


def _scheduler_lost(driver_dir: Path, address: str, sched, started: list) -> None:
    """The scheduler killed mid-batch: one line, exit 3, the complete runs stay untouched, and a
    serial rerun does exactly the rest."""
    (driver_dir / "lost.yaml").write_text(yaml.safe_dump({**SHORT, "name": "lost", "monte_carlo": 5, "seed": 7}))
    tasks = runs.plan(batch_file.load(driver_dir / "lost.yaml"), driver_dir / "runs")
    driver = subprocess.Popen(
        _command("lost.yaml", "--scheduler", address),
        cwd=driver_dir,
        env=DRIVER_ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    started.append(driver)
    _wait(lambda: any(runs.is_complete(t) for t in tasks), driver, 180, "the batch")
    sched.kill()
    _, err = driver.communicate(timeout=180)
    lines = [line for line in err.splitlines() if "error: " in line]
    assert driver.returncode == 3 and len(lines) == 1 and "Traceback" not in err, err
    assert "lost the dask scheduler" in lines[0] and "complete on disk" in lines[0], err
    before = {t.folder.name: (t.folder / "metrics.json").stat().st_ino for t in tasks if runs.is_complete(t)}
    assert 1 <= len(before) < len(tasks), before
    rerun = _driver(driver_dir, "lost.yaml", "--executor", "serial")
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(tasks) - len(before)} done, {len(before)} already complete" in rerun.stderr, rerun.stderr
    assert all(runs.is_complete(t, checksums=True) for t in tasks)
    assert {k: (driver_dir / "runs" / "lost" / k / "metrics.json").stat().st_ino for k in before} == before


def test_a_standalone_cluster_returns_every_run_to_the_driver(tmp_path):
    driver_dir, worker_dir, sched_dir = (tmp_path / d for d in ("driver", "workers", "scheduler"))
    for d in (driver_dir, worker_dir / "tmp", sched_dir):
        d.mkdir(parents=True)
    (driver_dir / "cluster.yaml").write_text(yaml.safe_dump(SHORT, sort_keys=False))
    worker_env = {
        **os.environ,
        "HOME": str(worker_dir),
        "TMPDIR": str(worker_dir / "tmp"),
        "NAVBENCH_JAX_CACHE": str(worker_dir / "jax-cache"),
    }
    sfile = sched_dir / "scheduler.json"
    started: list = []
    try:
        sched = _start(
            _dask(
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--dashboard-address",
                "127.0.0.1:0",
                "--scheduler-file",
                str(sfile),
            ),
            {**os.environ, "HOME": str(sched_dir)},
            sched_dir,
            sched_dir / "scheduler.log",
            started,
        )
        _wait(lambda: sfile.exists() and sfile.stat().st_size > 0, sched, 60, "the scheduler")
        address = json.loads(sfile.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        for i in range(2):
            _start(
                _dask(
                    "worker",
                    "--scheduler-file",
                    str(sfile),
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--host",
                    "127.0.0.1",
                    "--no-dashboard",
                ),
                worker_env,
                worker_dir,
                sched_dir / f"worker{i}.log",
                started,
            )
        proc = _driver(driver_dir, "cluster.yaml", "--scheduler", address)
        logs = "\n".join(f"{p.name}:\n{p.read_text()[-2000:]}" for p in sorted(sched_dir.glob("*.log")))
        assert proc.returncode == 0, proc.stderr + logs
        assert f"{N} done" in proc.stderr, proc.stderr

        # every run complete (checksums) under the driver's relative --out, and the results table beside them
        tasks = runs.plan(batch_file.load(driver_dir / "cluster.yaml"), driver_dir / "runs")
        assert len(tasks) == N and all(runs.is_complete(t, checksums=True) for t in tasks)
        exp_dir = driver_dir / "runs" / "cluster"
        assert sorted(p.name for p in exp_dir.iterdir() if p.is_dir()) == sorted(t.folder.name for t in tasks)
        assert (exp_dir / "results.parquet").is_file() and (exp_dir / "results.csv").is_file()
        pids = {json.loads((t.folder / "metrics.json").read_text())["run_id"] for t in tasks}
        assert pids == {t.folder.name for t in tasks}

        # nothing of a run anywhere under the workers' folder: only what dask, JAX's cache and the
        # libraries' per-user folders make; the runs' temporary log folders were removed
        everything = sorted(str(p.relative_to(worker_dir)) for p in worker_dir.rglob("*"))
        names = {t.folder.name for t in tasks} | {"cluster", "runs"}
        leaked = [
            p
            for p in everything
            if Path(p).name in RUN_FILES | names
            or Path(p).name.startswith("navbench-logs-")
            or Path(p).suffix in (".npz", ".mcap", ".rrd")
        ]
        assert not leaked, leaked
        top = {Path(p).parts[0] for p in everything}
        assert top <= {"tmp", "jax-cache", ".cache", ".config", ".local", "dask-scratch-space"}, everything
        assert {Path(p).parts[1] for p in everything if p.startswith("tmp/")} <= {"dask-scratch-space"}, everything
        assert any(p.startswith("jax-cache/") for p in everything), everything  # the workers did compile there

        again = _driver(driver_dir, "cluster.yaml", "--scheduler", address)
        assert again.returncode == 0 and f"0 done, {N} already complete" in again.stderr, again.stderr
        _scheduler_lost(driver_dir, address, sched, started)
    finally:
        _kill(started)
