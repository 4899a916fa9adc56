"""The position fix's lever arm (bdfix.lever_arm_m, docs/sensors.md): a fix simulated at an
antenna 1.4 m aft and 0.8 m up of the IMU scores as the fix at the IMU when the filter compensates
it, and sits off by about the arm when it does not; zero keeps every number and the run's identity."""

import numpy as np
import yaml

from conftest import PAPER_BASE
from navbench import config, golden, runs, series, simulation
from navbench.integration import run_experiment
from navbench.trajectory import Motion

ARM = [0.0, -1.4, 0.8]
RUN = ["duration_s=300", "metrics.eval_start_s=0", "sensors=[bdfix]", "bdfix.noise_m=0.3", "initial_errors.lat_deg=1.0e-5",
       "initial_errors.lon_deg=1.0e-5", "initial_errors.vE_mps=0.05", "initial_errors.vN_mps=0.05",
       "initial_errors.phi_x_deg=0.05", "initial_errors.phi_y_deg=0.05", "initial_errors.phi_z_deg=0.2",
       "filter.initial_sigma.position_floor_m=1.0"]


def _scored(simulated_with, filtered_with):
    """Run 0's scored metrics: the streams of one config through the filter of another."""
    sim, flt = (config.load(PAPER_BASE, RUN + [f"bdfix.lever_arm_m={arm}"]) for arm in (simulated_with, filtered_with))
    motion = Motion(sim.trajectory)
    s = simulation.streams(sim, motion, 0)
    r = run_experiment(flt, 0, motion, s)
    return golden.scored(series.run_metrics(flt, r, series.series(flt, r, s))["metrics"])


def test_a_compensated_lever_arm_scores_as_no_arm_and_an_ignored_one_does_not():
    none, compensated, ignored = _scored([0, 0, 0], [0, 0, 0]), _scored(ARM, ARM), _scored(ARM, [0, 0, 0])
    lengths = [k for k in none if k.endswith("_m")]
    assert max(abs(compensated[k] - none[k]) for k in lengths) < 0.05, {k: (none[k], compensated[k]) for k in lengths}
    assert ignored["final_position_error_m"] > none["final_position_error_m"] + 1.0, (none, ignored)


def test_a_zero_lever_arm_stays_out_of_the_dump_and_the_run_identity():
    base = config.load(PAPER_BASE)
    zero = config.load(PAPER_BASE, ["bdfix.lever_arm_m=[0, 0, 0]"])
    assert "lever_arm_m" not in yaml.safe_load(config.dump(base))["bdfix"]
    assert runs.config_key(zero) == runs.config_key(base)
    arm = config.load(PAPER_BASE, [f"bdfix.lever_arm_m={ARM}"])
    assert yaml.safe_load(config.dump(arm))["bdfix"]["lever_arm_m"] == ARM and runs.config_key(arm) != runs.config_key(base)
    assert config.validate(yaml.safe_load(config.dump(arm)), "config.yaml") == arm
    np.testing.assert_array_equal(arm.bdfix.lever_arm_m, ARM)
