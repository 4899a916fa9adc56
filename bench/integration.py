"""The full 10,800 s paper run (CKF, SINS/BD/DVL, one seed): sensors simulated once, then the
jitted fusion loop; its first call (JIT compile + run) and the median of later calls."""

from __future__ import annotations

from pathlib import Path

from bench.timing import first_call_time, median_time
from navbench import config, simulation
from navbench.integration import run_experiment
from navbench.trajectory import Motion

TABLE2 = Path(__file__).resolve().parents[1] / "configs" / "paper" / "table2.yaml"


def run() -> list[dict]:
    exp = config.load_rows(TABLE2)[2]  # SINS/BD/DVL, CKF
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, 0)

    def fusion():
        return run_experiment(exp, 0, motion, s)

    first = first_call_time(fusion)
    median = median_time(fusion, repeat=3)
    ticks = round(exp.duration_s / float(exp.fusion_tick()))
    return [{
        "benchmark": "paper run, CKF SINS/BD/DVL, 10,800 s (fusion loop)", "median_s": median,
        "first_call_s": first, "target_s": 10.0,
        "note": f"compile ~{first - median:.1f} s; {median / ticks * 1e6:.1f} us/tick",
    }]
