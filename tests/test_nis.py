"""NIS inside the jitted loop (Carry.nis, metrics.json's mean_nis_<sensor>): a sensor whose R is
its simulated noise stays in the chi-square band of its updates; one whose R is mistuned
(100x too small a variance, or 100x too large) leaves it. The sensor is the velocity log of
tests/test_sensor_interface.py, fused alone with the SINS, so nothing else sets the NIS."""

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np
import pytest

from helpers import PAPER_BASE, VelocityLog
from navbench import config
from navbench.fusion.runner import run_experiment
from navbench.physics.trajectory import Motion
from navbench.scoring import metrics


@dataclass(frozen=True)
class MistunedLog(VelocityLog):
    """The velocity log, its noise simulated at noise_mps but assumed r_scale x its variance."""

    r_scale: float = 1.0

    def params(self, exp):
        return jnp.eye(2) * self.noise_mps**2 * self.r_scale


@pytest.fixture(scope="module")
def short():
    exp = config.load(PAPER_BASE, ["duration_s=600", "metrics.eval_start_s=0", "sensors=[bd]"])
    return exp, Motion(exp.trajectory)


def _mean_nis(exp, motion, r_scale, start_s=120.0):
    """The mean NIS of the log's updates from start_s (after the transient) and its band."""
    r = run_experiment(exp, 0, motion, aiding=(MistunedLog(noise_mps=0.05, r_scale=r_scale),))
    assert not r.failure
    cum = np.asarray(r.records["nis"])[:, 0, :]  # (records, [sum of NIS, updates])
    k = np.flatnonzero(r.t_record_s < start_s)[-1]
    total, n = cum[-1, 0] - cum[k, 0], int(round(cum[-1, 1] - cum[k, 1]))
    return total / n, metrics.chi2_band(2, n)


def test_the_nis_of_a_tuned_sensor_stays_in_its_band(short):
    nis, (lo, hi) = _mean_nis(*short, r_scale=1.0)
    assert lo <= nis <= hi, (nis, lo, hi)


@pytest.mark.parametrize("r_scale", [0.01, 100.0])
def test_a_mistuned_r_leaves_the_band(short, r_scale):
    nis, (lo, hi) = _mean_nis(*short, r_scale=r_scale)
    assert not lo <= nis <= hi, (r_scale, nis, lo, hi)
    assert (nis > hi) == (r_scale < 1.0)  # too small an R: innovations larger than the filter believes
