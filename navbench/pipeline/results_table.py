"""The results table of an experiment: runs/<experiment>/results.parquet and results.csv, one row
per run of its manifest (experiment.json, in its order) with the run id, experiment, variant (the
folder's --set suffix), row, every swept key as its own column (full key path), the Monte Carlo
index, seed, status (done, failed, damaged, missing), the error of a run that is not done, every
metric of metrics.json (a band [lo, hi] as <key>_lo and <key>_hi), the case counts
(cases.<case>), the health keys, wall time, every key of the resolved run config
(config.<key path>) and the run's provenance (provenance.<key>). The store's bookkeeping (the
size, mtime and inode of metrics.json and every listed file's size: the stamps read_table checks)
is no column: it is the parquet file's key-value metadata (STAMPS_KEY), which pandas ignores.

The driver updates both files as runs complete (Writer: at most every interval_s and once at
the end, each written whole under a hidden temporary name then renamed into place,
store.atomic_write_bytes), always rebuilt from the run folders of the batch's tasks, so a
missing or damaged table is remade by the next batch.
Readers use it only while it is consistent with experiment.json and the folders (read_table).
"""

from __future__ import annotations

import csv
import io
import json
import os
import time
from pathlib import Path

from navbench import store
from navbench.pipeline import sweep_points

TABLE, CSV = "results.parquet", "results.csv"
HEAD = ("run_id", "experiment", "variant", "row")  # then the swept keys
IDENTITY = ("run_index", "seed", "status", "error")  # then the metrics and cases.<case>
HEALTH = ("diverged", "failure", "diverged_at_s", "fusion_tick_s", "wall_s", "reused_from", "config_key")
TEXT = {"run_id", "experiment", "variant", "row", "status", "error", "failure", "reused_from", "config_key"}
CASES, CONFIG, PROVENANCE = "cases.", "config.", "provenance."  # after the health keys: config.*, provenance.*
STAMPS, STAMPS_KEY = "_stamps", b"navbench.stamps"  # a row's stamps (no column); their place in the file


def canon(value):
    """A value as the text that stands for it in a column of mixed types (and that sweep points
    are matched by): a string itself, a number as repr(float), else JSON; None stays None."""
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value))
    return json.dumps(value, sort_keys=True)


def flatten(marker: dict) -> dict:
    """A run's metrics.json as table cells (no stamps): the metrics with each band as _lo/_hi,
    cases.<case>, the health keys; status 'done'."""
    row = {
        "run_id": marker.get("run_id"),
        "experiment": marker["experiment"],
        "row": marker.get("row"),
        **(marker.get("point") or {}),
        "run_index": marker["run_index"],
        "seed": marker.get("seed"),
        "status": "done",
        "error": None,
    }
    for key, value in marker["metrics"].items():
        if isinstance(value, (list, tuple)) or (value is None and key.endswith("_band")):
            row[f"{key}_lo"], row[f"{key}_hi"] = value if value is not None else (None, None)
        else:
            row[key] = value
    row.update({f"{CASES}{k}": v for k, v in (marker.get("cases") or {}).items()})
    row.update({k: marker.get(k) for k in HEALTH})
    row.update({f"{PROVENANCE}{k}": v for k, v in (marker.get("provenance") or {}).items()})
    return row


def config_cells(exp) -> dict:
    """config.<key path> of every key of a resolved run config (navbench.config.Experiment) but
    its name and row (the experiment and row columns): mappings by key, lists of mappings by item
    index (trajectory.segments.0.end_s, as --set addresses them), any other list as JSON text in
    one cell (config.sensors: '["bd", "dvl"]')."""
    out = {}

    def walk(node, path: str) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                walk(value, f"{path}.{key}")
        elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
            for i, value in enumerate(node):
                walk(value, f"{path}.{i}")
        else:
            out[path] = json.dumps(node) if isinstance(node, list) else node

    for key, value in exp.model_dump(mode="json", exclude={"name", "row"}).items():
        walk(value, f"{CONFIG}{key}")
    return out


