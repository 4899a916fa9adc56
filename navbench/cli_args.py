"""What the navbench commands share: the argument types with their plain metavars (CONFIG,
KEY=VALUE, RUNDIR), the one-line error exit and the --version callback."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

ConfigArg = Annotated[Path, typer.Argument(metavar="CONFIG", help="Experiment YAML file.")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", metavar="KEY=VALUE",
                                                     help="Override a key: a.b.c=value (repeatable).")]
RundirArg = Annotated[Path, typer.Argument(metavar="RUNDIR", help="An experiment's runs folder, e.g. runs/paper/table2.")]


def _version(value: bool):
    if value:
        from navbench import __version__

        typer.echo(f"navbench {__version__}")
        raise typer.Exit()


def _fail(msg: str, code: int = 2):
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)

