"""Run identity and run folders: one run = one (table row, sweep point, Monte Carlo run index).

runs/<experiment>/<run-id>/ holds config.yaml (the resolved run), series.npz, the logs and
metrics.json, each written atomically; metrics.json is written last and marks the run complete.
plan() turns a batch's Jobs (navbench.batch) into Tasks, one per run and folder; this module
also says whether a run is complete, clears a folder before a run writes it, finds complete
runs to reuse, copies one, and writes the batch manifests (runs/<experiment>/experiment.json).
Executing runs: navbench.execute (one run), navbench.executors (a batch).
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

from navbench import store
from navbench.batch import Job
from navbench.config import ConfigError, Experiment, dump


def run_config(exp: Experiment) -> str:
    """The resolved config of one run (config.yaml)."""
    return dump(exp)


def config_key(exp: Experiment) -> str:
    """A hash of what determines a run's numbers: its config less the experiment and row names."""
    data = exp.model_dump(mode="json", exclude={"name", "row"})
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def point_slug(point: dict | None) -> str:
    """A stable folder-name form of a sweep point: 'phi-z-deg-30' + a hash of its keys and values
    (so two points never share a name); '' for no point."""
    if not point:
        return ""
    readable = store.slug("-".join(f"{k.split('.')[-1]}-{v}" for k, v in point.items()))[:48].strip("-")
    digest = hashlib.sha256(json.dumps(point, sort_keys=True, default=str).encode()).hexdigest()[:6]
    return f"{readable}-{digest}"


def run_id(exp: Experiment, run_index: int, point: dict | None = None) -> str:
    """'<row slug>[_<point slug>]_r<run index>': the same for the same row, point and index."""
    parts = [store.slug(exp.row or exp.name), point_slug(point), f"r{run_index:03d}"]
    return "_".join(p for p in parts if p)


@dataclass(frozen=True)
class Task:
    """One run of a batch: experiment (one row at one sweep point), Monte Carlo index, folder."""

    exp: Experiment
    run_index: int
    point: dict
    folder: Path
    paper: dict | None = None  # the batch's paper block (navbench.batch), for the manifest

    @property
    def label(self) -> str:
        return f"{self.folder.parent.name}/{self.folder.name}"


def structure(exp: Experiment) -> tuple:
    """What the jitted loop is compiled for: runs with the same structure share one compile."""
    return (exp.filter.kind, getattr(exp.filter, "backend", ""), tuple(exp.sensors), exp.fusion.rule or "",
            exp.filter.feedback, exp.beidou.light_time,
            len(exp.beidou.satellites), exp.imu.rate_hz, exp.fusion.sins_interval_s, exp.fusion.tick_s or 0.0,
            exp.beidou.interval_s, exp.beidou.phase_s, exp.dvl.interval_s, exp.dvl.phase_s, exp.duration_s,
            exp.metrics.record_interval_s)


def plan(jobs: list[Job], out_root: Path) -> list[Task]:
    """Every run of the jobs (navbench.batch.expand) under out_root, in order:
    runs/<experiment>/<run-id>/ with run indices 0 .. job.runs - 1."""
    tasks, folders = [], set()
    for exp, point, runs, paper in jobs:
        for k in range(runs):
            folder = Path(out_root) / store.slug(exp.name) / run_id(exp, k, point)
            if folder in folders:
                raise ConfigError(f"{exp.name}: two runs would share the folder {folder} (two experiments or rows of one name?)")
            folders.add(folder)
            tasks.append(Task(exp, k, dict(point), folder, paper))
    return tasks


def is_complete(task: Task) -> bool:
    """metrics.json present and config.yaml equal to the run's resolved config."""
    try:
        return (task.folder / "metrics.json").is_file() and (task.folder / "config.yaml").read_text() == run_config(task.exp)
    except OSError:
        return False


def remove_partial(folder: Path) -> None:
    """Temporary files left by a write that never finished (a killed process)."""
    for tmp in Path(folder).glob(".*.tmp"):
        tmp.unlink(missing_ok=True)


def prepare(folder: Path) -> None:
    """Before a run writes its folder: no completion marker, no old error, no partial files."""
    for name in ("metrics.json", "error.txt"):
        (Path(folder) / name).unlink(missing_ok=True)
    remove_partial(folder)


def completed_index(roots) -> dict[tuple[str, int], Path]:
    """(config_key, run_index) -> folder of every complete run under the given runs roots."""
    index = {}
    for root in roots:
        for path in sorted(Path(root).glob("*/*/metrics.json")):
            try:
                m = json.loads(path.read_text())
            except (OSError, ValueError):
                continue
            if "config_key" in m and not m.get("reused_from"):
                index.setdefault((m["config_key"], m["run_index"]), path.parent)
    return index


def copy_run(src: Path, task: Task) -> None:
    """Complete task's folder from an identical run in src (same config but for the names)."""
    prepare(task.folder)
    for f in sorted(Path(src).iterdir()):
        if f.is_file() and not f.name.startswith(".") and f.name not in ("metrics.json", "config.yaml", "error.txt"):
            store.atomic_write_bytes(task.folder / f.name, f.read_bytes())
    store.atomic_write_bytes(task.folder / "config.yaml", run_config(task.exp).encode())
    m = json.loads((Path(src) / "metrics.json").read_text())
    m.update(experiment=task.exp.name, row=task.exp.row, run_id=task.folder.name, point=task.point,
             reused_from=os.path.relpath(src, task.folder.parent.parent))
    store.write_json(task.folder / "metrics.json", m)


def write_manifests(tasks: list[Task]) -> None:
    """runs/<experiment>/experiment.json: the batch's rows, sweep points and run ids, in order
    (navbench table and plot read the runs it lists), and the paper block."""
    by_dir: dict = {}
    for t in tasks:
        d = by_dir.setdefault(t.folder.parent, {"experiment": t.exp.name, "rows": [], "points": [], "runs": [],
                                                "paper": t.paper})
        if t.exp.row not in d["rows"]:
            d["rows"].append(t.exp.row)
        if t.point not in d["points"]:
            d["points"].append(t.point)
        d["runs"].append(t.folder.name)
    for folder, d in by_dir.items():
        store.write_json(folder / "experiment.json", d)
