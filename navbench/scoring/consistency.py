"""Filter consistency across Monte Carlo runs, as the field tests it (Bar-Shalom, Li and
Kirubarajan 2001, section 5.4): the ensemble NEES and NIS at each record time against their
chi-square bands for N runs, the average NEES (ANEES) and each state's normalised squared error,
each with how far chance moves it: the runs are independent, the records of a run are not (a heading
error lasts hours), so the intervals come from resampling runs (the bootstrap), never records.

The convention of every error here is the estimation error e = x_hat - x (docs/model.md,
"Consistency"); the per-run time averages of metrics.json (navbench.scoring.series.run_metrics) are the
second view. Pure numpy: the series come in as arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.stats import chi2

LEVEL = 0.95
RESAMPLES = 400  # bootstrap resamples of the runs (seeded: the same runs give the same intervals)
RESAMPLING_SEED = 2014


@dataclass(frozen=True)
class Ensemble:
    """An ensemble statistic over the records: its value at each record (the mean over the runs),
    the two-sided LEVEL band at each record, and over the scored records the share inside the band
    and the statistic's average divided by its dimension (ANEES / ANIS: 1 when consistent), with
    average_ci, its LEVEL interval over resampled runs, and chance_share, the share inside the band
    that a consistent filter whose runs' records are correlated as these are falls below in
    1 - LEVEL of its ensembles (_chance_share). Flagged when the interval excludes 1 or the share
    is below chance_share: a per-record share of 90 % is not a finding for runs whose NEES
    drifts for hours (docs/model.md, "SINS/DVL consistency")."""

    dim: int
    runs: int
    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    inside_share: float
    average: float
    average_ci: tuple[float, float]
    chance_share: float

    @property
    def flagged(self) -> bool:
        return not self.average_ci[0] <= 1.0 <= self.average_ci[1] or self.inside_share < self.chance_share


def _band(dim: int, samples: np.ndarray, level: float = LEVEL) -> tuple[np.ndarray, np.ndarray]:
    """The band of the mean of `samples` independent chi-square(dim) values, per element (NaN for none)."""
    n = np.asarray(samples, dtype=float)
    safe = np.where(n > 0, n, 1.0)
    lo = chi2.ppf((1.0 - level) / 2.0, dim * safe) / safe
    hi = chi2.ppf((1.0 + level) / 2.0, dim * safe) / safe
    return np.where(n > 0, lo, np.nan), np.where(n > 0, hi, np.nan)


def resampled_runs(runs: int) -> np.ndarray:
    """(RESAMPLES, runs): each row the weights of one draw of `runs` runs with replacement (counts / runs)."""
    rng = np.random.default_rng(RESAMPLING_SEED)
    return rng.multinomial(runs, np.full(runs, 1.0 / runs), size=RESAMPLES) / runs


def _ratio(weights, sums, counts):
    """The pooled statistic per record, sum_i w_i sums_i / sum_i w_i counts_i, NaN without a count."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        total, count = weights @ sums, weights @ counts
        return np.where(count > 0, total / np.where(count > 0, count, 1.0), np.nan), count


def _average(value, count, ok, dim) -> np.ndarray:
    """The count-weighted average over the records `ok` of value (..., records), over dim."""
    w = np.where(ok, count, 0.0)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.sum(np.where(ok, value, 0.0) * w, axis=-1) / np.sum(w, axis=-1) / dim


def _inside(value, lo, hi, ok) -> np.ndarray:
    return np.mean((value[..., ok] >= lo[ok]) & (value[..., ok] <= hi[ok]), axis=-1)


def _chance_share(weights, sums, counts, value, lo, hi, ok, dim) -> float:
    """The 1 - LEVEL quantile of the share inside the band of the ensembles of the resampled runs
    (weights: resampled_runs), each run's statistic scaled at every record so that the ensemble is
    exactly dim there: a consistent filter whose runs' records are correlated over time as these are
    (the band of the original counts)."""
    scale = np.where(ok & (value > 0), dim / np.where(value > 0, value, 1.0), 1.0)
    resampled, _ = _ratio(weights, sums * scale, counts)
    return float(np.quantile(_inside(resampled, lo, hi, ok), 1.0 - LEVEL))


def _interval(resampled: np.ndarray) -> tuple[float, float]:
    """The two-sided LEVEL percentile interval of a statistic's resampled values (a diverged run's
    infinities kept: the interval is then infinite, not a warning)."""
    with np.errstate(invalid="ignore"):
        lo, hi = np.nanquantile(resampled, [(1.0 - LEVEL) / 2.0, (1.0 + LEVEL) / 2.0])
    return float(lo), float(hi)


