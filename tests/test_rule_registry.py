"""Fusion rules added from this file alone (navbench.fusion.rules.register_rule): the config
accepts the name, the batch structure carries it, and the loop runs the registered step, with
or without local filters kept between ticks."""

import numpy as np
import pytest

from helpers import GOLDEN_SHORT, PAPER_BASE
from navbench import config
from navbench.config import ConfigError, fusion_rules
from navbench.filters.combine import fuse_all, with_moments
from navbench.fusion import rules as rule_steps
from navbench.fusion.runner import run_experiment
from navbench.physics.trajectory import Motion
from navbench.scoring import golden, series
from navbench.sensors.simulation import streams


@pytest.fixture
def rules(monkeypatch):
    """register_rule for one test: the registries restored after it; returns the calls of each step."""
    for name in ("RULES", "FUSING", "CASE_RULES"):
        monkeypatch.setattr(fusion_rules, name, list(getattr(fusion_rules, name)))
    monkeypatch.setattr(rule_steps, "RULES", dict(rule_steps.RULES))
    calls = []

    def register(name, fuse, keeps_local_filters):
        def counted(*args):
            calls.append(name)
            return fuse(*args)

        rule_steps.register_rule(name, counted, keeps_local_filters)

    return register, calls


def _run(rule):
    exp = config.load(PAPER_BASE, GOLDEN_SHORT + [f"fusion.rule={rule}"])
    motion = Motion(exp.trajectory)
    s = streams(exp, motion, 0)
    r = run_experiment(exp, 0, motion, s)
    assert not r.failure, r.failure
    return r, golden.scored(series.run_metrics(exp, r, series.series(exp, r, s))["metrics"])


def _unshared(setup, num, carry, inp, predict, update_if_sampled):
    """The local filters' information summed, but not shared back: each local filter runs on alone."""
    locals_ = rule_steps.local_filters(setup, num, carry, predict, update_if_sampled)
    return with_moments(carry.fused, *fuse_all(locals_)), locals_


def test_a_registered_rule_without_local_filters_runs_as_the_papers(rules):
    register, calls = rules
    with pytest.raises(ConfigError, match="fusion.rule.*unknown fusion rule 'exact_again'"):
        config.load(PAPER_BASE, ["fusion.rule=exact_again"])
    register("exact_again", rule_steps._cases(True), keeps_local_filters=False)
    assert fusion_rules.resolve("exact_again", ("bd", "dvl")) == ("exact_again", ())
    again, scored = _run("exact_again")
    assert calls  # traced through the registered step
    reference, expected = _run("paper_exact")
    assert scored == expected  # the same step: bit for bit
    np.testing.assert_array_equal(again.records["x"], reference.records["x"])


def test_a_registered_rule_with_local_filters_keeps_one_per_sensor(rules):
    register, calls = rules
    register("unshared", _unshared, keeps_local_filters=True)
    assert fusion_rules.resolve("unshared", ("bd", "dvl")) == ("unshared", ((0,), (1,)))
    with pytest.raises(ConfigError, match="fusion.rule"):  # one sensor: nothing to fuse, as for federated
        config.load(PAPER_BASE, ["fusion.rule=unshared", "sensors=[bd]"])
    _, unshared = _run("unshared")
    assert set(calls) == {"unshared"}
    _, federated = _run("federated")
    assert all(np.isfinite(v) for v in unshared.values())
    # the same local filters, their information not shared back: another estimate than federated's
    assert unshared["max_position_error_m"] != federated["max_position_error_m"]
    with pytest.raises(ValueError, match="already registered"):
        rule_steps.register_rule("federated", _unshared)
