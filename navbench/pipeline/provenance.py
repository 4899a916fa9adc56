"""Where and how a run was made: metrics.json's "provenance" and the results table's
provenance.* columns (docs/pipeline.md, Run store). The batch's part (navbench's version, the git
commit of its source and whether tracked files were changed, the executor and batch layout) is
made once per batch on the driver, the host's part (Python, JAX, jaxlib and numpy versions, the
CPU, the CKF time update) once per process where the run ran. None of it enters a run's identity (runs.config_key)
or the files that `navbench verify` checks.
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import platform
import subprocess
import time
from pathlib import Path

SOURCE = Path(__file__).resolve().parent  # navbench's own source: its checkout's commit, not the cwd's


def git_state(source: Path = SOURCE) -> dict:
    """{"git_commit", "git_dirty"} of the git checkout holding `source`; both None where it is in
    none (an installed wheel: no subprocess then) or git cannot tell (no git, not a safe directory).
    Dirty: a tracked file differs from the commit (untracked configs and runs do not count)."""
    if not any((p / ".git").exists() for p in (source, *source.parents)):
        return {"git_commit": None, "git_dirty": None}
    try:

        def git(*args):
            return subprocess.run(
                ["git", "-C", str(source), *args], capture_output=True, text=True, timeout=10, check=True
            ).stdout

        return {
            "git_commit": git("rev-parse", "HEAD").strip(),
            "git_dirty": bool(git("status", "--porcelain", "--untracked-files=no").strip()),
        }
    except (OSError, subprocess.SubprocessError):
        return {"git_commit": None, "git_dirty": None}


def batch(executor: str, workers: int | None, runs_per_call: int) -> dict:
    """The driver's part, once per batch: navbench's version, git_state(), the executor
    (serial, local, dask), its worker processes (None: an existing cluster's) and --batch."""
    from navbench import __version__

    return {
        "navbench_version": __version__,
        **git_state(),
        "executor": executor,
        "workers": workers,
        "batch": runs_per_call,
    }


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            name = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), "")
    except OSError:
        name = ""
    return name or platform.processor() or platform.machine()


@functools.cache  # once per process: on the worker (or the serial driver) that runs
def host() -> dict:
    """The process's part: Python, JAX, jaxlib and numpy versions, the CPU and its core count, and
    the CKF time update its loops run ("native" or "jax": navbench.native.time_update)."""
    from navbench.native import time_update

    return {
        "python": platform.python_version(),
        "jax": _version("jax"),
        "jaxlib": _version("jaxlib"),
        "numpy": _version("numpy"),
        "cpu": _cpu(),
        "cpu_count": os.cpu_count(),
        "time_update": time_update.install(),
    }


def of_run(batch_part: dict, host_part: dict, chunk: dict) -> dict:
    """One run's provenance: the batch's part, the host's (host()), when the driver wrote it (UTC,
    ISO 8601) and its place in its vmapped call (chunk: chunk_runs, chunk_position)."""
    return {**batch_part, **host_part, "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **chunk}
