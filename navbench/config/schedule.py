"""The asynchronous sampling rule of the paper's section 3.2.

The fusion tick is the greatest common divisor of the sensor intervals (and phase offsets),
computed exactly in rational arithmetic (0.1 s is not exact in binary): docs/model.md reads the
printed dT = min(T)/GCD(T) as dT = GCD(T1, T2, T3), "the maximal sampling interval which can
sample all of sensors' measurements". At tick k the cases are (a) BD only, (b) DVL only,
(c) both, (d) none; with other aiding sensors, which set of a run's sensors sampled at k.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

MAX_DENOMINATOR = 10**6
TIME_TOLERANCE_S = 1e-6  # how far apart two sample times may be and count as one (ns stamps, times through text)
MIN_TICK_S = Fraction(1, 10**4)
PAPER_SENSORS = ("bd", "dvl")  # the sensor keys (navbench.sensors) of the paper's cases
CASES = ("a_bd_only", "b_dvl_only", "c_both", "d_none")


class ScheduleError(ValueError):
    """Intervals that admit no usable common tick: `key` names the config key(s), `detail` says why."""

    def __init__(self, key: str, detail: str):
        super().__init__(f"{key}: {detail}")
        self.key, self.detail = key, detail


def exact(value: float, key: str) -> Fraction:
    """The decimal a float was written as (0.1 -> 1/10); refuses values that are not a ratio of
    small integers (denominator above 1e6)."""
    frac = Fraction(value).limit_denominator(MAX_DENOMINATOR)
    if abs(float(frac) - value) > 1e-12 * max(1.0, abs(value)):
        raise ScheduleError(key, f"{value!r} s is not a ratio of integers with denominator <= {MAX_DENOMINATOR}")
    return frac


def gcd(values: dict[str, float]) -> Fraction:
    """Exact GCD of positive durations (s), keyed by config key for the error message."""
    fracs = {k: exact(v, k) for k, v in values.items() if v != 0}
    den = math.lcm(*(f.denominator for f in fracs.values()))
    g = Fraction(math.gcd(*(int(f * den) for f in fracs.values())), den)
    if g < MIN_TICK_S:
        keys = ", ".join(f"{k}={v:g}" for k, v in values.items() if v != 0)
        raise ScheduleError(keys, f"no common divisor of at least {float(MIN_TICK_S):g} s (GCD is {float(g):.3g} s)")
    return g


def fusion_tick(
    sins_interval_s: float, imu_interval: Fraction, streams: dict[str, tuple[float, float]], tick_s: float | None = None
) -> Fraction:
    """The fusion tick: GCD of the SINS interval and each stream's (interval, phase), or the
    given tick_s (the "conventional" coarser subdivision), which must be a multiple of the
    IMU interval like the GCD."""
    values = {"fusion.sins_interval_s": sins_interval_s}
    for name, (interval, phase) in streams.items():
        values[f"{name}.interval_s"] = interval
        values[f"{name}.phase_s"] = phase
    tick = gcd(values) if tick_s is None else exact(tick_s, "fusion.tick_s")
    if (tick / imu_interval).denominator != 1:
        keys = "fusion.tick_s" if tick_s is not None else ", ".join(f"{k}={v:g}" for k, v in values.items() if v != 0)
        raise ScheduleError(
            keys, f"the fusion tick {float(tick):g} s is not a multiple of the IMU interval {float(imu_interval):g} s"
        )
    return tick


def sample_times(interval_s: float, phase_s: float, duration_s: float) -> np.ndarray:
    """Sample times phase_s + k interval_s (k = 0, 1, ...) up to duration_s (1 ns tolerance)."""
    n = int(np.floor((duration_s - phase_s) / interval_s + 1e-9)) + 1
    return phase_s + np.arange(n) * interval_s


def tick_of(times_s: np.ndarray, tick: Fraction) -> np.ndarray:
    """Index k of the first tick k * tick at or after each time: a sample is processed at the
    tick it falls on, or the next one when the tick is coarser (k = 0, a sample at t = 0,
    comes before the loop's first tick)."""
    return np.ceil(np.asarray(times_s) / float(tick) - 1e-9).astype(np.int64)


def case_counts(flags: dict[str, np.ndarray], n_ticks: int) -> dict[str, int]:
    """How many of n_ticks ticks fell in each case, from each sensor's per-tick sample flags
    (by key, in the run's order): the paper's (a)-(d) by whether Beidou and the DVL sampled (a
    sensor the run lacks never does), and, for a run with any other sensor, also each set of its
    sensors that sampled together: sampled_<key>[+<key>...], sampled_none."""
    no_sample = np.zeros(n_ticks, bool)
    bd, dv = (np.asarray(flags.get(key, no_sample), bool) for key in PAPER_SENSORS)
    out = {
        CASES[0]: int(np.sum(bd & ~dv)),
        CASES[1]: int(np.sum(~bd & dv)),
        CASES[2]: int(np.sum(bd & dv)),
        CASES[3]: int(np.sum(~bd & ~dv)),
    }
    if set(flags) <= set(PAPER_SENSORS):
        return out
    keys = list(flags)
    sampled = np.column_stack([np.asarray(flags[k], bool) for k in keys]) @ (1 << np.arange(len(keys)))
    for code, n in enumerate(np.bincount(sampled, minlength=1 << len(keys)).tolist()):
        out["sampled_" + ("+".join(k for j, k in enumerate(keys) if code >> j & 1) or "none")] = n
    return out
