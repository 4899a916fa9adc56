"""All sensor streams of the paper's run (10,800 s): IMU errors on the 100 Hz increments,
Beidou (4 satellites, 0.5 s, light time) and DVL (0.1 s), for one Monte Carlo run."""

from __future__ import annotations

from pathlib import Path

from bench.timing import first_call_time, median_time
from navbench import config
from navbench.physics.trajectory import Motion
from navbench.sensors import simulation
from navbench.sensors.imu import ideal_increments

BASE = Path(__file__).resolve().parents[1] / "configs" / "paper" / "base.yaml"


def run() -> list[dict]:
    exp = config.load(BASE)
    motion = Motion(exp.trajectory)
    ideal = ideal_increments(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)
    runs = iter(range(10**6))  # a fresh Monte Carlo run index per call

    def sensors():
        return simulation.streams(exp, motion, next(runs), ideal=ideal)

    first = first_call_time(sensors)
    median = median_time(sensors)
    return [
        {
            "benchmark": "all sensor streams (IMU errors, Beidou, DVL, mask check), 10,800 s",
            "median_s": median,
            "first_call_s": first,
            "target_s": 1.0,
            "note": "given the truth and the ideal increments",
        }
    ]
