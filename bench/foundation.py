"""Truth + ideal IMU generation and the error-free SINS over the paper's 10,800 s at 100 Hz."""

from __future__ import annotations

from pathlib import Path

import jax
import numpy as np

from bench.timing import first_call_time, median_time
from navbench import config
from navbench.physics import sins
from navbench.physics.trajectory import Motion
from navbench.sensors.imu import ideal_increments

BASE = Path(__file__).resolve().parents[1] / "configs" / "paper" / "base.yaml"


def run() -> list[dict]:
    exp = config.load(BASE)

    def truth_and_imu():
        motion = Motion(exp.trajectory)
        return motion, ideal_increments(motion, exp.imu.rate_hz, exp.duration_s, exp.earth.g0_mps2)

    compile_gen = first_call_time(truth_and_imu)
    gen = median_time(truth_and_imu)
    motion, (t, dtheta, dv) = truth_and_imu()
    t0 = motion.truth(np.array([0.0]))
    s0 = sins.initial_state(t0.lat[0], t0.lon[0], 0.0, t0.v_n[0], *t0.euler[0])

    def strapdown():
        jax.block_until_ready(sins.propagate(s0, dtheta, dv, 1.0 / exp.imu.rate_hz, exp.earth.g0_mps2))

    compile_sins = first_call_time(strapdown)
    run_sins = median_time(strapdown)
    n = len(t)
    return [
        {
            "benchmark": "truth + ideal IMU, 10,800 s at 100 Hz",
            "median_s": gen,
            "first_call_s": compile_gen,
            "target_s": 2.0,
        },
        {
            "benchmark": "error-free SINS, 10,800 s at 100 Hz",
            "median_s": run_sins,
            "first_call_s": compile_sins,
            "target_s": 2.0,
            "note": f"{run_sins / n * 1e6:.2f} us/step",
        },
    ]
