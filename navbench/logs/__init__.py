"""Per-run logs for playback: log.mcap (Foxglove) and log.rrd (Rerun); docs/logs.md.

The series are decimated to log.rate_hz (at most the record rate); the raw Beidou and DVL
measurements go into the MCAP at their own rates.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from navbench.config import Experiment
from navbench.simulation import Streams

MCAP_NAME = "log.mcap"
RRD_NAME = "log.rrd"


def rerun_executable() -> str:
    """The Rerun CLI binary shipped with rerun-sdk (`python -m rerun_cli` loses its exit code)."""
    import shutil

    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    return shutil.which("rerun") or "rerun"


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


def write_logs(out_dir, exp: Experiment, ser: dict, streams: Streams, run_index: int | None = None) -> list[Path]:
    """Write the logs that exp.log asks for into out_dir; returns their paths."""
    out_dir = Path(out_dir)
    cfg = exp.log
    if not (cfg.mcap or cfg.rerun):
        return []
    small = decimated(ser, cfg.rate_hz)
    paths = []
    if cfg.mcap:
        from navbench.logs import mcap

        paths.append(mcap.write(out_dir / MCAP_NAME, exp, small, streams, run_index))
    if cfg.rerun:
        from navbench.logs import rerun

        paths.append(rerun.write(out_dir / RRD_NAME, exp, small, run_index))
    return paths
