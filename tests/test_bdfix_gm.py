"""Slow position-fix errors (bdfix.gm_sigma_m, gm_tau_s; issue 20 item 7's RDSS-like hypothesis):
a Gauss-Markov error per axis on its own random stream, its variance in the filters' R, and an
unset one leaving every number and the run's identity as they were."""

import numpy as np
import yaml

from helpers import PAPER_BASE
from navbench import config
from navbench.physics.trajectory import Motion
from navbench.pipeline import runs
from navbench.sensors import bdfix

RUN = ["duration_s=20000", "metrics.eval_start_s=0", "trajectory.segments.8.end_s=20000", "bdfix.noise_m=5"]


def _fixes(*overrides):
    exp = config.load(PAPER_BASE, RUN + list(overrides))
    return exp, bdfix.simulate(exp.bdfix, Motion(exp.trajectory), exp.duration_s, exp.seed, 0)


def test_the_fix_error_is_white_plus_gauss_markov_of_the_configured_sigma_and_time():
    _, white = _fixes()
    _, slow = _fixes("bdfix.gm_sigma_m=100", "bdfix.gm_tau_s=60")
    gm = np.column_stack([slow.north_error_m - white.north_error_m, slow.east_error_m - white.east_error_m])
    assert np.allclose(np.std(np.column_stack([white.north_error_m, white.east_error_m]), axis=0), 5.0, rtol=0.05)
    assert np.allclose(np.std(gm, axis=0), 100.0, rtol=0.15)  # 20,000 s of a 60 s process: some 330 correlation times
    lag1 = [np.corrcoef(g[:-1], g[1:])[0, 1] for g in gm.T]
    assert np.allclose(lag1, np.exp(-1.0 / 60.0), atol=0.01), lag1


def test_the_filters_r_holds_its_variance_and_an_unset_one_changes_nothing():
    exp, _ = _fixes("bdfix.gm_sigma_m=100")
    np.testing.assert_allclose(np.diag(np.asarray(bdfix.BeidouFixAiding().params(exp).r)), 5.0**2 + 100.0**2)
    base = config.load(PAPER_BASE)
    assert not {"gm_sigma_m", "gm_tau_s"} & set(yaml.safe_load(config.dump(base))["bdfix"])
    assert runs.config_key(config.load(PAPER_BASE, ["bdfix.gm_tau_s=60"])) == runs.config_key(base)
    assert np.asarray(bdfix.BeidouFixAiding().params(base).r)[0, 0] == 10.0**2
