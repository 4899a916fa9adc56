"""Streams on another clock (issue 21 item 3, docs/recordings.md): a stream's clock_offset_s (its
time stamps minus the IMU's clock), stated in recording.yaml or set in the config, is taken off
its sample and arrival times before the fusion; zero keeps every number and the run's identity."""

import numpy as np
import yaml

from helpers import PAPER_BASE, edit_recording_yaml, scored
from navbench import config, store
from navbench.pipeline import batch_file, execute, runs
from navbench.recordings import recording
from navbench.scoring import golden

OFFSET_S = 0.5


def _late_beidou(folder):
    """beidou.csv stamped OFFSET_S late: its t_s and arrival_s on a clock running ahead."""
    table = recording.read_csv(folder / "beidou.csv")
    data = table.data.copy()
    for name in ("t_s", "arrival_s"):
        data[:, table.columns.index(name)] += OFFSET_S
    store.write_csv(folder / "beidou.csv", table.columns, data)


def _score(cfg, *overrides):
    exp = batch_file.load(cfg, list(overrides))[0].exp
    return scored(exp, 0, *execute.run_inputs(exp, 0))


def test_a_stated_or_configured_clock_offset_puts_the_stream_back_on_the_imu_clock(small):
    folder, cfg = small
    on_time = _score(cfg)
    _late_beidou(folder)
    late = _score(cfg)
    edit_recording_yaml(lambda m: m["streams"]["beidou"].update(clock_offset_s=OFFSET_S))(folder)
    stated = _score(cfg)
    edit_recording_yaml(lambda m: m["streams"]["beidou"].pop("clock_offset_s"))(folder)
    configured = _score(cfg, f"beidou.clock_offset_s={OFFSET_S}")
    lengths = [k for k in on_time if k.endswith("_m")]
    for corrected in (stated, configured):
        d = golden.distance({"r": corrected}, {"r": on_time})
        assert d.within(1e-6), d.summary(1e-6)
    assert max(abs(late[k] - on_time[k]) for k in lengths) > 1.0, {k: (on_time[k], late[k]) for k in lengths}


def test_a_zero_clock_offset_stays_out_of_the_dump_and_the_run_identity():
    base = config.load(PAPER_BASE)
    zero = config.load(PAPER_BASE, ["dvl.clock_offset_s=0"])
    assert "clock_offset_s" not in yaml.safe_load(config.dump(base))["dvl"] and runs.config_key(
        zero
    ) == runs.config_key(base)
    late = config.load(PAPER_BASE, ["dvl.clock_offset_s=-0.25"])
    assert yaml.safe_load(config.dump(late))["dvl"]["clock_offset_s"] == -0.25
    np.testing.assert_equal(config.validate(yaml.safe_load(config.dump(late)), "config.yaml").dvl.clock_offset_s, -0.25)
