"""`navbench import <source> ...`: logged data in another format written as a navbench
recording (docs/recordings.md), one sub-command per source format (navbench.imports)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from navbench.cli_args import _check_out, _fail

import_app = typer.Typer(no_args_is_help=True, pretty_exceptions_enable=False,
                         help="Convert logged data (a dataset, a ROS 2 bag) into a navbench recording.")


@import_app.command("onavdata", epilog="Example: navbench import onavdata "
                                       "'onavdata/data/HGuide n380/2021-04-27C-car-hill-drive' --out data/real/n380-car")
def onavdata(
    drive: Annotated[Path, typer.Argument(metavar="DRIVE", help="An HGuide n380 drive folder of the onavdata package.")],
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="The recording folder to write.")],
    max_heading_sigma_deg: Annotated[float, typer.Option(metavar="DEG", help="The reference starts at the n380's first "
                                                         "navigation epoch with a heading sigma of at most this.")] = 0.2,
):
    """An HGuide n380 drive (onavdata 0.2.5) as a recording: its IMU increments, GNSS fixes and,
    as the reference, the n380's own INS/GNSS solution (docs/real-data.md)."""
    from navbench import config
    from navbench.imports import onavdata as source

    _check_out(out)
    if not drive.is_dir():
        _fail(f"{drive}: not a folder")
    try:
        paths = source.write(drive, out, max_heading_sigma_deg)
    except config.ConfigError as exc:
        _fail(str(exc))
    for path in paths:
        typer.echo(f"wrote {path}")
