"""`navbench import <source> ...`: logged data in another format written as a navbench
recording (docs/recordings.md), one sub-command per source format (navbench.imports); and
`navbench export <format> ...`, a recording written in another format (a ROS 2 bag)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Callable, Optional

import typer

from navbench.cli.args import check_out, fail

import_app = typer.Typer(
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Convert logged data (a dataset, a ROS 2 bag) into a navbench recording.",
)

export_app = typer.Typer(
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Write a navbench recording in another format (a ROS 2 bag).",
)


def _written(exc: OSError) -> str:
    """The line of a failed write of --out (a store.StoreError names its file already)."""
    return str(exc) if exc.filename is None else f"cannot write {exc.filename}: {exc.strerror or exc}"


def _imported(out: Path, write: Callable[[], tuple[list[Path], list[str]]], folder: Optional[Path] = None) -> None:
    """Run an importer's write() of the recording --out (a source folder checked first): a line per
    file written and per thing it measured, or one error line (exit 2)."""
    from navbench.config import ConfigError

    check_out(out)
    if folder is not None and not folder.is_dir():
        fail(f"{folder}: not a folder")
    try:
        paths, measured = write()
    except ConfigError as exc:
        fail(str(exc))
    except OSError as exc:
        fail(_written(exc))
    for path in paths:
        typer.echo(f"wrote {path}")
    for line in measured:
        typer.echo(f"measured: {line}")


BagArg = Annotated[Path, typer.Argument(metavar="BAG", help="A ROS 2 bag: one .mcap file.")]
RecArg = Annotated[Path, typer.Argument(metavar="REC", help="A recording folder (docs/recordings.md).")]


@import_app.command(
    "onavdata",
    epilog="Example: navbench import onavdata "
    "'onavdata/data/HGuide n380/2021-04-27C-car-hill-drive' --out data/real/n380-car",
)
def onavdata(
    drive: Annotated[
        Path, typer.Argument(metavar="DRIVE", help="An HGuide n380 drive folder of the onavdata package.")
    ],
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="The recording folder to write.")],
    max_heading_sigma_deg: Annotated[
        float,
        typer.Option(
            metavar="DEG",
            help="The reference starts at the n380's first navigation epoch with a heading sigma of at most this.",
        ),
    ] = 0.2,
):
    """An HGuide n380 drive (onavdata 0.2.5) as a recording: its IMU increments, GNSS fixes and,
    as the reference, the n380's own INS/GNSS solution (docs/real-data.md)."""
    from navbench.imports import onavdata as source

    _imported(out, lambda: source.write(drive, out, max_heading_sigma_deg), drive)


@import_app.command(
    "akit", epilog="Example: navbench import akit data/real/akit-src/Trajectory1 --out data/real/akit-traj1"
)
def akit(
    folder: Annotated[
        Path,
        typer.Argument(
            metavar="DIR",
            help="An A-KIT trajectory folder: IMU_trajectoryN.csv "
            "(commit bfab8a0's), GT_trajectoryN.csv, DVL_trajectoryN.csv (42af1b1's).",
        ),
    ],
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="The recording folder to write.")],
    imu_lag_s: Annotated[
        Optional[float],
        typer.Option(
            metavar="S",
            help="The IMU's lag against the GT (the sample "
            "stamped t + S is the GT's t; rounded to 0.01 s); default: "
            "measured.",
        ),
    ] = None,
    dvl_lag_s: Annotated[
        Optional[float],
        typer.Option(
            metavar="S",
            help="The DVL's lag against the GT (the sample "
            "stamped t is the GT's t + S; rounded to 0.01 s); default: "
            "measured.",
        ),
    ] = None,
):
    """An A-KIT AUV trajectory (Phins IMU, RDI DVL, Delph INS ground truth) as a recording, with
    the corrections of docs/real-data.md (re-timing, the IMU's y axis, the measured lags)."""
    from navbench.imports import akit as source

    _imported(out, lambda: source.write(folder, out, imu_lag_s, dvl_lag_s), folder)


@import_app.command("ros2", epilog="Example: navbench import ros2 sim.mcap --topics sim.topics.yaml --out rec")
def import_ros2(
    bag: BagArg,
    topics: Annotated[
        Path,
        typer.Option(
            "--topics",
            metavar="FILE",
            help="The topic map (YAML): the topic of each "
            "stream, the IMU rate, the reference's origin (docs/recordings.md).",
        ),
    ],
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="The recording folder to write (new or empty).")],
):
    """Convert a ROS 2 bag (MCAP: sensor_msgs/Imu, NavSatFix as bdfix, TwistWithCovarianceStamped as
    dvl, nav_msgs/Odometry as the reference) into a recording, checked as a replay reads it; written
    whole or not at all."""
    from navbench.imports import ros2

    _imported(out, lambda: (ros2.import_bag(bag, topics, out), []))


@export_app.command("ros2", epilog="Example: navbench export ros2 sim --out sim.mcap")
def export_ros2(
    rec: RecArg,
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            metavar="FILE",
            help="The bag to write (.mcap); its topic map goes beside it (FILE's stem + .topics.yaml).",
        ),
    ],
    time_origin_s: Annotated[
        int, typer.Option(metavar="S", help="The ROS time (s since 1970) of the recording's t_s = 0.")
    ] = 1_000_000_000,
):
    """Write a recording as a ROS 2 bag (MCAP, cdr messages, ros2msg schemas): the IMU as
    sensor_msgs/Imu (rates, FLU axes), bdfix as NavSatFix, dvl as TwistWithCovarianceStamped, the
    reference as nav_msgs/Odometry; and the topic map that imports it back. Beidou pseudo-ranges
    have no standard ROS 2 message and are left out (a note says so)."""
    from navbench.config import ConfigError
    from navbench.imports import ros2_export

    if out.is_dir():
        fail(f"--out {out}: is a folder, not a file")
    if time_origin_s < 0:
        fail(f"--time-origin-s: must be >= 0, got {time_origin_s}")
    try:
        paths, notes = ros2_export.export(rec, out, time_origin_s)
    except ConfigError as exc:
        fail(str(exc))
    except OSError as exc:
        fail(_written(exc))
    for note in notes:
        typer.echo(f"note: {note}", err=True)
    for path in paths:
        typer.echo(f"wrote {path}")
