"""What the navbench commands share: the argument types with their plain metavars (CONFIG,
KEY=VALUE, KEY=V1,V2,..., RUNDIR), the one-line error exit (and an interrupted run's immediate
one), the check of an --out folder, the --version callback and the jobs of config files checked
before any run starts."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

ConfigArg = Annotated[Path, typer.Argument(metavar="CONFIG", help="Experiment YAML file.")]
SetOpt = Annotated[
    Optional[list[str]], typer.Option("--set", metavar="KEY=VALUE", help="Override a key: a.b.c=value (repeatable).")
]
GridOpt = Annotated[
    Optional[list[str]],
    typer.Option(
        "--grid",
        metavar="KEY=V1,V2,...",
        help="Sweep a key over values (repeatable: every combination), as --set sweep.grid.KEY=[V1,V2,...] does.",
    ),
]
RundirArg = Annotated[
    Path, typer.Argument(metavar="RUNDIR", help="An experiment's runs folder, e.g. runs/paper/table2.")
]


def print_version(value: bool):
    """The --version callback: print the version and exit."""
    if value:
        from navbench import __version__

        typer.echo(f"navbench {__version__}")
        raise typer.Exit()


def fail(msg: str, code: int = 2, now: bool = False):
    """The one-line error exit: 'error: msg' on stderr, exit status `code` (now: exit_now)."""
    typer.echo(f"error: {msg}", err=True)
    if now:
        exit_now(code)
    raise typer.Exit(code)


def exit_now(code: int):
    """Exit an interrupted run without the interpreter's teardown, which crashed (exit 139) after a
    signal cut a jitted loop short (issue 23 item 6; likely XLA's threads still running it). The
    batch has closed its cluster and left nothing partial by now."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def check_out(out: Path) -> None:
    """A one-line error (exit 2) for an --out that cannot be a folder: an existing file, or a
    path under one (checked before anything is computed or written)."""
    if out.exists() and not out.is_dir():
        fail(f"--out {out}: exists and is not a folder")
    above = next((p for p in out.parents if p.exists()), None)
    if above is not None and not above.is_dir():
        fail(f"--out {out}: {above} is a file, not a folder")


def checked_jobs(cfgs: list[Path], overrides, grid=None) -> list[list]:
    """The jobs of each file (navbench.pipeline.batch_file.load), with the checks that need the trajectory
    (Beidou elevation mask) done once per distinct (trajectory, beidou, duration), or a replay's
    recording read and checked (navbench.recordings.replay: imports JAX, its sensors'), before any run starts.
    A bad config or recording is a one-line error naming the file, exit status 2."""
    import numpy as np

    from navbench import config
    from navbench.pipeline import batch_file
    from navbench.recordings import tracks
    from navbench.sensors import visibility

    try:
        per_file = [batch_file.load(cfg, overrides or [], grid or []) for cfg in cfgs]
        checked = set()
        for cfg, jobs in zip(cfgs, per_file):
            for e in [job.exp for job in jobs]:
                if e.recording is not None:
                    from navbench.recordings import replay

                    replay.streams(e)  # the recording's files, read once (navbench.recordings.recording.read)
                    continue
                key = (e.trajectory.model_dump_json(), e.beidou.model_dump_json(), e.duration_s)
                if key not in checked:
                    checked.add(key)
                    visibility.check(e, tracks.motion(e, np, str(cfg)), source=str(cfg))
    except config.ConfigError as exc:
        fail(str(exc))
    return per_file
