"""A batch: the runs an experiment file describes, apart from the config of each run.

Batch keys (BATCH_KEYS, their sections in navbench.pipeline.batch_keys) sit at the top level of
an experiment file beside the run's keys: `rows` (named table rows, each a mapping of run keys
merged over the rest of the file), `sweep` (points over any run key path: `grid` crossed with
`zip`), `monte_carlo` (runs per row and point, run indices 0 .. N - 1) and `paper` (the paper's
printed results, shown beside ours). A row may carry `paper_max_error_m: {north, east,
position}`, its line of the paper's table. Expanding a batch gives Jobs: one resolved run config
(navbench.config.Experiment) per row and sweep point, with its number of Monte Carlo runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple, Optional

from pydantic import ValidationError

from navbench.config import ConfigError, Experiment, files
from navbench.pipeline import sweep_points
from navbench.pipeline.batch_keys import BATCH_KEYS, MAX_RUNS, ROW_KEYS, Batch, PaperErrors
from navbench.recordings import recording


class Job(NamedTuple):
    """One row at one sweep point: its run config, the point, its Monte Carlo runs, the
    paper block of the batch's manifest (None without one) and the file it comes from."""

    exp: Experiment
    point: dict
    runs: int
    paper: Optional[dict]
    source: str = ""


def grid_override(assignment: str) -> tuple[str, list, str]:
    """One --grid KEY=V1,V2,... (Hydra's multirun form) as the sweep.grid override it is:
    (sweep.grid.KEY, its values each parsed as YAML like a --set value, and the --set that does
    the same, `sweep.grid.KEY=[V1,V2,...]`, which the run's variant and experiment.json record)."""
    path, raw = files.split_assignment(assignment, "--grid", "V1,V2,...")
    items = [item.strip() for item in raw.split(",")]
    if not all(items):
        raise ConfigError(
            f"--grid {assignment}: {'no values' if items == [''] else 'an empty value'} (expected KEY=V1,V2,...)"
        )
    return (
        f"sweep.grid.{path}",
        [files.parse_yaml(item, f"--grid {path}") for item in items],
        f"sweep.grid.{path}=[{','.join(items)}]",
    )


def command_line(overrides=(), grid=()) -> list[str]:
    """The --set overrides that a command's --set and --grid options amount to, in that order."""
    return [*overrides, *(grid_override(g)[2] for g in grid)]


def sweep_key(path: str) -> tuple[str, str] | None:
    """(grid or zip, swept key path) of a batch key path sweep.grid.<key path> or sweep.zip.<...>."""
    parts = path.split(".", 2)
    return (parts[1], parts[2]) if len(parts) == 3 and parts[0] == "sweep" and parts[1] in ("grid", "zip") else None


def _set_batch_key(data: dict, path: str, value: Any, where: str) -> dict:
    """set_key for a batch key path, where a swept key is one key of its sweep part, a key path
    itself: sweep.grid.beidou.interval_s sets grid's `beidou.interval_s`, not grid.beidou.interval_s
    (a `sweep: null` is no sweep)."""
    swept = sweep_key(path)
    if swept is None:
        return files.set_key(data, path, value, where)
    part, key = swept
    sweep = {} if data.get("sweep") is None else data["sweep"]
    keys = sweep.get(part) if isinstance(sweep, dict) else None
    if not isinstance(sweep, dict) or not isinstance(keys, (dict, type(None))):
        raise ConfigError(f"{where}: sweep{'' if not isinstance(sweep, dict) else '.' + part}: is not a section")
    return {**data, "sweep": {**sweep, part: {**(keys or {}), key: value}}}


def _batch(data: dict, source: str, named: dict[str, str]) -> Batch:
    try:
        return Batch.model_validate({k: data[k] for k in BATCH_KEYS if k in data})
    except ValidationError as exc:
        path, msg = files.validation_message(exc)
        raise ConfigError(f"{source}: {files.named_key(path, named)}: {msg}") from None


def _rows(batch: Batch, source: str) -> list[tuple[str, dict, Optional[PaperErrors]]]:
    """(name, run keys, paper line) of every row; one unnamed row without rows."""
    if not batch.rows:
        return [("", {}, None)]
    out, names = [], set()
    for i, row in enumerate(batch.rows):
        if not isinstance(row, dict) or not isinstance(row.get("name"), str):
            raise ConfigError(f"{source}: rows.{i}: each row needs a name (a mapping with name: ...)")
        if row["name"] in names:
            raise ConfigError(f"{source}: rows.{i}.name: duplicate row name {row['name']!r}")
        names.add(row["name"])
        inner = [k for k in row if k in BATCH_KEYS]
        if inner:
            raise ConfigError(f"{source}: rows.{i}.{inner[0]}: a batch key, allowed only at the top level")
        try:
            paper = PaperErrors.model_validate(row["paper_max_error_m"]) if "paper_max_error_m" in row else None
        except ValidationError as exc:
            path, msg = files.validation_message(exc)
            raise ConfigError(f"{source}: rows.{i}.paper_max_error_m.{path}: {msg}") from None
        out.append((row["name"], {k: v for k, v in row.items() if k not in ROW_KEYS}, paper))
    return out


