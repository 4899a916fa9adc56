"""Filter consistency across Monte Carlo runs, as the field tests it (Bar-Shalom, Li and
Kirubarajan 2001, section 5.4): the ensemble NEES and NIS at each record time against their
chi-square bands for N runs, the average NEES (ANEES) and each state's normalised squared error.

The convention of every error here is the estimation error e = x_hat - x (docs/model.md,
"Consistency"); the per-run time averages of metrics.json (navbench.scoring.series.run_metrics) are the
second view. Pure numpy: the series come in as arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

LEVEL = 0.95
FLAG_OUTSIDE_SHARE = 2 * (1.0 - LEVEL)  # a line is flagged when its statistic leaves the band twice as often as chance


@dataclass(frozen=True)
class Ensemble:
    """An ensemble statistic over the records: its value at each record (the mean over the runs),
    the two-sided LEVEL band at each record, and over the scored records the share inside the band
    and the statistic's average divided by its dimension (ANEES / ANIS: 1 when consistent)."""

    dim: int
    runs: int
    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    inside_share: float
    average: float

    @property
    def flagged(self) -> bool:
        return 1.0 - self.inside_share > FLAG_OUTSIDE_SHARE


def _band(dim: int, samples: np.ndarray, level: float = LEVEL) -> tuple[np.ndarray, np.ndarray]:
    """The band of the mean of `samples` independent chi-square(dim) values, per element (NaN for none)."""
    n = np.asarray(samples, dtype=float)
    safe = np.where(n > 0, n, 1.0)
    lo = chi2.ppf((1.0 - level) / 2.0, dim * safe) / safe
    hi = chi2.ppf((1.0 + level) / 2.0, dim * safe) / safe
    return np.where(n > 0, lo, np.nan), np.where(n > 0, hi, np.nan)


def _summarise(dim, runs, value, lo, hi, scored, weights) -> Ensemble:
    ok = scored & np.isfinite(value)
    inside = float(np.mean((value[ok] >= lo[ok]) & (value[ok] <= hi[ok]))) if ok.any() else float("nan")
    average = (
        float(np.average(value[ok], weights=weights[ok]) / dim) if ok.any() and weights[ok].sum() > 0 else float("nan")
    )
    return Ensemble(dim, runs, value, lo, hi, inside, average)


def ensemble_nees(nees: np.ndarray, dim: int, scored: np.ndarray) -> Ensemble:
    """nees (runs, records): the ensemble NEES (1/N) sum_i eps_i(t) against chi2(dim N)/N (ch. 5.4.2);
    scored (records,): the records the share inside and the ANEES are taken over."""
    nees = np.asarray(nees, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):
        value = np.mean(nees, axis=0)
    lo, hi = _band(dim, np.full(value.shape, nees.shape[0]))
    return _summarise(dim, nees.shape[0], value, lo, hi, np.asarray(scored, bool), np.ones_like(value))


def ensemble_nis(sums: np.ndarray, updates: np.ndarray, dim: int, scored: np.ndarray) -> Ensemble:
    """sums, updates (runs, records): each record interval's sum of a sensor's NIS and its number
    of updates. The ensemble NIS of an interval is the NIS summed over its updates in every run
    divided by their number, against the band of that many chi-square(dim) values (NaN without one)."""
    total, count = np.sum(np.asarray(sums, float), axis=0), np.sum(np.asarray(updates, float), axis=0)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        value = np.where(count > 0, total / np.where(count > 0, count, 1.0), np.nan)
    lo, hi = _band(dim, count)
    return _summarise(dim, np.asarray(sums).shape[0], value, lo, hi, np.asarray(scored, bool) & (count > 0), count)


def normalised_squared_errors(errors: np.ndarray, sigmas: np.ndarray, scored: np.ndarray) -> float:
    """errors, sigmas (runs, records) of one state: the mean of (e / sigma)^2 over the runs and the
    scored records (1 when the state's variance is right)."""
    e, s = np.asarray(errors, float)[:, scored], np.asarray(sigmas, float)[:, scored]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return float(np.mean((e / s) ** 2)) if e.size else float("nan")


NAVIGATION_ERRORS = {  # state: the series' estimate, truth and sigma of its error
    "east_velocity": ("est_vE_mps", "truth_vE_mps", "sigma_dvE_mps"),
    "north_velocity": ("est_vN_mps", "truth_vN_mps", "sigma_dvN_mps"),
    "heading": ("est_heading_deg", "truth_heading_deg", "sigma_phi_z_rad"),
}
NAVIGATION_KEYS = tuple(k for triple in NAVIGATION_ERRORS.values() for k in triple)


def navigation_normalised(series: dict, scored: np.ndarray) -> dict[str, float]:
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
