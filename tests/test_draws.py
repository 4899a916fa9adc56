"""Monte Carlo over what a run does not know (monte_carlo_draws): per-run draws from the
configured 1-sigma values, independent of the batch, one stream per kind of draw, reaching the
run's start."""

import numpy as np
import pytest

from helpers import PAPER_BASE
from navbench import config
from navbench.fusion.runner import initial_sigma
from navbench.physics.trajectory import Motion
from navbench.sensors import draws, simulation

SHORT = [
    "duration_s=120",
    "metrics.eval_start_s=60",
    "trajectory.segments=[{start_s: 0, end_s: 120, accel_east_mps2: 0.02}]",
]
ALL = "monte_carlo_draws=[imu_biases, dvl_scale_factor, clock_bias, initial_errors, clock_drift]"


def load(*over):
    return config.load(PAPER_BASE, SHORT + list(over))


def test_nothing_drawn_by_default_leaves_the_config():
    exp = load()
    assert draws.apply(exp, 5) is exp


def test_draws_follow_the_configured_one_sigma_values():
    # 2000 runs: each drawn value's sample std within 5 standard errors (1/sqrt(2n)) of its
    # configured value, mean within 5 sigma/sqrt(n) of 0
    exp = load(ALL)
    n = 2000
    runs = [draws.apply(exp, k) for k in range(n)]
    cases = {
        "phi_z_deg": ([r.initial_errors.phi_z_deg for r in runs], exp.initial_errors.phi_z_deg),
        "lat_deg": ([r.initial_errors.lat_deg for r in runs], exp.initial_errors.lat_deg),
        "gyro_x": ([r.imu.gyro_bias_deg_per_h[0] for r in runs], exp.imu.gyro_bias_deg_per_h[0]),
        "accel_y": ([r.imu.accel_bias_g0[1] for r in runs], exp.imu.accel_bias_g0[1]),
        "dvl_sf": ([r.dvl.scale_factor_ppm for r in runs], exp.dvl.scale_factor_ppm),
        "clock": ([r.beidou.clock.bias_m for r in runs], exp.beidou.clock.bias_m),
        "clock_drift": ([r.beidou.clock.drift_mps for r in runs], exp.beidou.clock.drift_mps),
    }
    for name, (values, sigma) in cases.items():
        values = np.asarray(values)
        assert abs(values.std() / sigma - 1.0) < 5.0 / np.sqrt(2 * n), name
        assert abs(values.mean()) < 5.0 * sigma / np.sqrt(n), name
    assert all(r.imu.accel_bias_g0[2] == 0.0 for r in runs)  # a configured 0 stays 0


def test_each_kind_of_draw_has_its_own_stream():
    one, both = load("monte_carlo_draws=[initial_errors]"), load("monte_carlo_draws=[dvl_scale_factor, initial_errors]")
    for k in range(5):
        assert draws.apply(one, k).initial_errors == draws.apply(both, k).initial_errors
        assert draws.apply(one, k).dvl == one.dvl


def test_the_filters_initial_sigma_is_the_configured_one():
    exp = load(ALL)
    np.testing.assert_array_equal(initial_sigma(exp, 0.8), initial_sigma(load(), 0.8))


def test_run_k_draws_do_not_depend_on_the_batch_size():
    exp = load(ALL)
    motion = Motion(exp.trajectory)
    big = simulation.monte_carlo_streams(exp, range(4), motion)
    alone = simulation.monte_carlo_streams(exp, [3], motion)[0]
    assert big[3].imu_si.gyro_bias_radps.tolist() == alone.imu_si.gyro_bias_radps.tolist()
    np.testing.assert_array_equal(big[3].dtheta_rad, alone.dtheta_rad)
    np.testing.assert_array_equal(big[3].aiding["dvl"].speed_mps, alone.aiding["dvl"].speed_mps)
    np.testing.assert_array_equal(big[3].aiding["bd"].clock_bias_m, alone.aiding["bd"].clock_bias_m)
    assert big[3].aiding["dvl"].scale_factor != big[2].aiding["dvl"].scale_factor
    assert big[3].imu_si.gyro_bias_radps.tolist() != big[2].imu_si.gyro_bias_radps.tolist()
    assert draws.apply(exp, 3) == draws.apply(load(ALL, "name=other-batch"), 3).model_copy(update={"name": exp.name})


