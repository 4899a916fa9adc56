"""Replaying recorded data (issue 21's speed budgets): a 2,700 s SINS/GNSS-fix run (100 Hz IMU,
1 Hz fixes, CKF) simulated and fused, against the same run replayed from its recording. Each
twice: as a process's first run (the simulation's error-free increments computed, the
recording read and checked) and as a later run (both kept by the process: a Monte Carlo batch).
Then a ROS 2 bag of that recording imported (the budget: 30 s for 45 minutes)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from bench.timing import first_call_time, median_time
from navbench import config
from navbench.fusion.runner import run_experiment
from navbench.imports import ros2, ros2_export
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording
from navbench.sensors import simulation

BASE = Path(__file__).resolve().parents[1] / "configs" / "paper" / "base.yaml"
RUN = ["duration_s=2700", "metrics.eval_start_s=0", "sensors=[bdfix]", "monte_carlo_draws=[initial_errors]"]


def run() -> list[dict]:
    exp = config.load(BASE, RUN)
    with tempfile.TemporaryDirectory() as tmp:
        rec, bag = Path(tmp) / "rec", Path(tmp) / "run.mcap"
        recording.write(rec, exp, simulation.recording_tables(exp), "bench/replay.py")
        rexp = batch_file.load(BASE, RUN + [f"recording={rec}"])[0].exp
        first_call_time(lambda: run_experiment(exp, 0, *execute.run_inputs(exp, 0)))  # one compile for both
        rows, medians = [], {}
        for first in (True, False):
            for name, e, cache in (("simulated", exp, execute._ideal), ("replayed", rexp, recording._read)):

                def once(e=e, cache=cache):
                    if first:
                        cache.cache_clear()
                    run_experiment(e, 0, *execute.run_inputs(e, 0))

                medians[name] = median_time(once, repeat=3)
                rows.append(
                    {
                        "benchmark": f"2,700 s SINS/GNSS-fix run {name}, {'first' if first else 'later'} run "
                        "of a process",
                        "median_s": medians[name],
                    }
                )
            rows[-1]["note"] = f"{medians['replayed'] / medians['simulated']:.2f}x simulated (budget 1x)"
        ros2_export.export(rec, bag, 1_000_000_000)
        imported = first_call_time(
            lambda: ros2.import_bag(bag, bag.with_suffix(".topics.yaml"), Path(tmp) / "imported")
        )
    return rows + [
        {
            "benchmark": "navbench import ros2 of its 2,700 s bag (270,000 IMU messages)",
            "median_s": imported,
            "note": "one call (budget 30 s)",
        }
    ]
