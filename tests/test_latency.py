"""Latency compensation (issue 12, item 1): a late sample applied at its own sample time.

`fusion.latency: compensate` re-runs the loop from the sample tick on arrival (navbench.fusion.latency);
`ignore` applies the sample at its arrival tick as if taken then (the behaviour before).
"""

import subprocess
import sys

import jax
import numpy as np
import pytest

from helpers import PAPER_BASE, table2_run
from navbench import config
from navbench.fusion import latency, loop
from navbench.fusion.runner import prepare, run_experiment
from navbench.physics.trajectory import Motion
from navbench.scoring import metrics
from navbench.sensors.simulation import streams


def _on_time_inputs(inputs):
    """The compensated run's inputs for the plain loop: every sample at its sample tick, those
    that never arrive within the run dropped (the filter that had each sample on time)."""
    n = inputs.record_flag.shape[0]
    return inputs._replace(
        rewind=None, aiding=tuple(loop.SensorTicks(t.flag & (t.arrive <= n - 1), t.t, t.z) for t in inputs.aiding)
    )


@pytest.mark.parametrize(
    "kind, rule, feedback",
    [
        ("ckf", "paper_exact", "closed"),
        ("ekf", "federated", "closed"),
        ("srckf", "centralized", "open"),
        ("ukf", "paper", "closed"),
    ],
)
def test_compensated_filter_equals_the_filter_with_the_samples_on_time(kind, rule, feedback):
    """Both sensors late (Beidou 1.2 s, DVL 0.3 s: several samples in flight, arrivals between
    ticks): after the run, every filter and the SINS equal those of the plain loop given each
    sample at its sample tick, for each filter kind, fusion rule and feedback, on the paper's
    nonlinear model (the re-filtering is exact, so no linear model is needed for equality)."""
    exp = table2_run(
        30.0, filter__kind=kind, fusion__rule=rule, filter__feedback=feedback, beidou__latency_s=1.2, dvl__latency_s=0.3
    )
    motion = Motion(exp.trajectory)
    st, num, c0, inputs = prepare(exp, motion, streams(exp, motion, 0))
    assert inputs.rewind is not None and int(inputs.rewind.max()) == 24  # 1.2 s / 0.05 s
    late, (lat, _), _ = latency.run(st, int(inputs.rewind.max()), num, c0, inputs)
    on_time, (lat_ref, _), _ = loop.run(st, num, c0, _on_time_inputs(inputs))
    for a, b in zip(jax.tree.leaves(late), jax.tree.leaves(on_time)):
        a, b = np.asarray(a), np.asarray(b)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(1.0, float(np.max(np.abs(b), initial=0))))
    assert bool(late.fused.ok) and int(late.fused.step) > 0
    # before the end, the compensated estimate lacks the samples in flight: not the on-time one
    assert np.max(np.abs(np.asarray(lat) - np.asarray(lat_ref))) > 0


def _max_position_error(exp, run_index):
    r = run_experiment(exp, run_index)
    assert r.failure == ""
    return metrics.table_metrics(r.t_s, r.lat, r.lon, r.truth_lat, r.truth_lon, exp.metrics.eval_start_s)[
        "max_position_error_m"
    ]


@pytest.mark.slow
def test_beidou_latency_2s_compensated_matches_zero_latency_and_ignore_is_worse():
    """1,800 s of the paper run (SINS/BD/DVL, CKF), seeds 0 and 1, scored from 900 s: Beidou
    latency 2 s compensated is within 10 % of no latency; ignored, the stale pseudo-ranges of a
    ship at up to 16 m/s pull the estimate back by metres."""
    zero, comp, ign = (
        [_max_position_error(table2_run(1800.0, **sets), k) for k in (0, 1)]
        for sets in ({}, {"beidou__latency_s": 2.0}, {"beidou__latency_s": 2.0, "fusion__latency": "ignore"})
    )
    zero, comp, ign = np.mean(zero), np.mean(comp), np.mean(ign)
    assert abs(comp - zero) <= 0.10 * zero, (zero, comp, ign)
    assert ign > 1.5 * zero and ign > comp + 1.0, (zero, comp, ign)


def test_zero_latency_runs_the_plain_loop():
    """With no late sample, compensate builds exactly the inputs of ignore (the plain loop)."""
    a, b = table2_run(20.0), table2_run(20.0, fusion__latency="ignore")
    motion = Motion(a.trajectory)
    s = streams(a, motion, 0)
    ia, ib = prepare(a, motion, s).inputs, prepare(b, motion, s).inputs
    assert ia.rewind is None and ib.rewind is None
    for x, y in zip(jax.tree.leaves(ia), jax.tree.leaves(ib)):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


@pytest.mark.parametrize(
    "sets, key, detail",
    [
        (["beidou.latency_s=11"], "beidou.latency_s", "exceeds fusion.latency_buffer_s"),
        (["dvl.latency_s=3", "fusion.latency_buffer_s=2"], "dvl.latency_s", "exceeds fusion.latency_buffer_s"),
        (["beidou.latency_s=20", "duration_s=20", "fusion.latency=ignore"], "beidou.latency_s", "shorter than the run"),
        (["dvl.latency_s=0.5", "filter.backend=filterpy"], "fusion.latency", "jitted loop only"),
        (["fusion.latency=late"], "fusion.latency", ""),
    ],
)
def test_bad_latency_config_is_one_line_naming_the_key(sets, key, detail):
    """Every sensor's latency against the buffer and the run, compensation with the filterpy backend."""
    with pytest.raises(config.ConfigError) as info:
        config.load(PAPER_BASE, sets + ["metrics.eval_start_s=10"] * ("duration_s=20" in sets))
    msg = str(info.value)
    assert "\n" not in msg and f"{key}: " in msg and detail in msg


def test_cli_refuses_a_latency_longer_than_the_buffer_exit_2():
    proc = subprocess.run(
        [sys.executable, "-m", "navbench", "validate", str(PAPER_BASE), "--set", "beidou.latency_s=12"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "beidou.latency_s" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert config.load(PAPER_BASE, ["beidou.latency_s=12", "fusion.latency=ignore"]).beidou.latency_s == 12
