"""Logging cost: one paper run (10,800 s, configs/paper/base.yaml) through execute.execute with
log.mcap/log.rerun off and on (default rate 1 Hz), and write_logs alone on that run's series
and streams. Target: the logs add at most 20 % to a run's wall time. `added` is the ratio of
the medians less 1; write_logs_share = write_logs alone / run without logs, the steadier
figure on a busy machine."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from bench.timing import median_time
from navbench import config, simulation, store
from navbench.execute import execute
from navbench.logs import write_logs

BASE = Path(__file__).resolve().parents[1] / "configs" / "paper" / "base.yaml"


def _wall(exp, folder: Path) -> float:
    t0 = time.perf_counter()
    execute(exp, 0, folder)
    return time.perf_counter() - t0


def run(repeat: int = 3) -> list[dict]:
    on = config.load(BASE)
    off = config.load(BASE, ["log.mcap=false", "log.rerun=false"])
    with tempfile.TemporaryDirectory(prefix="navbench-bench-logs-") as tmp:
        tmp = Path(tmp)
        execute(off, 0, tmp / "warm")  # JIT compile once (the log section does not change it)
        without, with_logs = [], []
        for i in range(repeat):  # interleaved, so that drifts of the machine hit both alike
            without.append(_wall(off, tmp / f"off{i}"))
            with_logs.append(_wall(on, tmp / f"on{i}"))
        folder = tmp / "on0"
        sizes = {p.name: p.stat().st_size for p in sorted(folder.glob("log.*"))}
        ser = store.read_series(folder / "series.npz")
        streams = simulation.streams(on, run_index=0)
        logs_only = median_time(lambda: write_logs(tmp / "only", on, ser, streams, run_index=0), repeat=repeat)
    t_off, t_on = statistics.median(without), statistics.median(with_logs)
    return [{
        "benchmark": "paper run (10,800 s) with log.mcap + log.rrd at 1 Hz vs without",
        "without_s": t_off, "with_s": t_on, "added": t_on / t_off - 1.0, "write_logs_s": logs_only,
        "write_logs_share": logs_only / t_off, "target_added": 0.20,
        "note": f"mcap {sizes.get('log.mcap', 0) / 1e6:.1f} MB, rrd {sizes.get('log.rrd', 0) / 1e6:.1f} MB; "
                f"medians of {repeat}",
    }]