def test_the_draws_reach_the_run_s_start():
    """The SINS of run k starts from run k's drawn errors: over 12 runs its velocity and heading
    errors spread as their sigma (0.8 m/s, 5 deg) and average near 0; without draws every run
    starts from the configured values. (This replaced a test that the maximal errors of 5
    SINS/DVL runs of 120 s spread twice as wide with draws as without: that held only while the
    DVL model's low-speed bias made those errors follow the start; with the bias gone, the DVL's
    own drift, random in both, sets them: std 1.68 and 1.98 m.)"""
    from navbench.fusion.runner import initial_carry, setup
    from navbench.models import error_state as es
    from navbench.physics import attitude
    from navbench.sensors import registry

    starts = {}
    for label, over in (("configured", []), ("drawn", ["monte_carlo_draws=[initial_errors]"])):
        exp = load("sensors=[dvl]", *over)
        motion, st = Motion(exp.trajectory), setup(exp, registry.aiding(exp))
        truth = motion.truth(np.array([0.0]))
        c_nb = np.asarray(attitude.euler_to_dcm(*truth.euler[0])).T
        rows = []
        for k in range(12):
            nav = initial_carry(exp, motion, st, k).nav
            phi = np.asarray(es.error_angles(np.asarray(attitude.quat_to_dcm(nav.q)) @ c_nb))
            rows.append([float(nav.v[0] - truth.v_n[0, 0]), np.rad2deg(phi[2])])
        starts[label] = np.array(rows)
    np.testing.assert_allclose(starts["configured"], np.tile([0.8, 5.0], (12, 1)), rtol=1e-9)
    spread, mean = starts["drawn"].std(axis=0, ddof=1), starts["drawn"].mean(axis=0)
    assert np.all((0.5 * np.array([0.8, 5.0]) < spread) & (spread < 1.5 * np.array([0.8, 5.0]))), spread
    assert np.all(np.abs(mean) < 3.0 * np.array([0.8, 5.0]) / np.sqrt(12)), mean


@pytest.mark.parametrize("value, words", [("[imu_bias]", "monte_carlo_draws.0"), ("[clock_bias, clock_bias]", "twice")])
def test_bad_draws_are_one_line_errors_naming_the_key(value, words):
    with pytest.raises(config.ConfigError) as err:
        load(f"monte_carlo_draws={value}")
    text = str(err.value)
    assert "monte_carlo_draws" in text and words in text and "\n" not in text


def test_every_state_with_an_initial_sigma_is_drawn_by_one_kind_or_random_in_every_run():
    from navbench.config.experiment import DRAWS
    from navbench.models import error_state as es

    covered = [s for kind in DRAWS for s in draws.DRAWN_STATES[kind]] + list(draws.ALWAYS_RANDOM_STATES)
    assert sorted(covered) == sorted(es.STATE_NAMES) and len(covered) == len(set(covered))
    assert set(draws.DRAWN_STATES) == set(DRAWS)


def test_the_paper_tables_draw_every_kind_of_error():
    from helpers import ROOT
    from navbench.config.experiment import DRAWS
    from navbench.pipeline import batch_file

    for name in ("table2", "table3"):
        for job in batch_file.load(ROOT / "configs" / "paper" / f"{name}.yaml"):
            errors = [
                d for d in DRAWS if draws.DRAWN_STATES[d]
            ]  # outage_start draws no error (the paper has no outage)
            assert sorted(job.exp.monte_carlo_draws) == sorted(errors), (name, job.exp.row)