def _sets(keys: Any, path: str) -> bool:
    """Whether a raw mapping (a row's keys) sets the key path, itself, a section above it
    (`filter: {...}`, `trajectory.segments: [...]` for `trajectory.segments.1.end_s`) or a key
    under it."""
    node = keys
    for part in path.split("."):
        if isinstance(node, list):
            if not part.isdigit():
                return True
            part = int(part)
            if part >= len(node):
                return True
        elif not isinstance(node, dict):
            return True
        elif part not in node:
            return False
        node = node[part]
    return True


def _overlap(a: str, b: str) -> bool:
    """Whether two key paths are one, or one is a section above the other."""
    return a == b or a.startswith(b + ".") or b.startswith(a + ".")


def _identity(run: Experiment | dict) -> str | None:
    """What makes a run's numbers (its config but the names), of a config or a raw mapping
    (None for one that is not valid). Two (row, point)s one run only after the --set overrides
    have the same identity after, and none or different ones before."""
    try:
        exp = run if isinstance(run, Experiment) else files.validate(run, "")
    except ConfigError:
        return None
    return exp.model_dump_json(exclude={"name", "row"})


def _same_run(source: str, sets: list[tuple[str, Any, str]], a: tuple, b: tuple) -> ConfigError:
    """The refusal of --set overrides that make two (row, point)s of a file one run: which
    rows or points, the --set and what to do instead."""
    (i, name_a, keys_a, point_a), (j, name_b, keys_b, point_b) = a, b
    if name_a != name_b:
        path, _, assignment = next((s for s in sets if _sets(keys_a, s[0]) or _sets(keys_b, s[0])), sets[0])
        row = i if _sets(keys_a, path) else j
        return ConfigError(
            f"{source}: --set {assignment} would make rows {name_a!r} and {name_b!r} one run "
            f"({path} is set by the rows, and --set wins over a row): set one row's key instead "
            f"(--set rows.{row}.{path}=...)"
        )
    path, _, assignment = next((s for s in sets if any(_overlap(k, s[0]) for k in point_a)), sets[0])
    row = f" of row {name_a!r}" if name_a else ""
    return ConfigError(
        f"{source}: --set {assignment} would make sweep points {sweep_points.label(point_a)} and "
        f"{sweep_points.label(point_b)}{row} one run ({path} is swept, and --set wins over a sweep point): "
        f"change the sweep in the file, or drop it with --set sweep=null"
    )


def _split(data: dict, source: str, overrides, grid=()) -> tuple[dict, list[tuple[str, Any, str]], dict[str, str]]:
    """The raw file with the --set overrides of batch keys and the --grid options (sweep.grid.KEY
    overrides) applied; the other --set overrides as (key path, value, the KEY=VALUE text), for
    each row and point; how the command line names its keys (path -> `--set KEY`, `--grid KEY`).
    A --grid key that a --set or another --grid sets too is refused (a --set wins over every point)."""
    sets = [(*files.parse_override(o), o) for o in overrides]
    named = {}
    for path, value, _ in sets:
        named[path] = f"--set {path}"
        if path.split(".")[0] in BATCH_KEYS:
            data = _set_batch_key(data, path, value, f"{source}: --set {path}")
            named.update({sweep_key(path)[1]: f"--set {path}"} if sweep_key(path) else {})
    for assignment in grid:
        path, values, _ = grid_override(assignment)
        key = sweep_key(path)[1]
        by = next((f"--set {a}" for p, _, a in sets if p == path or _overlap(p, key)), None)
        by = by or (f"another --grid {key}=..." if path in named else None)
        if by:
            raise ConfigError(f"{source}: --grid {key}: also set by {by}: give each key once")
        data = _set_batch_key(data, path, values, f"{source}: --grid {key}")
        named[path] = named[key] = f"--grid {key}"
    return data, [s for s in sets if s[0].split(".")[0] not in BATCH_KEYS], named


def overridden(data: dict, source: str, overrides) -> list[str]:
    """Where a --set wins over what the raw file's rows or sweep set: "--set K=V (over rows
    'A', 'B' and the sweep)", one per such --set."""
    data, sets, _ = _split(data, source, overrides)
    swept = [key for part in ("grid", "zip") for key in ((data.get("sweep") or {}).get(part) or {})]
    out = []
    for path, _, assignment in sets:
        rows = [
            row["name"]
            for row in data.get("rows") or []
            if _sets({k: v for k, v in row.items() if k not in ROW_KEYS}, path)
        ]
        over = ([f"row{'s' * (len(rows) > 1)} {', '.join(map(repr, rows))}"] if rows else []) + (
            ["the sweep"] if any(_overlap(k, path) for k in swept) else []
        )
        if over:
            out.append(f"--set {assignment} (over {' and '.join(over)})")
    return out


