"""`navbench import <source> ...`: logged data in another format written as a navbench
recording (docs/recordings.md), one sub-command per source format (navbench.imports)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from navbench.cli_args import _check_out, _fail

import_app = typer.Typer(no_args_is_help=True, pretty_exceptions_enable=False,
                         help="Convert logged data (a dataset, a ROS 2 bag) into a navbench recording.")


@import_app.command("akit", epilog="Example: navbench import akit data/real/akit-src/Trajectory1 --out data/real/akit-traj1")
def akit(
    folder: Annotated[Path, typer.Argument(metavar="DIR", help="An A-KIT trajectory folder: IMU_trajectoryN.csv "
                                           "(commit bfab8a0's), GT_trajectoryN.csv, DVL_trajectoryN.csv (42af1b1's).")],
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="The recording folder to write.")],
    imu_lag_s: Annotated[Optional[float], typer.Option(metavar="S", help="The IMU's lag against the GT (the sample "
                                                       "stamped t + S is the GT's t; rounded to 0.01 s); default: "
                                                       "measured.")] = None,
    dvl_lag_s: Annotated[Optional[float], typer.Option(metavar="S", help="The DVL's lag against the GT (the sample "
                                                       "stamped t is the GT's t + S; rounded to 0.01 s); default: "
                                                       "measured.")] = None,
):
    """An A-KIT AUV trajectory (Phins IMU, RDI DVL, Delph INS ground truth) as a recording, with
    the corrections of docs/real-data.md (re-timing, the IMU's y axis, the measured lags)."""
    from navbench import config
    from navbench.imports import akit as source

    _check_out(out)
    if not folder.is_dir():
        _fail(f"{folder}: not a folder")
    try:
        paths = source.write(folder, out, imu_lag_s, dvl_lag_s)
    except config.ConfigError as exc:
        _fail(str(exc))
    for path in paths:
        typer.echo(f"wrote {path}")