def _last_line(path: Path) -> str:
    try:
        lines = [ln for ln in path.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
    except OSError as exc:
        return f"{path}: unreadable ({exc.strerror or exc})"
    return lines[-1].strip() if lines else "failed (empty error.txt)"


def run_row(task, error: str | None = None) -> dict:
    """The table row of one planned run (navbench.pipeline.runs.Task) from its folder: metrics.json when
    it verifies (sizes), else failed (`error`, or error.txt's last line), damaged or missing."""
    folder = Path(task.folder)
    variant = folder.parent.name.partition("+")[2] or None
    base = {
        "run_id": folder.name,
        "experiment": task.exp.name,
        "variant": variant,
        "row": task.exp.row,
        **task.point,
        "run_index": task.run_index,
        "seed": task.exp.seed,
        **config_cells(task.exp),
    }
    marker = folder / store.MARKER
    problem = store.verify_run(folder, unlisted_ok=True) if marker.exists() else None
    if marker.exists() and not problem:
        try:
            m = json.loads(marker.read_text(encoding="utf-8"))
            st = marker.stat()
        except (OSError, ValueError) as exc:
            problem = f"{marker}: unreadable ({exc})"
        else:
            sizes = {name: entry.get("size_bytes") for name, entry in (m.get("files") or {}).items()}
            return {
                **base,
                **flatten(m),
                STAMPS: {
                    "metrics_json_size_bytes": st.st_size,
                    "metrics_json_mtime_ns": st.st_mtime_ns,
                    "metrics_json_inode": st.st_ino,
                    "files_size_bytes": sizes,
                },
            }
    if problem:
        return {**base, "status": "damaged", "error": problem}
    if error is not None or (folder / store.ERROR).exists():
        return {**base, "status": "failed", "error": error if error is not None else _last_line(folder / store.ERROR)}
    return {**base, "status": "missing", "error": None}


def columns(rows: list[dict], point_keys=()) -> list[str]:
    """The column order: run id, experiment, variant, row, the swept keys, index, seed, status,
    error, the metrics (first-seen order), the case counts, health, config.*, provenance.*."""
    point_keys = list(point_keys)
    fixed = set(HEAD) | set(IDENTITY) | set(HEALTH) | set(point_keys) | {STAMPS}
    seen = list(dict.fromkeys(k for r in rows for k in r if k not in fixed))
    spaces = (CASES, CONFIG, PROVENANCE)
    return [
        *HEAD,
        *point_keys,
        *IDENTITY,
        *(k for k in seen if not k.startswith(spaces)),
        *(k for k in seen if k.startswith(CASES)),
        *HEALTH,
        *(k for p in spaces[1:] for k in seen if k.startswith(p)),
    ]


def _arrow_column(name: str, values: list):
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if (
        name in TEXT
        or any(isinstance(v, str) for v in present)
        or not all(isinstance(v, (bool, int, float)) for v in present)
    ):
        return pa.array([canon(v) for v in values], pa.string())
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        if all(-(2**63) <= v < 2**63 for v in present):
            return pa.array(values, pa.int64())
        return pa.array([None if v is None else str(v) for v in values], pa.string())  # beyond int64: exact, as text
    if any(isinstance(v, bool) for v in present):  # booleans among numbers: as text, not as 0/1
        return pa.array([canon(v) for v in values], pa.string())
    return pa.array([None if v is None else float(v) for v in values], pa.float64())


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def write_table(rundir, rows: list[dict], point_keys=()) -> None:
    """results.parquet (the rows' stamps in its metadata) and results.csv of the rows (run_row),
    each replaced whole (store.atomic_write_bytes: an OSError is a StoreError naming the file)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = columns(rows, point_keys)
    stamps = {r["run_id"]: r[STAMPS] for r in rows if STAMPS in r}
    table = pa.table(
        {c: _arrow_column(c, [r.get(c) for r in rows]) for c in cols},
        metadata={STAMPS_KEY: json.dumps(stamps, sort_keys=True).encode()},
    )
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(cols)
    for values in zip(*(table.column(c).to_pylist() for c in cols)):
        writer.writerow([_csv_cell(v) for v in values])
    store.atomic_write_bytes(Path(rundir) / TABLE, sink.getvalue().to_pybytes())
    store.atomic_write_bytes(Path(rundir) / CSV, text.getvalue().encode())


class Writer:
    """The results tables of a batch's experiment folders, kept as its runs complete: record()
    after each finished run (rewrites the files at most every interval_s, and at most 10 % of
    the time for a table so large that a write takes longer than interval_s / 10), close() at the end.
    The rows of every task are read from the folders at the first write, then the recorded
    ones replaced; a table that cannot be written is retried, and close() raises its StoreError."""

    INTERVAL_S = 2.0  # thousands of runs: a table rewrite (milliseconds) at most this often

    def __init__(self, tasks, interval_s: float | None = None):
        self.tasks, self.interval_s = list(tasks), self.INTERVAL_S if interval_s is None else interval_s
        self.rows: dict | None = None
        self.due_s, self.error = time.monotonic() + self.interval_s, None

    def record(self, tasks, failed: dict) -> None:
        """The rows of these finished tasks (failed: label -> one-line error of those that failed)."""
        if self.rows is not None:
            for t in tasks:
                self.rows[t.folder] = run_row(t, failed.get(t.label))
        if time.monotonic() >= self.due_s:
            self.flush(failed)

    def flush(self, failed: dict | None = None) -> None:
        if self.rows is None:
            self.rows = {t.folder: run_row(t, (failed or {}).get(t.label)) for t in self.tasks}
        t0, self.error = time.monotonic(), None
        by_dir: dict = {}
        for t in self.tasks:
            by_dir.setdefault(t.folder.parent, []).append(t)
        for rundir, tasks in by_dir.items():
            try:
                write_table(rundir, [self.rows[t.folder] for t in tasks], sweep_points.keys(t.point for t in tasks))
            except store.StoreError as exc:
                self.error = exc
        # the next write after interval_s, or 10 times this write's time: at most 10 % of the driver's time
        self.due_s = time.monotonic() + max(self.interval_s, 10 * (time.monotonic() - t0))

    def close(self, failed: dict | None = None) -> None:
        """Write the final tables (every row re-read from its folder); StoreError if one cannot be written."""
        self.rows = None
        self.flush(failed)
        if self.error is not None:
            raise self.error


def _stamps_hold(rundir: Path, run_id: str, stamp) -> bool:
    """A done run's metrics.json and files have the size (and metrics.json the mtime and inode:
    a rewritten run is a new file) its stamp recorded."""
    folder = f"{rundir}{os.sep}{run_id}{os.sep}"  # thousands of stats: plain strings, not Paths
    try:
        st = os.stat(folder + store.MARKER)
        if [st.st_size, st.st_mtime_ns, st.st_ino] != [
            stamp[k] for k in ("metrics_json_size_bytes", "metrics_json_mtime_ns", "metrics_json_inode")
        ]:
            return False
        return all(os.stat(folder + name).st_size == size for name, size in stamp["files_size_bytes"].items())
    except (OSError, TypeError, KeyError, AttributeError):
        return False


def read_table(rundir, manifest: dict) -> list[dict] | None:
    """The rows of results.parquet (but config.* and provenance.*) when it lists the manifest's
    runs in order, each done row's stamps hold (so its metrics equal its metrics.json and its files
    have their sizes) and no other row's folder has become complete; else None (missing, damaged,
    stale, or written by an earlier navbench: no stamps in its metadata)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rundir = Path(rundir)
    try:
        schema = pq.read_schema(rundir / TABLE)
        stamps = json.loads((schema.metadata or {})[STAMPS_KEY])  # none: a table of an earlier navbench
        rows = pq.read_table(
            rundir / TABLE, columns=[c for c in schema.names if not c.startswith((CONFIG, PROVENANCE))]
        ).to_pylist()  # what the tables read: not the config and provenance
    except (OSError, pa.ArrowException, KeyError, ValueError):
        return None
    if [r.get("run_id") for r in rows] != list(manifest.get("runs") or []) or not isinstance(stamps, dict):
        return None
    for r in rows:
        done = r.get("status") == "done"
        if (done and not _stamps_hold(rundir, r["run_id"], stamps.get(r["run_id"]))) or (
            not done and (rundir / r["run_id"] / store.MARKER).exists()
        ):
            return None
    return rows


