"""The filter kinds are one registry (navbench.filters.factory.REGISTRY, the names in
navbench.config.filter_kinds): a kind added from this file alone (factory.register) is accepted by
the config and run by the fusion loop, and every built-in kind has filterpy's counterpart where
one exists (navbench.filters.reference.REFERENCES)."""

import pytest

from helpers import GOLDEN_SHORT, PAPER_BASE
from navbench import config
from navbench.config import ConfigError, filter_kinds
from navbench.config.filter_kinds import CUBATURE_POINTS, UkfParams
from navbench.filters import FilterKind, factory, ukf
from navbench.filters.state import sqrt_init
from navbench.fusion.runner import run_experiment
from navbench.physics.trajectory import Motion
from navbench.scoring import golden, series
from navbench.sensors.simulation import streams

NEW = "ukf_cubature"  # the UKF with the CKF's points: 2n + 1 points, the centre one weighted 0


@pytest.fixture
def registered(monkeypatch):
    """NEW registered for one test: the registry and the list of names restored after it."""
    monkeypatch.setattr(filter_kinds, "KINDS", list(filter_kinds.KINDS))
    monkeypatch.setattr(factory, "REGISTRY", dict(factory.REGISTRY))
    built = []
    factory.register(NEW, FilterKind(sqrt_init, lambda _: built.append(NEW) or ukf.make(CUBATURE_POINTS)))
    return built


def _scored(exp):
    motion = Motion(exp.trajectory)
    s = streams(exp, motion, 0)
    r = run_experiment(exp, 0, motion, s)
    assert not r.failure, r.failure
    return golden.scored(series.run_metrics(exp, r, series.series(exp, r, s))["metrics"])


def test_a_kind_registered_outside_navbench_is_configured_and_fused(registered):
    sets = GOLDEN_SHORT + ["sensors=[bd]"]
    with pytest.raises(ConfigError, match=f"filter.kind.*unknown filter kind '{NEW}x'"):
        config.load(PAPER_BASE, sets + [f"filter.kind={NEW}x"])
    new = _scored(config.load(PAPER_BASE, sets + [f"filter.kind={NEW}"]))
    assert registered == [NEW]  # the loop ran the kind built by the registered entry
    ckf = _scored(config.load(PAPER_BASE, sets + ["filter.kind=ckf"]))
    assert new.keys() == ckf.keys()
    for key in new:  # the same cubature rule (measured: bit for bit); within the policy's transient tolerance
        assert new[key] == pytest.approx(ckf[key], rel=0, abs=1e-4), key
    with pytest.raises(ValueError, match="already registered"):
        factory.register(NEW, factory.REGISTRY["ckf"])


def test_an_unregistered_kind_is_refused_by_the_config_and_the_factory():
    assert NEW not in filter_kinds.names()
    with pytest.raises(ConfigError, match="filter.kind"):
        config.load(PAPER_BASE, [f"filter.kind={NEW}"])
    with pytest.raises(ValueError, match="unknown filter kind"):
        factory.make_filter(NEW)


def test_the_registry_and_the_names_are_one_list():
    assert set(factory.REGISTRY) == set(filter_kinds.names())
    assert {k for k, v in factory.REGISTRY.items() if v.params is UkfParams} == {"ukf"}
    from navbench.filters import reference

    assert set(reference.REFERENCES) == set(filter_kinds.names())  # filterpy has each built-in kind
    assert config.load(PAPER_BASE, ["filter.kind=ukf", "filter.ukf_alpha=0.5"]).filter.params == UkfParams(
        0.5, 2.0, 0.0
    )
    assert config.load(PAPER_BASE, ["filter.kind=ckf"]).filter.params is None
