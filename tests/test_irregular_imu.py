"""Irregular IMU intervals (issue 21 item 3, docs/recordings.md): a recording whose IMU samples
come with jitter and gaps, as real logs do, replays on the nominal grid (replay.on_the_grid: the
running sum of the increments, linear between sample times); a gap beyond imu.max_interval_s is
refused (test_recording's bad-recording classes)."""

import numpy as np

from helpers import jitter_imu, scored
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording, replay


def test_a_constant_rate_sampled_at_any_intervals_gives_the_same_grid_increments():
    rng = np.random.default_rng(1)
    t = np.cumsum(0.01 * rng.uniform(0.4, 1.6, 300))  # intervals of 0.004-0.016 s at a nominal 100 Hz
    t += 0.005 - t[0]  # the first interval starts before t = 0
    rate = np.array([0.1, -2.0, 9.8])
    grid = replay.on_the_grid(t, recording.intervals(t, 100.0)[:, None] * rate, 100.0, int(t[-1] * 100))
    np.testing.assert_allclose(grid, np.tile(rate * 0.01, (len(grid), 1)), rtol=0, atol=1e-13)


def test_a_jittered_recording_replays_within_half_a_metre_of_its_regular_twin(small):
    folder, cfg = small
    exp = batch_file.load(cfg)[0].exp
    regular = scored(exp, 0, *execute.run_inputs(exp, 0))
    steps = jitter_imu(folder, np.random.default_rng(2))
    assert steps.min() < 0.005 and steps.max() > 0.0155 and not recording.regular(np.cumsum(steps), 100.0)
    jittered = scored(exp, 0, *execute.run_inputs(exp, 0))
    lengths = [k for k in regular if k.endswith("_m")]
    assert set(jittered) == set(regular) and len(lengths) >= 4
    worst = max(abs(jittered[k] - regular[k]) for k in lengths)
    assert 0.0 < worst < 0.5, (worst, {k: (regular[k], jittered[k]) for k in lengths})