def point_lookup(points: list[dict]) -> dict:
    """The manifest's sweep points by the canon() of their values (what as_result matches)."""
    keys = sweep_points.keys(points)
    return {
        "keys": keys,
        "fixed": set(HEAD) | set(IDENTITY) | set(HEALTH) | set(keys),
        "points": {tuple(canon(p.get(k)) for k in keys): p for p in reversed(points)},
    }  # the first of equals


def as_result(row: dict, lookup: dict) -> dict | None:
    """A done row as the metrics.json it was made from (the keys the tables and figures read:
    experiment, row, run_id, run_index, seed, point, metrics, cases, health), its sweep point the
    manifest's point whose values it holds (lookup: point_lookup of the manifest's points); None
    when none matches (the table is stale)."""
    point = lookup["points"].get(tuple(canon(row.get(k)) for k in lookup["keys"]))
    if point is None:
        return None
    fixed = lookup["fixed"]
    m, cases = {}, {}
    for key, value in row.items():
        if key in fixed or key.startswith((CONFIG, PROVENANCE)):
            continue
        if key.startswith(CASES):
            cases[key[len(CASES) :]] = value
        elif key.endswith("_band_lo"):
            lo, hi = value, row.get(key[:-3] + "_hi")
            m[key[:-3]] = None if lo is None and hi is None else [lo, hi]
        elif not key.endswith("_band_hi") and value is not None:
            m[key] = value
    out = {
        "experiment": row["experiment"],
        "row": row["row"],
        "run_index": row["run_index"],
        "seed": row["seed"],
        "run_id": row["run_id"],
        "point": dict(point),
        "metrics": m,
        "cases": cases,
    }
    out.update({k: row[k] for k in HEALTH if row.get(k) is not None or k in ("failure", "diverged_at_s")})
    return out
