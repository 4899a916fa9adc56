"""Run folders read back and aggregated into table lines (the paper's Tables 2 and 3).

An experiment folder (runs/<experiment>) holds one folder per run and experiment.json, the
manifest of the latest batch; its "paper" block (absent or null for most experiments) carries
the paper's table and figure names, a note and the printed maximal errors by row name.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

METRIC_KEYS = ("max_north_error_m", "max_east_error_m", "max_position_error_m", "rmse_position_m",
               "final_position_error_m")
PAPER_KEYS = ("north", "east", "position")


def read_manifest(rundir) -> dict | None:
    """runs/<experiment>/experiment.json, or None where there is none."""
    path = Path(rundir) / "experiment.json"
    return json.loads(path.read_text()) if path.is_file() else None


def paper_block(manifest: dict | None) -> dict | None:
    """The manifest's "paper" block (table, figure, note, rows), or None."""
    return (manifest or {}).get("paper") or None


def load_results(rundir, manifest: dict | None = None) -> list[dict]:
    """metrics.json of the complete runs of an experiment folder, each with '_folder'. With
    experiment.json (written by each batch) only that batch's runs, in its order."""
    rundir = Path(rundir)
    manifest = manifest if manifest is not None else read_manifest(rundir)
    if manifest is not None:
        folders = [rundir / r for r in manifest["runs"]]
    else:
        folders = sorted(p.parent for p in rundir.glob("*/metrics.json"))
    out = []
    for folder in folders:
        try:
            m = json.loads((folder / "metrics.json").read_text())
        except (OSError, ValueError):
            continue
        m["_folder"] = str(folder)
        out.append(m)
    return out


def read_series(folder, keys) -> dict:
    """The named arrays of a run's series.npz (docs/series.md)."""
    with np.load(Path(folder) / "series.npz") as data:
        return {k: data[k] for k in keys}


def label(point: dict) -> str:
    """A sweep point as 'key=value, ...' (empty for no point)."""
    return ", ".join(f"{k}={v}" for k, v in point.items())


def group_runs(results: list[dict]) -> dict:
    """(row, point label) -> its runs, in order of first appearance."""
    groups: dict = {}
    for r in results:
        groups.setdefault((r["row"] or r["experiment"], label(r.get("point") or {})), []).append(r)
    return groups


def _stats(values) -> dict:
    v = np.asarray(values, dtype=float)
    return {"mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
            "mean_abs": float(np.mean(np.abs(v))), "worst": float(v[np.argmax(np.abs(v))])}


def _config(rs: list[dict]) -> dict:
    path = Path(rs[0]["_folder"]) / "config.yaml" if rs[0].get("_folder") else None
    if path is None or not path.is_file():
        return {}
    return yaml.load(path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def _paper_values(paper: dict | None, row: str) -> dict | None:
    values = ((paper or {}).get("rows") or {}).get(row)
    return {k: float(values[k]) for k in PAPER_KEYS} if values else None


def aggregate(results: list[dict], paper: dict | None = None) -> list[dict]:
    """One group per (row, sweep point) in order of first appearance: the number of runs, how
    many diverged, and per metric mean, sample std, mean magnitude and worst run (sign kept);
    "paper": the paper block's north/east/position of the row, for a line without a sweep point."""
    out = []
    for (row, _), rs in group_runs(results).items():
        point = rs[0].get("point") or {}
        g = {"experiment": rs[0]["experiment"], "row": row, "point": point, "runs": len(rs),
             "diverged": sum(bool(r.get("diverged")) for r in rs), "config": _config(rs),
             "run_indices": sorted(r["run_index"] for r in rs)}
        for key in METRIC_KEYS:
            g[key] = _stats([r["metrics"][key] for r in rs])
        g["paper"] = None if point else _paper_values(paper, row)
        out.append(g)
    return out


@dataclass
class Experiment:
    """An experiment folder read back: its name, complete runs, groups and paper block."""

    name: str
    results: list[dict]
    groups: list[dict]
    paper: dict | None


def load_experiment(rundir) -> Experiment:
    """Read and aggregate runs/<experiment>; FileNotFoundError when no run is complete."""
    manifest = read_manifest(rundir)
    results = load_results(rundir, manifest)
    if not results:
        raise FileNotFoundError(f"{rundir}: no complete runs (no */metrics.json)")
    paper = paper_block(manifest)
    groups = aggregate(results, paper)
    return Experiment(groups[0]["experiment"], results, groups, paper)
