"""Irregular IMU intervals (issue 21 item 3, docs/recordings.md): a recording whose IMU samples
come with jitter and gaps, as real logs do, replays on the nominal grid (replay.on_the_grid: the
running sum of the increments, linear between sample times); a gap beyond imu.max_interval_s is
refused (test_recording's bad-recording classes)."""

import numpy as np

from helpers import scored
from navbench import store
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording, replay
from test_recording import recorded, small  # noqa: F401 (fixtures)


def test_a_constant_rate_sampled_at_any_intervals_gives_the_same_grid_increments():
    rng = np.random.default_rng(1)
    t = np.cumsum(0.01 * rng.uniform(0.4, 1.6, 300))  # intervals of 0.004-0.016 s at a nominal 100 Hz
    t += 0.005 - t[0]  # the first interval starts before t = 0
    rate = np.array([0.1, -2.0, 9.8])
    grid = replay.on_the_grid(t, recording.intervals(t, 100.0)[:, None] * rate, 100.0, int(t[-1] * 100))
    np.testing.assert_allclose(grid, np.tile(rate * 0.01, (len(grid), 1)), rtol=0, atol=1e-13)


def _jitter(folder, rng):
    """imu.csv moved to sample times 0.004-0.016 s apart, one interval of 0.02 s among them: each
    increment the regular increments' running sum between its times."""
    table = recording.read_csv(folder / "imu.csv")
    t, inc = table.data[:, 0], table.data[:, 1:]
    total = np.vstack([np.zeros(inc.shape[1]), np.cumsum(inc, axis=0)])
    times = np.cumsum(0.01 * rng.uniform(0.4, 1.6, 2 * len(t)))
    times = np.append(times[times < t[-1]], t[-1])
    times = np.delete(times, 1000)  # a dropped sample: the interval 0.02 s on average, its increment kept
    at = np.concatenate([[times[0] - 0.01], times])
    jittered = np.diff(np.column_stack([np.interp(at, np.concatenate([[0.0], t]), c) for c in total.T]), axis=0)
    store.write_csv(folder / "imu.csv", table.columns, np.column_stack([times, jittered]))
    return np.diff(times)


def test_a_jittered_recording_replays_within_half_a_metre_of_its_regular_twin(small):
    folder, cfg = small
    exp = batch_file.load(cfg)[0].exp
    regular = scored(exp, 0, *execute.simulate(exp, 0))
    steps = _jitter(folder, np.random.default_rng(2))
    assert steps.min() < 0.005 and steps.max() > 0.0155 and not recording.regular(np.cumsum(steps), 100.0)
    jittered = scored(exp, 0, *execute.simulate(exp, 0))
    lengths = [k for k in regular if k.endswith("_m")]
    assert set(jittered) == set(regular) and len(lengths) >= 4
    worst = max(abs(jittered[k] - regular[k]) for k in lengths)
    assert 0.0 < worst < 0.5, (worst, {k: (regular[k], jittered[k]) for k in lengths})
