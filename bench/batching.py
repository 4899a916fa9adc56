"""Batched Monte Carlo (navbench.fusion.vmapped) on whatever device JAX sees: a batch-size sweep of the
fused loop (runs per second, memory per run), and the issue's rows for the paper scenario: 8
Monte Carlo runs on one worker (serial executor: simulate, fuse, series, logs) with the default
batch against --batch 1, and how far a batched run's numbers are from the single run's.

The sweep runs a shortened scenario (SWEEP_DURATION_S of SINS/BD/DVL CKF) and stops at the
first batch size whose call takes longer than SWEEP_BUDGET_S (on a CPU: per-run time is flat
beyond a few runs, so larger batches only cost memory), or at 10,000 runs per batch.
`python -m bench.batching [sweep|paper]` runs one part alone (make bench runs both).
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import jax
import numpy as np

from bench.timing import median_time
from navbench import config
from navbench.fusion import runner, vmapped
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file, executors, runs
from navbench.sensors import simulation

ROOT = Path(__file__).resolve().parents[1]
TABLE2 = ROOT / "configs" / "paper" / "table2.yaml"
SWEEP_DURATION_S = 120.0
SWEEP_SIZES = (1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 10_000)
SWEEP_BUDGET_S = 60.0
MC_RUNS = 8


def _device() -> str:
    d = jax.devices()[0]
    return f"{d.platform}:{d.device_kind}"


def _memory_per_run(preps, n: int) -> float:
    """MB per run of the compiled batch (arguments + outputs + XLA temporaries, from XLA's
    memory analysis); on an accelerator the allocator's peak is also in the device's stats."""
    stats = jax.devices()[0].memory_stats() or {}
    if "peak_bytes_in_use" in stats:
        return stats["peak_bytes_in_use"] / n / 1e6
    m = vmapped.compiled(preps).memory_analysis()
    return (m.argument_size_in_bytes + m.output_size_in_bytes + m.temp_size_in_bytes) / n / 1e6


def sweep() -> list[dict]:
    exp = batch_file.rows(
        TABLE2, [f"duration_s={SWEEP_DURATION_S}", "metrics.eval_start_s=0", "alignment.duration_s=60"]
    )[2]  # SINS/BD/DVL
    motion = Motion(exp.trajectory)
    base = [runner.prepare(exp, motion, simulation.streams(exp, motion, k), None, k) for k in range(4)]
    ticks = round(exp.duration_s / float(exp.fusion_tick()))
    rows = []
    for n in SWEEP_SIZES:
        preps = [base[k % len(base)] for k in range(n)]  # runs differ per slot; reuse 4 simulations
        call = (
            (lambda: jax.block_until_ready(runner._fuse_one(exp, preps[0]))) if n == 1 else (lambda: vmapped.run(preps))
        )
        t0 = time.perf_counter()
        call()
        first = time.perf_counter() - t0
        t = median_time(call, repeat=3 if first < 20 else 1)
        rows.append(
            {
                "benchmark": f"fused loop, batch {n} ({SWEEP_DURATION_S:g} s SINS/BD/DVL CKF)",
                "device": _device(),
                "runs_per_s": n / t,
                "us_per_run_tick": t / n / ticks * 1e6,
                "compile_s": max(first - t, 0.0),
                "mem_per_run_MB": _memory_per_run(preps, n),
            }
        )
        if t > SWEEP_BUDGET_S:
            rows[-1]["note"] = f"stopped: one call over {SWEEP_BUDGET_S:g} s"
            break
    return rows


def _mc_batch(batch_size: int, out: Path) -> tuple[float, dict]:
    raw = config.load_raw(TABLE2, [f"monte_carlo={MC_RUNS}"])
    raw["rows"] = [r for r in raw["rows"] if r["name"] == "SINS/BD/DVL"]
    tasks = runs.plan(batch_file.expand(raw, str(TABLE2)), out)
    t0 = time.perf_counter()
    result = executors.run_batch(tasks, "serial", reuse=False, batch=batch_size)
    wall = time.perf_counter() - t0
    assert not result.failed, result.failed
    metrics = {t.run_index: json.loads((t.folder / "metrics.json").read_text())["metrics"] for t in tasks}
    return wall, metrics


def paper() -> list[dict]:
    """8 paper runs (10,800 s) on one worker: --batch FAST_BATCH against --batch 1 (compile
    included in both, from the persistent cache when warm), and the largest difference of
    any maximal-error metric between the two."""
    with tempfile.TemporaryDirectory() as tmp:
        one, m1 = _mc_batch(1, Path(tmp) / "one")
        many, mn = _mc_batch(executors.FAST_BATCH, Path(tmp) / "many")
    print(
        f"# {MC_RUNS} paper runs on one worker: --batch 1 {one:.1f} s, --batch {executors.FAST_BATCH} {many:.1f} s",
        file=sys.stderr,
    )
    keys = [k for k, v in m1[0].items() if k.startswith("max_") and isinstance(v, (int, float))]
    diff = max(abs(m1[i][k] - mn[i][k]) for i in m1 for k in keys)
    spread = float(np.std([m1[i]["max_position_error_m"] for i in m1], ddof=1))
    return [
        {"benchmark": f"{MC_RUNS} paper runs, one worker, --batch 1", "wall_s": one, "per_run_s": one / MC_RUNS},
        {
            "benchmark": f"{MC_RUNS} paper runs, one worker, --batch {executors.FAST_BATCH}",
            "wall_s": many,
            "per_run_s": many / MC_RUNS,
            "note": f"{many / one:.2f}x --batch 1 (budget 0.6x, goal 0.3x); metrics differ "
            f"by at most {diff:.1e} m (Monte Carlo std {spread:.2f} m)",
        },
    ]


def run() -> list[dict]:
    return sweep() + paper()


if __name__ == "__main__":
    from bench.__main__ import print_table

    part = sys.argv[1] if len(sys.argv) > 1 else "all"
    print_table("Batched Monte Carlo", sweep() if part == "sweep" else paper() if part == "paper" else run())
