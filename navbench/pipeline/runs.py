"""Run identity and run folders: one run = one (table row, sweep point, Monte Carlo run index).

runs/<experiment>/<run-id>/ holds config.yaml (the resolved run), series.npz, the logs and
metrics.json, each written atomically; metrics.json is written last and marks the run complete.
plan() turns a batch's Jobs (navbench.pipeline.batch_file) into Tasks, one per run and folder
(runs/<experiment>+<variant>/ with --set or --grid); this module also says whether a run is
complete (verified against metrics.json's sizes and checksums), writes the batch manifests
(runs/<experiment>/experiment.json) and finds the runs that belong to no config of the latest
batch (stale_runs). The complete runs kept, set aside or copied instead of run again:
navbench.pipeline.reuse. Executing runs: navbench.pipeline.execute (one run),
navbench.pipeline.executors (a batch).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from navbench import store
from navbench.config import ConfigError, Experiment, dump
from navbench.pipeline.batch_file import Job, sweep_key


def run_config(exp: Experiment) -> str:
    """The resolved config of one run (config.yaml)."""
    return dump(exp)


def config_key(exp: Experiment) -> str:
    """A hash of what determines a run's numbers: its config less the experiment and row names."""
    data = exp.model_dump(mode="json", exclude={"name", "row"})
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def point_slug(point: dict | None) -> str:
    """A stable folder-name form of a sweep point: its full key paths and values,
    'initial-errors-phi-z-deg-30-0' (so beidou.interval_s and dvl.interval_s stay apart), plus a
    hash of its keys and values (so two points never share a name); '' for no point."""
    if not point:
        return ""
    readable = store.slug("-".join(f"{k}-{v}" for k, v in point.items()))[:96].strip("-")
    digest = hashlib.sha256(json.dumps(point, sort_keys=True, default=str).encode()).hexdigest()[:6]
    return f"{readable}-{digest}"


def parse_overrides(overrides) -> dict[str, str]:
    """--set KEY=VALUE strings as key -> value (the last of a key wins), without the batch's
    monte_carlo (run k is the same whatever the number of runs)."""
    out = {}
    for o in overrides or ():
        key, _, value = str(o).partition("=")
        out[key.strip()] = value.strip()
    out.pop("monte_carlo", None)
    return out


VARIANT_CHARS = 32  # the readable part of a variant name, at most


def variant(overrides) -> str:
    """A short readable name of a set of --set overrides plus a hash of them (the whole set),
    'filter-kind-ekf-e0c071': the overrides' key paths and values, sorted by key, a swept key
    as its path alone ('grid-dvl-interval-s': its points name the values), as many whole ones
    as fit in VARIANT_CHARS (a longer first one cut at a '-'); '' without overrides (that change
    runs). The full overrides are experiment.json's."""
    parsed = parse_overrides(overrides)
    if not parsed:
        return ""
    words = [store.slug("-".join(sweep_key(k) or (k, v))) for k, v in sorted(parsed.items())]
    cut = words[0][: VARIANT_CHARS + 1]
    readable = words[0] if len(words[0]) <= VARIANT_CHARS else cut.rsplit("-", 1)[0] if "-" in cut else cut[:-1]
    for word in words[1:]:
        if len(readable) + 1 + len(word) > VARIANT_CHARS:
            break
        readable += "-" + word
    digest = hashlib.sha256(json.dumps(parsed, sort_keys=True).encode()).hexdigest()[:6]
    return f"{readable}-{digest}"


def experiment_folder(out_root: Path, name: str, overrides=()) -> Path:
    """runs/<experiment>, or runs/<experiment>+<variant> for a run with --set overrides: two
    variants of one file never share (and so never replace) a result. A folder of the same
    overrides that an earlier navbench named (a readable part of up to 64 characters, the same
    hash) keeps its name."""
    v = variant(overrides)
    folder = Path(out_root) / (store.slug(name) + (f"+{v}" if v else ""))
    if v and not folder.exists():
        earlier = sorted(p for p in folder.parent.glob(f"{store.slug(name)}+*-{v[-6:]}") if p.is_dir())
        folder = earlier[0] if earlier else folder
    return folder


def _same_overrides(folder: Path, overrides) -> None:
    """A ConfigError where the experiment folder's experiment.json records other --set overrides
    (two sets of overrides whose variant hashes are one)."""
    try:
        recorded = json.loads((folder / "experiment.json").read_text()).get("overrides")
    except (OSError, ValueError, AttributeError):
        return
    if isinstance(recorded, list) and parse_overrides(recorded) != parse_overrides(overrides):
        raise ConfigError(
            f"{folder}: holds the runs of other overrides ({' '.join(map(str, recorded)) or 'none'}; "
            f"its experiment.json): their variant's hash is this one's; use another --out"
        )


def line_id(row: str | None, name: str, point: dict | None = None) -> str:
    """'<row slug>[_<point slug>]' (the row's name, else the experiment's): the run ids of one
    table line less their '_r<run index>'."""
    return "_".join(p for p in (store.slug(row or name), point_slug(point)) if p)


def run_id(exp: Experiment, run_index: int, point: dict | None = None) -> str:
    """'<row slug>[_<point slug>]_r<run index>': the same for the same row, point and index."""
    return "_".join(p for p in (line_id(exp.row, exp.name, point), f"r{run_index:03d}") if p)