def _replayed(run: dict, where: str) -> dict:
    """A run's raw config with what its `recording:` sets (navbench.recordings.recording.run_keys: the IMU rate,
    each stream's sampling), and the recording's stated noise where the run does not set it."""
    path = run.get("recording")
    if not isinstance(path, str):
        return run
    meta = recording.read_meta(Path(path))
    for key, value in recording.run_keys(meta).items():
        run = files.set_key(run, key, value, where)
    for key, value in recording.stated_noise(meta).items():
        run = run if _sets(run, key) else files.set_key(run, key, value, where)
    return run


def _check_size(batch: Batch, n_rows: int, source: str) -> None:
    """Refuse a batch of more than MAX_RUNS runs (rows x sweep points x Monte Carlo runs)."""
    n_points = batch.sweep.size() if batch.sweep else 1
    if n_rows * n_points * batch.monte_carlo > MAX_RUNS:
        key = "sweep" if n_points > 1 else "monte_carlo"
        raise ConfigError(
            f"{source}: {key}: {n_rows} row(s) x {n_points} point(s) x {batch.monte_carlo} "
            f"runs exceed the maximum of {MAX_RUNS:,} runs of one batch"
        )


def _at_point(merged: dict, point: dict, named: dict[str, str], where: str) -> dict:
    """A row's raw config (the file's keys merged with the row's) with a sweep point's values."""
    run = merged
    for path, value in point.items():
        run = files.set_key(run, path, value, f"{where}: {named[path]}" if path in named else where)
    return run


def _validated(run: dict, sets: list, named: dict[str, str], where: str, i: int, name: str) -> Experiment:
    """The run config of a (row, point)'s raw config with the --set overrides and what its
    recording sets; an error names the row (rows.<i> (name)) after `where`."""
    try:
        for path, value, _ in sets:
            run = files.set_key(run, path, value, f"{where}: --set {path}")
        run = _replayed(run, where)
        return files.validate({**run, "row": name} if name else run, where, named)
    except ConfigError as exc:
        if not name:
            raise
        raise ConfigError(str(exc).replace(f"{where}: ", f"{where}: rows.{i} ({name}): ", 1)) from None


def _check_one_run_each(seen: dict, exp: Experiment, before: dict, source: str, sets: list, at: tuple) -> None:
    """Refuse (_same_run) --set overrides that make the (row, point) `at` (row index, name,
    keys, point) one run with one seen before; `seen` maps each identity to the first (row,
    point) with it and its raw config before the overrides."""
    same = seen.setdefault(_identity(exp), (*at, before))
    if same[-1] != before and (_identity(before) is None or _identity(same[-1]) != _identity(before)):
        raise _same_run(source, sets, same[:-1], at)


def expand(data: dict, source: str, overrides: list[str] = (), grid: list[str] = ()) -> list[Job]:
    """Every (row, sweep point) of an experiment file's raw mapping as a Job, rows outermost.
    Precedence: the file, then a row's keys, then a sweep point's values, then the --set
    overrides (on batch keys they change the batch itself; a --grid KEY=V1,V2 is the --set
    sweep.grid.KEY=[V1,V2]). --set overrides that make two (row, point)s one run are refused:
    the rows' names and points would label one config."""
    data, sets, named = _split(data, source, overrides, grid)
    batch = _batch(data, source, named)
    base = {k: v for k, v in data.items() if k not in BATCH_KEYS}
    rows = _rows(batch, source)
    if batch.rows and "row" in named:
        raise ConfigError(f"{source}: --set row: the rows are named by rows.<i>.name (--set rows.<i>.name=...)")
    _check_size(batch, len(rows), source)
    points = batch.sweep.points() if batch.sweep else [{}]
    paper = None
    if batch.paper is not None:
        paper = {**batch.paper.model_dump(), "rows": {n: p.model_dump() for n, _, p in rows if p is not None}}
    jobs, seen = [], {}
    for i, (name, keys, _) in enumerate(rows):
        merged = files.deep_merge(base, keys)
        for point in points:
            where = f"{source}: sweep point {sweep_points.label(point)}" if point else source
            before = _at_point(merged, point, named, where)
            exp = _validated(before, sets, named, where, i, name)
            if sets:
                _check_one_run_each(seen, exp, before, source, sets, (i, name, keys, point))
            jobs.append(Job(exp, point, batch.monte_carlo, paper, source))
    return jobs


def unused(jobs: list[Job]) -> dict[str, str]:
    """The keys set in a file that no run of it uses (Experiment.unused), with why (the first
    run's reason)."""
    each = [job.exp.unused() for job in jobs]
    return {key: why for key, why in each[0].items() if all(key in u for u in each)}


def load(path: str | Path, overrides: list[str] = (), grid: list[str] = ()) -> list[Job]:
    """Read an experiment file (extends) and expand it into Jobs with the --set and --grid options."""
    return expand(files.load_raw(path), str(path), overrides, grid)


def rows(path: str | Path, overrides: list[str] = ()) -> list[Experiment]:
    """The run config of each row of an experiment file without a sweep (one without rows)."""
    return [job.exp for job in load(path, overrides)]
