"""`navbench import <source> ...`: logged data in another format written as a navbench
recording (docs/recordings.md), one sub-command per source format (navbench.imports)."""

from __future__ import annotations

import typer

import_app = typer.Typer(no_args_is_help=True, pretty_exceptions_enable=False,
                         help="Convert logged data (a dataset, a ROS 2 bag) into a navbench recording.")
