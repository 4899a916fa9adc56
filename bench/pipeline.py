"""The experiment pipeline: Monte Carlo throughput of the paper scenario on 2 dask workers, and
the wall time of the last `make paper` (runs/paper/make_paper.json, written by the Makefile)."""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from navbench import config
from navbench.pipeline import batch_file, executors, runs

ROOT = Path(__file__).resolve().parents[1]
TABLE3 = ROOT / "configs" / "paper" / "table3.yaml"
N_RUNS = 8
WORKERS = 2


def _throughput(size: int) -> dict:
    raw = config.load_raw(TABLE3, [f"monte_carlo={N_RUNS}"])
    raw["rows"] = [r for r in raw["rows"] if r["name"] == "CKF"]
    affinity = os.sched_getaffinity(0)
    cores = set(range(os.cpu_count() or 1))
    os.sched_setaffinity(0, set(sorted(cores)[:WORKERS]))  # make bench pins one core; the workers get 2
    try:
        with tempfile.TemporaryDirectory() as out:
            tasks = runs.plan(batch_file.expand(raw, str(TABLE3)), Path(out))
            t0 = time.perf_counter()
            result = executors.run_batch(tasks, "local", workers=WORKERS, reuse=False, batch=size)
            wall = time.perf_counter() - t0
            per_run = [json.loads((t.folder / "metrics.json").read_text())["wall_s"] for t in result.done]
    finally:
        os.sched_setaffinity(0, affinity)
    assert not result.failed, result.failed
    return {
        "benchmark": f"Monte Carlo throughput: {N_RUNS} paper runs (10,800 s, SINS/BD/DVL CKF), "
        f"LocalCluster {WORKERS} workers",
        "runs_per_min": N_RUNS / wall * 60.0,
        "wall_s": wall,
        "median_run_s": sorted(per_run)[len(per_run) // 2],
        "cores": min(WORKERS, len(cores)),
        "batch": size,
        "note": "cluster start, JIT (from the persistent cache when warm) and writes included "
        "(issue #14: >= 30 runs/min)",
    }


def _make_paper() -> dict:
    path = ROOT / "runs" / "paper" / "make_paper.json"
    row = {"benchmark": "make paper: Tables 2-3 (10 Monte Carlo runs) and Figures 4-6"}
    if not path.is_file():
        return {**row, "wall_s": float("nan"), "note": "not measured here: run `make paper` first"}
    m = json.loads(path.read_text())
    return {
        **row,
        "wall_s": float(m["wall_s"]),
        "note": f"last make paper ({m.get('date', '?')}), venv set-up excluded (a rerun skips complete runs)",
    }


def run() -> list[dict]:
    return [_throughput(executors.DEFAULT_BATCH), _throughput(executors.FAST_BATCH), _make_paper()]
