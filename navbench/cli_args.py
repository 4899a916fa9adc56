"""What the navbench commands share: the argument types with their plain metavars (CONFIG,
KEY=VALUE, KEY=V1,V2,..., RUNDIR), the one-line error exit (and an interrupted run's immediate
one), the check of an --out folder and the --version callback."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

ConfigArg = Annotated[Path, typer.Argument(metavar="CONFIG", help="Experiment YAML file.")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", metavar="KEY=VALUE",
                                                     help="Override a key: a.b.c=value (repeatable).")]
GridOpt = Annotated[Optional[list[str]], typer.Option("--grid", metavar="KEY=V1,V2,...",
                                                      help="Sweep a key over values (repeatable: every combination), "
                                                           "as --set sweep.grid.KEY=[V1,V2,...] does.")]
RundirArg = Annotated[Path, typer.Argument(metavar="RUNDIR", help="An experiment's runs folder, e.g. runs/paper/table2.")]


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
