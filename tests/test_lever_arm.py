"""Lever arms (docs/sensors.md): the position fix's (bdfix.lever_arm_m) and the DVL's
(dvl.lever_arm_m). A fix simulated at an antenna 1.4 m aft and 0.8 m up of the IMU scores as the
fix at the IMU when the filter compensates it, and sits off by about the arm when it does not; a
DVL 2 m forward, 0.5 m right and 1.5 m down of the IMU on the paper's swinging, moored ship
likewise (its mount moves at up to 0.3 m/s as the hull turns); zero keeps every number and the
run's identity, and a recording states the DVL's arm for its replay."""

import numpy as np
import yaml

from helpers import PAPER_BASE, scored
from navbench import config
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file, execute, runs
from navbench.recordings import recording
from navbench.scoring import golden
from navbench.sensors import simulation

ARM = [0.0, -1.4, 0.8]
RUN = [
    "duration_s=300",
    "metrics.eval_start_s=0",
    "sensors=[bdfix]",
    "bdfix.noise_m=0.3",
    "initial_errors.lat_deg=1.0e-5",
    "initial_errors.lon_deg=1.0e-5",
    "initial_errors.vE_mps=0.05",
    "initial_errors.vN_mps=0.05",
    "initial_errors.phi_x_deg=0.05",
    "initial_errors.phi_y_deg=0.05",
    "initial_errors.phi_z_deg=0.2",
    "filter.initial_sigma.position_floor_m=1.0",
]


DVL_ARM = [0.5, 2.0, -1.5]
DVL_RUN = ["sensors=[dvl]" if o == "sensors=[bdfix]" else o for o in RUN if not o.startswith(("bdfix.", "filter."))]


def _scored(simulated_with, filtered_with, section="bdfix", run=RUN):
    """Run 0's scored metrics: the streams of one config through the filter of another."""
    sim, flt = (
        config.load(PAPER_BASE, run + [f"{section}.lever_arm_m={arm}"]) for arm in (simulated_with, filtered_with)
    )
    motion = Motion(sim.trajectory)
    return scored(flt, 0, motion, simulation.streams(sim, motion, 0))


def test_a_compensated_lever_arm_scores_as_no_arm_and_an_ignored_one_does_not():
    none, compensated, ignored = _scored([0, 0, 0], [0, 0, 0]), _scored(ARM, ARM), _scored(ARM, [0, 0, 0])
    lengths = [k for k in none if k.endswith("_m")]
    assert max(abs(compensated[k] - none[k]) for k in lengths) < 0.05, {k: (none[k], compensated[k]) for k in lengths}
    assert ignored["final_position_error_m"] > none["final_position_error_m"] + 1.0, (none, ignored)


def test_a_compensated_dvl_lever_arm_scores_as_no_arm_and_an_ignored_one_does_not():
    """Measured: final position 1.57 m with the arm compensated against 1.58 m without an arm, the
    NEES-7 3.5 against 3.3; ignored, 4.6 m and a NEES-7 of 1e4."""
    none, compensated, ignored = (
        _scored(a, b, "dvl", DVL_RUN) for a, b in (([0, 0, 0], [0, 0, 0]), (DVL_ARM, DVL_ARM), (DVL_ARM, [0, 0, 0]))
    )
    lengths = [k for k in none if k.endswith("_m")]
    assert max(abs(compensated[k] - none[k]) for k in lengths) < 0.1, {k: (none[k], compensated[k]) for k in lengths}
    assert abs(compensated["mean_nees_7"] / none["mean_nees_7"] - 1.0) < 0.2 and compensated["mean_nis_dvl"] < 2.5
    assert ignored["mean_nees_7"] > 100.0 * none["mean_nees_7"] and ignored["final_position_error_m"] > 2.0


def test_a_recording_states_the_dvl_lever_arm_for_its_replay(tmp_path):
    """navbench simulate writes lever_arms_m.dvl; the replay takes it as dvl.lever_arm_m and
    scores as the run (the recorded streams are the run's)."""
    exp = config.load(PAPER_BASE, DVL_RUN + [f"dvl.lever_arm_m={DVL_ARM}"])
    recording.write(tmp_path / "rec", exp, simulation.recording_tables(exp), "tests/test_lever_arm.py")
    assert yaml.safe_load((tmp_path / "rec" / "recording.yaml").read_text())["lever_arms_m"]["dvl"] == DVL_ARM
    rexp = batch_file.load(PAPER_BASE, DVL_RUN + [f"recording={tmp_path / 'rec'}"])[0].exp
    assert list(rexp.dvl.lever_arm_m) == DVL_ARM
    motion = Motion(exp.trajectory)
    direct = scored(exp, 0, motion, simulation.streams(exp, motion, 0))
    replayed = scored(rexp, 0, *execute.run_inputs(rexp, 0))
    d = golden.distance({"dvl": replayed}, {"dvl": direct})
    assert d.within(1e-6), d.summary(1e-6)


def test_a_zero_lever_arm_stays_out_of_the_dump_and_the_run_identity():
    base = config.load(PAPER_BASE)
    for section in ("bdfix", "dvl"):
        zero = config.load(PAPER_BASE, [f"{section}.lever_arm_m=[0, 0, 0]"])
        assert "lever_arm_m" not in yaml.safe_load(config.dump(base))[section]
        assert runs.config_key(zero) == runs.config_key(base)
    arm = config.load(PAPER_BASE, [f"bdfix.lever_arm_m={ARM}"])
    assert yaml.safe_load(config.dump(arm))["bdfix"]["lever_arm_m"] == ARM and runs.config_key(arm) != runs.config_key(
        base
    )
    assert config.validate(yaml.safe_load(config.dump(arm)), "config.yaml") == arm
    np.testing.assert_array_equal(arm.bdfix.lever_arm_m, ARM)
