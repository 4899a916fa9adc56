"""Run folders read back and aggregated into table lines (the paper's Tables 2 and 3).

An experiment folder (runs/<experiment>) holds one folder per run and experiment.json, the
manifest of the latest batch; its "paper" block (absent or null for most experiments) carries
the paper's table and figure names, a note and the printed maximal errors by row name.
"""

from __future__ import annotations

import json
import os
import zipfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from navbench import store
from navbench.pipeline import results_table, sweep_points
from navbench.report.records import (
    AggregatedLine,
    ConsistencyMean,
    ExperimentStatus,
    IncompleteLine,
    MetricStatistics,
    PaperErrors,
)

METRIC_KEYS = (
    "max_north_error_m",
    "max_east_error_m",
    "max_position_error_m",
    "rmse_position_m",
    "final_position_error_m",
)
PAPER_KEYS = ("north", "east", "position")


def read_manifest(rundir) -> dict | None:
    """runs/<experiment>/experiment.json, or None where there is none."""
    path = Path(rundir) / "experiment.json"
    return json.loads(path.read_text()) if path.is_file() else None


def paper_block(manifest: dict | None) -> dict | None:
    """The manifest's "paper" block (table, figure, note, rows), or None."""
    return (manifest or {}).get("paper") or None


def from_table(rundir, manifest: dict) -> list[dict] | None:
    """The complete runs as load_results gives them, from results.parquet; None unless the table
    is consistent with experiment.json and the folders (results_table.read_table)."""
    rows = results_table.read_table(rundir, manifest)
    if rows is None:
        return None
    out, lookup = [], results_table.point_lookup(manifest.get("points") or [{}])
    for row in rows:
        if row.get("status") != "done":
            continue
        try:
            r = results_table.as_result(row, lookup)
        except (KeyError, TypeError):  # a table without the columns of a run: not ours to trust
            return None
        if r is None:
            return None
        r["_folder"] = os.path.join(rundir, row["run_id"])
        out.append(r)
    return out


def load_results(rundir, manifest: dict | None = None) -> list[dict]:
    """metrics.json of the complete runs of an experiment folder, each with '_folder'. With
    experiment.json (written by each batch) only that batch's runs, in its order, read from
    results.parquet where it is consistent (from_table), else from the run folders."""
    rundir = Path(rundir)
    manifest = manifest if manifest is not None else read_manifest(rundir)
    tabled = from_table(rundir, manifest) if manifest is not None else None
    if tabled is not None:
        return tabled
    if manifest is not None:
        folders = [rundir / r for r in manifest["runs"]]
    else:
        folders = store.run_folders(rundir)
    out = []
    for folder in folders:
        store.check_run(folder)  # a damaged run (sizes against metrics.json) raises DamagedRun, naming it
        try:
            m = json.loads((folder / store.MARKER).read_text())
        except (OSError, ValueError):
            continue
        m["_folder"] = str(folder)
        out.append(m)
    return out


@contextmanager
def open_series(folder):
    """A run's series.npz opened (numpy's NpzFile); one that is missing or cannot be read, or
    lacks a key read from it, is a one-line ValueError naming it."""
    path = Path(folder) / "series.npz"
    try:
        with np.load(path, allow_pickle=False) as data:
            yield data
    except FileNotFoundError:
        raise ValueError(f"{path}: missing; `navbench run` redoes the run") from None
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(
            f"{path}: unreadable ({' '.join(str(exc).split()).split('. ')[0] or type(exc).__name__}); "
            "`navbench verify` checks it, `navbench run` redoes damaged runs"
        ) from None


def read_series(folder, keys) -> dict:
    """The named arrays of a run's series.npz (docs/series.md); problems as open_series."""
    with open_series(folder) as data:
        return {k: data[k] for k in keys}


def group_runs(results: list[dict]) -> dict:
    """(row, point label) -> its runs, in order of first appearance."""
    groups: dict = {}
    for r in results:
        groups.setdefault((r["row"] or r["experiment"], sweep_points.label(r.get("point") or {})), []).append(r)
    return groups


def sample_std(v: np.ndarray) -> float | None:
    """The sample standard deviation (ddof=1) of a 1-D array; None below two values."""
    return float(np.std(v, ddof=1)) if len(v) > 1 else None