def _summarise(dim: int, sums: np.ndarray, counts: np.ndarray, lo, hi, scored) -> Ensemble:
    """The Ensemble of per-run statistics pooled as sum(sums) / sum(counts) at each record."""
    runs = len(sums)
    value, count = _ratio(np.ones(runs), sums, counts)
    ok = scored & np.isfinite(value) & (count > 0)
    if not ok.any():
        return Ensemble(dim, runs, value, lo, hi, float("nan"), float("nan"), (float("nan"),) * 2, float("nan"))
    weights = resampled_runs(runs)
    resampled, resampled_count = _ratio(weights, sums, counts)
    averages = _average(resampled, resampled_count, ok, dim)
    ci = _interval(averages)
    return Ensemble(
        dim,
        runs,
        value,
        lo,
        hi,
        float(_inside(value, lo, hi, ok)),
        float(_average(value, count, ok, dim)),
        ci,
        _chance_share(weights, sums, counts, value, lo, hi, ok, dim),
    )


def ensemble_nees(nees: np.ndarray, dim: int, scored: np.ndarray) -> Ensemble:
    """nees (runs, records): the ensemble NEES (1/N) sum_i eps_i(t) against chi2(dim N)/N (ch. 5.4.2);
    scored (records,): the records the share inside and the ANEES are taken over."""
    nees = np.asarray(nees, dtype=float)
    lo, hi = _band(dim, np.full(nees.shape[1], nees.shape[0]))
    return _summarise(dim, nees, np.ones_like(nees), lo, hi, np.asarray(scored, bool))


def ensemble_nis(sums: np.ndarray, updates: np.ndarray, dim: int, scored: np.ndarray) -> Ensemble:
    """sums, updates (runs, records): each record interval's sum of a sensor's NIS and its number
    of updates. The ensemble NIS of an interval is the NIS summed over its updates in every run
    divided by their number, against the band of that many chi-square(dim) values (NaN without one)."""
    sums, updates = np.asarray(sums, float), np.asarray(updates, float)
    lo, hi = _band(dim, np.sum(updates, axis=0))
    return _summarise(dim, sums, updates, lo, hi, np.asarray(scored, bool))


class Normalised(NamedTuple):
    """A state's mean normalised squared error (1 when its variance is right) and its LEVEL interval
    over resampled runs."""

    mean: float
    lo: float
    hi: float


def normalised_squared_errors(errors: np.ndarray, sigmas: np.ndarray, scored: np.ndarray) -> Normalised:
    """errors, sigmas (runs, records) of one state: the mean of (e / sigma)^2 over the runs and the
    scored records, and its interval from each run's mean resampled."""
    e, s = np.asarray(errors, float)[:, scored], np.asarray(sigmas, float)[:, scored]
    if not e.size:
        return Normalised(float("nan"), float("nan"), float("nan"))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        per_run = np.mean((e / s) ** 2, axis=1)
    with np.errstate(over="ignore", invalid="ignore"):
        lo, hi = _interval(resampled_runs(len(per_run)) @ per_run)
    return Normalised(float(np.mean(per_run)), float(lo), float(hi))


NAVIGATION_ERRORS = {  # state: the series' estimate, truth and sigma of its error
    "east_velocity": ("est_vE_mps", "truth_vE_mps", "sigma_dvE_mps"),
    "north_velocity": ("est_vN_mps", "truth_vN_mps", "sigma_dvN_mps"),
    "heading": ("est_heading_deg", "truth_heading_deg", "sigma_phi_z_rad"),
}
NAVIGATION_KEYS = tuple(k for triple in NAVIGATION_ERRORS.values() for k in triple)


def navigation_normalised(series: dict, scored: np.ndarray) -> dict[str, Normalised]:
    """normalised_squared_errors of each NAVIGATION_ERRORS state from the runs' stacked series
    (runs x records): estimate minus truth against the sigma, the heading wrapped and in radians
    against phi_z's sigma."""
    out = {}
    for state, (est, truth, sigma) in NAVIGATION_ERRORS.items():
        err = series[est] - series[truth]
        if state == "heading":
            err = np.deg2rad((err + 180.0) % 360.0 - 180.0)
        out[state] = normalised_squared_errors(err, series[sigma], scored)
    return out
