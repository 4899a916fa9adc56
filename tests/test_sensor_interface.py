"""A third aiding sensor through the interface of navbench.sensors.aiding, defined here alone:
a velocity log measuring the horizontal ENU velocity (m/s) with white noise, fused with Beidou
by the loop and the fusion rules without any change to them."""

from dataclasses import dataclass
from typing import ClassVar

import jax.numpy as jnp
import numpy as np
import pytest

from conftest import PAPER_BASE
from navbench import config, sensors
from navbench.integration import run_experiment
from navbench.models import error_state as es
from navbench.sensors.aiding import Measurement, Samples
from navbench.trajectory import Motion


def velocity_predicted(x, nom):
    """h(x): the corrected horizontal velocity (module level, as the filterpy backend needs)."""
    return es.corrected(x, nom.lat, nom.lon, nom.v)[2][:2]


@dataclass(frozen=True)
class VelocityLog:
    interval_s: float = 1.0
    noise_mps: float = 0.02
    key: ClassVar[str] = "vel"
    dim: ClassVar[int] = 2

    def simulate(self, exp, motion, run_index):
        t = np.arange(1, int(exp.duration_s / self.interval_s) + 1) * self.interval_s
        _, _, v_n, *_ = motion.state_at(t)
        noise = np.random.default_rng([exp.seed, run_index, 99]).standard_normal((len(t), 2)) * self.noise_mps
        return Samples(t, t, np.asarray(v_n)[:, :2] + noise)

    def samples(self, record):
        return record

    def params(self, exp):
        return jnp.eye(2) * self.noise_mps**2

    def measurement(self, r, nom, t, z):
        return Measurement(z, velocity_predicted, r, ())


def _velocity_rms(exp, result, motion):
    truth = motion.truth(result.t_record_s)
    lat, lon, v = es.corrected(result.records["x"], result.records["lat"], result.records["lon"], result.records["v"])
    err = np.asarray(v)[:, :2] - truth.v_n[:, :2]
    keep = result.t_record_s >= 30.0
    return float(np.sqrt(np.mean(err[keep] ** 2)))


@pytest.fixture(scope="module")
def short():
    exp = config.load(PAPER_BASE, ["duration_s=300", "metrics.eval_start_s=0", "sensors=[bd]",
                                   "initial_errors.vE_mps=0.8", "initial_errors.vN_mps=0.8"])
    return exp, Motion(exp.trajectory)


@pytest.mark.parametrize("rule", ["paper_exact", "centralized"])
def test_a_third_sensor_is_fused_through_the_interface(short, rule):
    exp, motion = short
    exp = exp.model_copy(update={"fusion": exp.fusion.model_copy(update={"rule": None if rule == "paper_exact" else rule})})
    alone = run_experiment(exp, 0, motion)
    with_log = run_experiment(exp, 0, motion, aiding=sensors.aiding(exp) + (VelocityLog(),))
    assert not alone.failure and not with_log.failure
    rms_alone, rms_log = _velocity_rms(exp, alone, motion), _velocity_rms(exp, with_log, motion)
    # SINS/BD alone: about 8 mm/s RMS from 30 s on; with a 2 cm/s log every second about 5 mm/s
    assert rms_log < 0.8 * rms_alone, (rms_log, rms_alone)
    paper = ("a_bd_only", "b_dvl_only", "c_both", "d_none")  # count Beidou and the DVL only
    assert {k: with_log.cases[k] for k in paper} == alone.cases
    assert sum(n for k, n in with_log.cases.items() if "vel" in k) == 300  # a log sample every second


def test_a_noise_free_third_sensor_pins_the_velocity(short):
    exp, motion = short
    exact = VelocityLog(interval_s=0.05, noise_mps=1e-4)
    result = run_experiment(exp, 0, motion, aiding=(exact,))  # the velocity log alone
    assert _velocity_rms(exp, result, motion) < 2e-3
