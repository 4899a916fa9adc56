"""Per-run logs for playback: log.mcap (Foxglove) and log.rrd (Rerun); docs/logs.md.

The series are decimated to log.rate_hz (at most the record rate), the aiding sensors' raw
measurements in the MCAP to log.raw_rate_hz (None: every sample); log.runs says which Monte
Carlo runs are logged at all (first: run index 0).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from navbench.config import Experiment
from navbench.sensors.aiding import rows
from navbench.sensors.simulation import Streams

MCAP_NAME = "log.mcap"
RRD_NAME = "log.rrd"


def decimate(t_s: np.ndarray, rate_hz: float) -> np.ndarray:
    """Indices of the records kept at rate_hz: the first record at or after each multiple of
    1 / rate_hz (every record when rate_hz is the record rate)."""
    t = np.asarray(t_s, dtype=np.float64)
    if t.size == 0:
        return np.zeros(0, dtype=np.int64)
    slot = np.floor((t - t[0]) * rate_hz + 1e-6)
    _, first = np.unique(slot, return_index=True)
    return first


def decimated(ser: dict, rate_hz: float) -> dict:
    keep = decimate(ser["t_s"], rate_hz)
    return {k: np.asarray(v)[keep] for k, v in ser.items()}


def raw_decimated(streams: Streams, rate_hz: float | None) -> Streams:
    """The streams with every aiding record decimated to rate_hz by sample time (None: as is)."""
    if rate_hz is None:
        return streams
    return dataclasses.replace(
        streams, aiding={k: rows(r, decimate(r.t_s, rate_hz)) for k, r in streams.aiding.items()}
    )


def logged(exp: Experiment, run_index: int | None) -> bool:
    """Whether a run gets logs at all: log.runs 'all', or 'first' and run index 0 (or a run
    logged outside a batch, run_index None); never for 'none'."""
    runs = exp.log.runs
    return runs == "all" or (runs == "first" and run_index in (0, None))


def write_logs(out_dir, exp: Experiment, ser: dict, streams: Streams, run_index: int | None = None) -> list[Path]:
    """Write the logs that exp.log asks for into out_dir; returns their paths."""
    out_dir = Path(out_dir)
    cfg = exp.log
    if not (cfg.mcap or cfg.rerun) or not logged(exp, run_index):
        return []
    small = decimated(ser, cfg.rate_hz)
    paths = []
    if cfg.mcap:
        from navbench.logs import mcap

        paths.append(mcap.write(out_dir / MCAP_NAME, exp, small, raw_decimated(streams, cfg.raw_rate_hz), run_index))
    if cfg.rerun:
        from navbench.logs import rerun

        paths.append(rerun.write(out_dir / RRD_NAME, exp, small, run_index))
    return paths