@dataclass(frozen=True)
class Task:
    """One run of a batch: experiment (one row at one sweep point), Monte Carlo index, folder."""

    exp: Experiment
    run_index: int
    point: dict
    folder: Path
    paper: dict | None = None  # the batch's paper block (navbench.pipeline.batch_file), for the manifest
    overrides: tuple = ()  # the --set KEY=VALUE strings of the batch (part of the folder name)

    @property
    def label(self) -> str:
        return f"{self.folder.parent.name}/{self.folder.name}"


def structure(exp: Experiment) -> tuple:
    """What navbench.fusion.vmapped's signature depends on, read off the config: the Setup (filter
    kind and backend, the aiding sensors as their interface objects, the rule, the feedback,
    the IMU and SINS intervals, the fusion tick: fusion.tick_s, else the GCD of the SINS
    interval and each sensor's interval and phase, the record interval) and the run's length.
    Runs of one structure share one compiled loop (navbench.fusion.vmapped.groups still splits those
    whose signatures differ, e.g. latency compensation with and without late samples)."""
    from navbench.sensors import registry  # the sensors' modules import JAX: not for the commands that run nothing

    return (
        exp.filter.kind,
        getattr(exp.filter, "backend", ""),
        tuple(map(repr, registry.aiding(exp))),
        exp.fusion.rule or "",
        exp.filter.feedback,
        exp.imu.rate_hz,
        exp.fusion.sins_interval_s,
        exp.fusion.tick_s or 0.0,
        tuple((exp.stream(k).interval_s, exp.stream(k).phase_s) for k in exp.sensors),
        exp.metrics.record_interval_s,
        exp.duration_s,
    )


def plan(jobs: list[Job], out_root: Path, overrides=()) -> list[Task]:
    """Every run of the jobs (navbench.pipeline.batch_file.expand) under out_root, in order:
    runs/<experiment>[+<variant>]/<run-id>/ with run indices 0 .. job.runs - 1; the variant
    names the --set overrides the jobs were loaded with (variant())."""
    tasks, folders, experiments = [], {}, {}
    kept = tuple(f"{k}={v}" for k, v in parse_overrides(overrides).items())
    for exp, point, runs, paper, source in jobs:
        where = f"{source or exp.name}" + (f" (row {exp.row!r})" if exp.row else "")
        if exp.name not in experiments:
            experiments[exp.name] = experiment_folder(out_root, exp.name, overrides)
            _same_overrides(experiments[exp.name], overrides)
        for k in range(runs):
            folder = experiments[exp.name] / run_id(exp, k, point)
            if folder in folders:
                raise ConfigError(
                    f"{folders[folder]} and {where}: two runs would share the folder {folder} "
                    f"(experiment {exp.name!r}: two experiments, or rows of one name?)"
                )
            folders[folder] = where
            tasks.append(Task(exp, k, dict(point), folder, paper, kept))
    return tasks


def stale_runs(rundir: Path) -> list[Path]:
    """The run folders (holding metrics.json) of an experiment folder whose config is not the
    config of their line (row and sweep point) in its latest batch (experiment.json's "configs"):
    the runs of an edited config kept beside the current ones, and those of rows or points no
    longer in the file. [] for an experiment.json of an earlier navbench (no "configs")."""
    try:
        configs = json.loads((Path(rundir) / "experiment.json").read_text()).get("configs")
    except (OSError, ValueError, AttributeError):
        return []
    if not isinstance(configs, dict):
        return []
    out = []
    for folder in store.run_folders(rundir):
        if folder.name.startswith("."):
            continue  # a hidden temporary (store.temp_sibling)
        try:
            m = json.loads((folder / store.MARKER).read_text())
            line = line_id(m.get("row"), m["experiment"], m.get("point"))
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            continue  # a damaged run: navbench verify names it, navbench run redoes it
        if configs.get(line) != m.get("config_key"):
            out.append(folder)
    return out


def folder_complete(folder: Path, exp: Experiment, checksums: bool = False) -> bool:
    """metrics.json present and verified (store.verify_run: sizes, checksums if asked) and
    config.yaml equal to exp's resolved config."""
    try:
        return (
            (Path(folder) / store.MARKER).is_file()
            and store.verify_run(folder, checksums) is None
            and (Path(folder) / "config.yaml").read_text(encoding="utf-8") == run_config(exp)
        )
    except (OSError, UnicodeDecodeError):
        return False


def is_complete(task: Task, checksums: bool = False) -> bool:
    """The task's folder is a complete, verified run of its config (folder_complete)."""
    return folder_complete(task.folder, task.exp, checksums)


def write_manifests(tasks: list[Task]) -> None:
    """runs/<experiment>/experiment.json: the batch's rows, sweep points and run ids, in order
    (navbench table and plot read the runs it lists), the paper block, and the config key of
    each line (line id -> config_key: what stale_runs holds the run folders against)."""
    by_dir: dict = {}
    for t in tasks:
        d = by_dir.setdefault(
            t.folder.parent,
            {
                "experiment": t.exp.name,
                "rows": [],
                "points": [],
                "runs": [],
                "paper": t.paper,
                "overrides": list(t.overrides),
                "configs": {},
            },
        )
        if t.exp.row not in d["rows"]:
            d["rows"].append(t.exp.row)
        if t.point not in d["points"]:
            d["points"].append(t.point)
        d["runs"].append(t.folder.name)
        d["configs"][line_id(t.exp.row, t.exp.name, t.point)] = config_key(t.exp)
    for folder, d in by_dir.items():
        store.write_json(folder / "experiment.json", d)
