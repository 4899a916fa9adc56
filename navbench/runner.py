"""Running experiments: one run = one table row of one Monte Carlo seed, written to its folder.

runs/<experiment>/<run-id>/ holds config.yaml (the resolved row), metrics.json and series.npz,
each written atomically; metrics.json is written last and marks the run complete.
"""

from __future__ import annotations

import time
from pathlib import Path

from navbench import config, series, simulation, store
from navbench.config import Experiment
from navbench.integration import run_experiment
from navbench.trajectory import Motion


def run_id(exp: Experiment, run_index: int) -> str:
    return f"{store.slug(exp.row or exp.name)}_r{run_index:03d}"


def execute(exp: Experiment, run_index: int, out_dir: Path) -> dict:
    """Simulate and fuse one run and write its folder; returns what metrics.json holds."""
    t0 = time.perf_counter()
    motion = Motion(exp.trajectory)
    s = simulation.streams(exp, motion, run_index)
    result = run_experiment(exp, run_index, motion, s)
    ser = series.series(exp, result, s)
    out = {"experiment": exp.name, "row": exp.row, "run_index": run_index, "seed": exp.seed}
    out.update(series.run_metrics(exp, result, ser))
    out["wall_s"] = time.perf_counter() - t0
    out_dir = Path(out_dir)
    store.atomic_write_bytes(out_dir / "config.yaml", config.dump(exp).encode())
    store.write_npz(out_dir / "series.npz", ser)
    store.write_json(out_dir / "metrics.json", out)
    return out
