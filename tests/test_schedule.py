"""The asynchronous sampling rule (navbench.config.schedule, section 3.2) and the fusion rules'
local filters (navbench.config.fusion_rules), tested directly: the exact GCD tick, its refusals,
the sample times and their ticks, the cases (a)-(d) and the sets of other sensors."""

from fractions import Fraction

import numpy as np
import pytest

from navbench.config import fusion_rules, schedule


def test_the_tick_is_the_exact_gcd_of_the_intervals_and_phases():
    assert schedule.exact(1 / 3, "k") == Fraction(1, 3)  # the decimal or ratio a float was written as
    # 0.1 s and 0.3 s are not exact in binary; their GCD with 1 s is exactly 1/10 s
    assert schedule.gcd({"a": 1.0, "b": 0.3, "c": 0.1}) == Fraction(1, 10)
    assert schedule.gcd({"a": 1.0, "b": 0.25}) == Fraction(1, 4)
    assert schedule.gcd({"a": 1.0, "phase": 0.0}) == 1  # a zero phase adds nothing
    tick = schedule.fusion_tick(0.01, Fraction(1, 100), {"beidou": (1.0, 0.5), "dvl": (0.1, 0.0)})
    assert tick == Fraction(1, 100)  # the SINS interval divides them all
    assert schedule.fusion_tick(0.1, Fraction(1, 100), {"beidou": (1.0, 0.0), "dvl": (0.3, 0.0)}) == Fraction(1, 10)


@pytest.mark.parametrize(
    "call, key, detail",
    [
        (lambda: schedule.exact(0.5000001, "dvl.interval_s"), "dvl.interval_s", "not a ratio of integers"),
        (lambda: schedule.exact(2**0.5, "beidou.phase_s"), "beidou.phase_s", "not a ratio of integers"),
        (
            lambda: schedule.gcd({"a.interval_s": 1.0, "b.interval_s": 1.00001}),
            "a.interval_s=1, b.interval_s=1.00001",
            "no common divisor",
        ),
        (
            lambda: schedule.fusion_tick(0.01, Fraction(1, 100), {"dvl": (0.1, 0.0)}, tick_s=0.015),
            "fusion.tick_s",
            "not a multiple of the IMU interval",
        ),
        (
            lambda: schedule.fusion_tick(0.015, Fraction(1, 100), {"dvl": (0.03, 0.0)}),
            "fusion.sins_interval_s=0.015",
            "not a multiple of the IMU interval",
        ),
    ],
)
def test_intervals_without_a_usable_tick_are_refused_naming_the_keys(call, key, detail):
    with pytest.raises(schedule.ScheduleError) as err:
        call()
    assert err.value.key.startswith(key) and detail in err.value.detail, str(err.value)


def test_sample_times_and_the_tick_each_sample_is_applied_at():
    t = schedule.sample_times(0.3, 0.1, 1.0)
    np.testing.assert_allclose(t, [0.1, 0.4, 0.7, 1.0])  # the last one at the end, within 1 ns
    assert len(schedule.sample_times(1.0, 0.0, 3.0 - 1e-12)) == 4
    tick = Fraction(1, 10)
    np.testing.assert_array_equal(schedule.tick_of(t, tick), [1, 4, 7, 10])  # on a tick: that tick
    np.testing.assert_array_equal(schedule.tick_of([0.0, 0.05, 0.1000000001, 0.11], tick), [0, 1, 1, 2])


def test_case_counts_are_the_papers_cases_and_the_sets_of_other_sensors():
    bd = np.array([1, 0, 1, 0, 0, 1], bool)
    dvl = np.array([1, 1, 0, 0, 1, 1], bool)
    paper = schedule.case_counts({"bd": bd, "dvl": dvl}, 6)
    assert paper == {"a_bd_only": 1, "b_dvl_only": 2, "c_both": 2, "d_none": 1}
    assert schedule.case_counts({"dvl": dvl}, 6) == {"a_bd_only": 0, "b_dvl_only": 4, "c_both": 0, "d_none": 2}
    fix = np.array([0, 0, 0, 1, 1, 0], bool)
    more = schedule.case_counts({"bd": bd, "bdfix": fix}, 6)
    assert {k: more[k] for k in schedule.CASES} == {"a_bd_only": 3, "b_dvl_only": 0, "c_both": 0, "d_none": 3}
    assert {k: v for k, v in more.items() if k.startswith("sampled_")} == {
        "sampled_none": 1,
        "sampled_bd": 3,
        "sampled_bdfix": 2,
        "sampled_bd+bdfix": 0,
    }
    assert sum(v for k, v in more.items() if k.startswith("sampled_")) == 6


@pytest.mark.parametrize(
    "rule, sensors, expect",
    [
        (None, ("bd", "dvl"), ("paper_exact", ())),
        ("paper", ("bd", "dvl"), ("paper", ())),
        ("federated", ("bd", "dvl", "bdfix"), ("federated", ((0,), (1,), (2,)))),
        ("centralized", ("bd", "dvl"), ("single", ((0, 1),))),
        ("federated", ("dvl",), ("single", ((0,),))),  # one sensor: one filter, whatever the rule
        (None, ("bd",), ("single", ((0,),))),
    ],
)
def test_each_rule_makes_its_local_filters_of_the_rows_sensors(rule, sensors, expect):
    assert fusion_rules.resolve(rule, sensors) == expect


def test_every_fusing_rule_is_a_rule():
    assert set(fusion_rules.FUSING) < set(fusion_rules.RULES)
    assert "centralized" not in fusion_rules.FUSING
