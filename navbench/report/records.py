"""The records the report modules pass between them: a table line aggregated over its Monte Carlo
runs (report.results.aggregate) with the statistics of each metric, its mean NEES / NIS against the
runs' chi-square bands and the paper's printed errors; a line of the batch with runs not done; an
experiment folder's status (`navbench ls`); a line's ensemble consistency from its series.

In memory only: what is written to or read from disk (metrics.json, experiment.json,
results.parquet, the CSV tables) keeps its own form.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from navbench.scoring.consistency import Ensemble, Normalised


@dataclass(frozen=True)
class MetricStatistics:
    """One metric over a line's runs, in the metric's unit: the mean, the sample standard deviation
    (None for one run), the mean magnitude and the worst run (the value of largest magnitude, its
    sign kept)."""

    mean: float
    std: float | None
    mean_abs: float
    worst: float


@dataclass(frozen=True)
class ConsistencyMean:
    """A mean NEES or NIS over the runs of a line that have it: its mean, the mean of their 95 %
    chi-square bands [band_lo, band_hi] (each for its run's length) and how many of the runs lie
    outside their own band."""

    mean: float
    band_lo: float
    band_hi: float
    runs_outside: int
    runs: int


@dataclass(frozen=True)
class PaperErrors:
    """The maximal errors the paper prints for a row (its Tables 2 and 3)."""

    north_m: float
    east_m: float
    position_m: float


@dataclass(frozen=True)
class AggregatedLine:
    """One table line (a row at a sweep point) over its Monte Carlo runs. metrics holds the
    statistics of results.METRIC_KEYS, extra those of the metrics asked for by `--columns`,
    consistency the mean NEES / NIS by key (results.consistency_keys); paper the paper's errors of
    the row, shown only for a line without a sweep point whose duration and scoring window are the
    paper's (paper_left_out says why they are not). A line of the batch without a done run
    (table_lines.with_missing) has runs 0 and no statistics; planned is the number of runs the
    batch planned where some are not done (None where all are)."""

    experiment: str
    row: str
    point: dict  # the sweep point, key path -> value ({} without a sweep)
    runs: int
    diverged: int  # how many of the runs diverged
    config: dict = field(default_factory=dict)  # the first run's config.yaml
    run_indices: tuple[int, ...] = ()
    metrics: dict[str, MetricStatistics] = field(default_factory=dict)
    consistency: dict[str, ConsistencyMean] = field(default_factory=dict)
    extra: dict[str, MetricStatistics] = field(default_factory=dict)
    paper: PaperErrors | None = None
    paper_left_out: str = ""
    overrides: tuple[str, ...] = ()  # the --set KEY=VALUE of the batch
    planned: int | None = None


@dataclass(frozen=True)
class IncompleteLine:
    """A line of the batch with fewer complete runs than it planned (done 0: no run done)."""

    row: str
    point: dict
    done: int
    planned: int


@dataclass(frozen=True)
class ExperimentStatus:
    """What `navbench ls` shows of one experiment folder: its rows, how many sweep points, the runs
    of its latest batch done, failed (error.txt, no metrics.json) and missing, its --set overrides
    and its disk use."""

    experiment: str
    rows: list[str]
    points: int
    runs: int
    done: int
    failed: int
    missing: int
    overrides: list[str]
    disk_bytes: int


@dataclass(frozen=True)
class EnsembleConsistency:
    """A table line's consistency across its runs (ensembles.ensemble_consistency): the ensemble
    statistics by name ("nees_7", "nees_17", "nis_<sensor>") and each state's mean normalised
    squared error by state, with its interval."""

    ensembles: dict[str, Ensemble]
    normalised: dict[str, Normalised]