def _stats(values) -> MetricStatistics:
    v = np.asarray(values, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverged run's 1e300 or inf: inf or NaN, no warning
        return MetricStatistics(
            float(np.mean(v)), sample_std(v), float(np.mean(np.abs(v))), float(v[np.argmax(np.abs(v))])
        )


def _metric_values(rs: list[dict], key: str) -> list[float]:
    values = [r["metrics"].get(key) for r in rs]
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        known = sorted(
            k for k, v in rs[0]["metrics"].items() if isinstance(v, (int, float)) and not isinstance(v, bool)
        )
        raise ValueError(f"--columns: {key!r} is not a metric of every run (the metrics: {', '.join(known)})")
    return values


def _config(rs: list[dict]) -> dict:
    path = Path(rs[0]["_folder"]) / "config.yaml" if rs[0].get("_folder") else None
    if path is None or not path.is_file():
        return {}
    return yaml.load(path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _paper_values(paper: dict | None, row: str) -> PaperErrors | None:
    values = ((paper or {}).get("rows") or {}).get(row)
    return PaperErrors(*(float(values[k]) for k in PAPER_KEYS)) if values else None


PAPER_DURATION_S, PAPER_EVAL_START_S = 10800.0, 900.0  # the paper's runs: 3 h, scored after the 15 min alignment


def paper_mismatch(config: dict) -> str:
    """Why a run's numbers cannot stand beside the paper's ('' when its duration and scoring
    window are the paper's; a key the config does not carry is not held against it)."""
    why = []
    duration, start = config.get("duration_s"), config.get("metrics", {}).get("eval_start_s")
    if duration is not None and float(duration) != PAPER_DURATION_S:
        why.append(f"duration_s = {float(duration):g} s, not {PAPER_DURATION_S:g} s")
    if start is not None and float(start) != PAPER_EVAL_START_S:
        why.append(f"metrics.eval_start_s = {float(start):g} s, not {PAPER_EVAL_START_S:g} s")
    return " and ".join(why)


NEES_KEYS = ("mean_nees_7", "mean_nees_17")  # flagged in the table notes when outside their band


def consistency_keys(results: list[dict]) -> list[str]:
    """mean_nees_7, mean_nees_17 and each sensor's mean_nis_<sensor> that some run has, in that order."""
    seen = dict.fromkeys(k for r in results for k in r["metrics"])
    nis = [k for k in seen if k.startswith("mean_nis_") and not k.endswith("_band")]
    return [k for k in NEES_KEYS if k in seen] + nis


def _consistency(rs: list[dict], keys: list[str]) -> dict[str, ConsistencyMean]:
    """Per key: its ConsistencyMean over the runs that have it and its band."""
    out = {}
    for key in keys:
        have = [
            (r["metrics"][key], r["metrics"][f"{key}_band"])
            for r in rs
            if r["metrics"].get(key) is not None and r["metrics"].get(f"{key}_band")
        ]
        if have:
            bands = np.array([b for _, b in have], dtype=float)
            with np.errstate(over="ignore", invalid="ignore"):  # a diverged run's NEES of 1e300: inf, no warning
                mean = float(np.mean([v for v, _ in have]))
            band_lo, band_hi = (float(x) for x in bands.mean(axis=0))
            outside = sum(not lo <= v <= hi for v, (lo, hi) in have)
            out[key] = ConsistencyMean(mean, band_lo, band_hi, outside, len(have))
    return out


def planned_lines(manifest: dict) -> list[tuple[str, dict, int]]:
    """The table lines of the manifest's batch, in its order: (row, point, planned), planned the
    number of its run ids (navbench.pipeline.runs.line_id); lines without one are left out."""
    from navbench.pipeline.runs import line_id

    ids, out = manifest.get("runs") or [], []
    for row in manifest.get("rows") or [None]:
        for point in manifest.get("points") or [{}]:
            prefix = line_id(row, manifest["experiment"], point) + "_r"
            planned = sum(r.startswith(prefix) and r[len(prefix) :].isdigit() for r in ids)
            if planned:
                out.append((row or manifest["experiment"], point, planned))
    return out


def incomplete_lines(manifest: dict | None, groups: list[AggregatedLine]) -> list[IncompleteLine]:
    """The manifest's lines with fewer complete runs than planned (done 0: a line the groups
    lack); [] without a manifest."""
    done = {(g.row, sweep_points.label(g.point)): g.runs for g in groups}
    lines = planned_lines(manifest) if manifest else []
    return [
        IncompleteLine(row, point, d, planned)
        for row, point, planned in lines
        if (d := done.get((row, sweep_points.label(point)), 0)) < planned
    ]


def aggregate(results: list[dict], paper: dict | None = None, extra_keys=(), overrides=()) -> list[AggregatedLine]:
    """One line per (row, sweep point) in order of first appearance (records.AggregatedLine):
    the statistics of each of METRIC_KEYS and of extra_keys (other metrics.json metrics;
    ValueError naming a key that is not a number in the runs), the NEES and NIS means
    (_consistency), the paper block's errors of the row where they may stand beside the line's
    (paper_mismatch), and overrides, the batch's --set."""
    out, keys = [], consistency_keys(results)
    for (row, _), rs in group_runs(results).items():
        point, config = rs[0].get("point") or {}, _config(rs)
        printed = None if point else _paper_values(paper, row)
        left_out = paper_mismatch(config) if printed else ""
        out.append(
            AggregatedLine(
                experiment=rs[0]["experiment"],
                row=row,
                point=point,
                runs=len(rs),
                diverged=sum(bool(r.get("diverged")) for r in rs),
                config=config,
                metrics={key: _stats([r["metrics"][key] for r in rs]) for key in METRIC_KEYS},
                consistency=_consistency(rs, keys),
                extra={key: _stats(_metric_values(rs, key)) for key in extra_keys},
                paper=None if left_out else printed,
                paper_left_out=left_out,
                overrides=tuple(overrides),
            )
        )
    return out


@dataclass(frozen=True)
class ExperimentRuns:
    """An experiment folder read back: its name, complete runs (metrics.json), lines and paper block."""

    name: str
    results: list[dict]
    groups: list[AggregatedLine]
    paper: dict | None
    overrides: tuple[str, ...] = ()  # the --set KEY=VALUE of the batch (navbench.pipeline.runs.variant)
    incomplete: tuple[IncompleteLine, ...] = ()  # the batch's lines with runs not done (incomplete_lines)


def find_experiments(root) -> list[Path]:
    """The experiment folders (holding experiment.json) under root, root itself included, sorted."""
    root = Path(root)
    return sorted({p.parent for p in root.rglob("experiment.json")})


def _not_an_experiment(rundir: Path, manifest: dict | None) -> str:
    if not rundir.exists():
        return f"{rundir}: no such folder"
    inside = [str(p.relative_to(rundir)) for p in find_experiments(rundir) if p != rundir]
    if inside:
        return (
            f"{rundir}: a folder of experiments, not one: {', '.join(inside)} "
            f"(navbench table {rundir / inside[0]}; navbench ls {rundir})"
        )
    planned = len((manifest or {}).get("runs") or [])
    return f"{rundir}: no complete runs ({f'0 of {planned} done' if planned else 'no */metrics.json'})"


def load_experiment(rundir, extra_keys=()) -> ExperimentRuns:
    """Read and aggregate runs/<experiment>, with the lines of its batch that have runs not
    done; FileNotFoundError (a one-line message saying that the folder does not exist, listing
    the experiments inside a parent folder, or how many runs are done) when no run is complete."""
    rundir = Path(rundir)
    manifest = read_manifest(rundir)
    results = load_results(rundir, manifest) if rundir.is_dir() else []
    if not results:
        raise FileNotFoundError(_not_an_experiment(rundir, manifest))
    paper = paper_block(manifest)
    overrides = tuple((manifest or {}).get("overrides") or ())
    groups = aggregate(results, paper, extra_keys, overrides)
    return ExperimentRuns(
        groups[0].experiment, results, groups, paper, overrides, tuple(incomplete_lines(manifest, groups))
    )


def folder_bytes(folder) -> int:
    """Disk use of a folder: the sizes of the files under it, a file hard-linked twice (a reused
    run's, navbench.pipeline.reuse.copy_run) counted once."""
    stats = {(st.st_dev, st.st_ino): st.st_size for st in (f.stat() for f in Path(folder).rglob("*") if f.is_file())}
    return sum(stats.values())


def experiment_status(rundir) -> ExperimentStatus:
    """What `navbench ls` shows of one experiment folder (records.ExperimentStatus)."""
    rundir = Path(rundir)
    manifest = read_manifest(rundir) or {}
    runs = manifest.get("runs", [])
    done = sum((rundir / r / store.MARKER).is_file() for r in runs)
    failed = sum((rundir / r / store.ERROR).is_file() and not (rundir / r / store.MARKER).is_file() for r in runs)
    return ExperimentStatus(
        experiment=manifest.get("experiment", rundir.name),
        rows=[r or "" for r in manifest.get("rows", [])],
        points=len(manifest.get("points", [])),
        runs=len(runs),
        done=done,
        failed=failed,
        missing=len(runs) - done - failed,
        overrides=manifest.get("overrides") or [],
        disk_bytes=folder_bytes(rundir),
    )
