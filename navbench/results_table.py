"""The results table of an experiment: runs/<experiment>/results.parquet and results.csv, one row
per run of its manifest (experiment.json, in its order) with the run id, row, every swept key as
its own column (full key path), the Monte Carlo index, seed, status (done, failed, damaged,
missing), the error of a run that is not done, every metric of metrics.json (a band [lo, hi]
as <key>_lo and <key>_hi), the case counts (cases.<case>), the health keys, wall time, and the
size, mtime and inode of metrics.json with every listed file's size (the stamps read_table checks).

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

TABLE, CSV = "results.parquet", "results.csv"
HEAD = ("run_id", "experiment", "row")  # then the swept keys
IDENTITY = ("run_index", "seed", "status", "error")  # then the metrics and cases.<case>
HEALTH = ("diverged", "failure", "diverged_at_s", "fusion_tick_s", "wall_s", "reused_from", "config_key")
STAMPS = ("metrics_json_size_bytes", "metrics_json_mtime_ns", "metrics_json_inode", "files_size_bytes")
TEXT = {"run_id", "experiment", "row", "status", "error", "failure", "reused_from", "config_key", "files_size_bytes"}
CASES = "cases."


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
    row = {"run_id": marker.get("run_id"), "experiment": marker["experiment"], "row": marker.get("row"),
           **(marker.get("point") or {}), "run_index": marker["run_index"], "seed": marker.get("seed"),
           "status": "done", "error": None}
    for key, value in marker["metrics"].items():
        if isinstance(value, (list, tuple)) or (value is None and key.endswith("_band")):
            row[f"{key}_lo"], row[f"{key}_hi"] = value if value is not None else (None, None)
        else:
            row[key] = value
    row.update({f"{CASES}{k}": v for k, v in (marker.get("cases") or {}).items()})
    row.update({k: marker.get(k) for k in HEALTH})
    return row


def _last_line(path: Path) -> str:
    try:
        lines = [ln for ln in path.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
    except OSError as exc:
        return f"{path}: unreadable ({exc.strerror or exc})"
    return lines[-1].strip() if lines else "failed (empty error.txt)"


def run_row(task, error: str | None = None) -> dict:
    """The table row of one planned run (navbench.runs.Task) from its folder: metrics.json when
    it verifies (sizes), else failed (`error`, or error.txt's last line), damaged or missing."""
    folder = Path(task.folder)
    base = {"run_id": folder.name, "experiment": task.exp.name, "row": task.exp.row, **task.point,
            "run_index": task.run_index, "seed": task.exp.seed}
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
            return {**base, **flatten(m), "metrics_json_size_bytes": st.st_size, "metrics_json_mtime_ns": st.st_mtime_ns,
                    "metrics_json_inode": st.st_ino, "files_size_bytes": json.dumps(sizes, sort_keys=True)}
    if problem:
        return {**base, "status": "damaged", "error": problem}
    if error is not None or (folder / store.ERROR).exists():
        return {**base, "status": "failed", "error": error if error is not None else _last_line(folder / store.ERROR)}
    return {**base, "status": "missing", "error": None}


def columns(rows: list[dict], point_keys=()) -> list[str]:
    """The column order: run id, experiment, row, the swept keys, index, seed, status, error, the
    metrics (first-seen order), the case counts, health, stamps."""
    point_keys = list(point_keys)
    fixed = set(HEAD) | set(IDENTITY) | set(HEALTH) | set(STAMPS) | set(point_keys)
    seen = list(dict.fromkeys(k for r in rows for k in r if k not in fixed))
    metrics = [k for k in seen if not k.startswith(CASES)]
    return [*HEAD, *point_keys, *IDENTITY, *metrics, *(k for k in seen if k.startswith(CASES)), *HEALTH, *STAMPS]


def _arrow_column(name: str, values: list):
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if name in TEXT or any(isinstance(v, str) for v in present) or not all(
            isinstance(v, (bool, int, float)) for v in present):
        return pa.array([canon(v) for v in values], pa.string())
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        if all(-2**63 <= v < 2**63 for v in present):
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
    """results.parquet and results.csv of the rows (run_row), each replaced whole
    (store.atomic_write_bytes: an OSError is a StoreError naming the file)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = columns(rows, point_keys)
    table = pa.table({c: _arrow_column(c, [r.get(c) for r in rows]) for c in cols})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(cols)
    for values in zip(*(table.column(c).to_pylist() for c in cols)):
        writer.writerow([_csv_cell(v) for v in values])
    store.atomic_write_bytes(Path(rundir) / TABLE, sink.getvalue().to_pybytes())
    store.atomic_write_bytes(Path(rundir) / CSV, text.getvalue().encode())


def _point_keys(tasks) -> list[str]:
    return list(dict.fromkeys(k for t in tasks for k in t.point))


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
                write_table(rundir, [self.rows[t.folder] for t in tasks], _point_keys(tasks))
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


def _stamps_hold(rundir: Path, row: dict) -> bool:
    """A done row's metrics.json and files have the size (and metrics.json the mtime and inode:
    a rewritten run is a new file) recorded."""
    folder = f"{rundir}{os.sep}{row['run_id']}{os.sep}"  # thousands of stats: plain strings, not Paths
    try:
        st = os.stat(folder + store.MARKER)
        if (st.st_size, st.st_mtime_ns, st.st_ino) != tuple(row.get(k) for k in STAMPS[:3]):
            return False
        return all(os.stat(folder + name).st_size == size for name, size in json.loads(row["files_size_bytes"]).items())
    except (OSError, TypeError, ValueError, AttributeError):
        return False


def read_table(rundir, manifest: dict) -> list[dict] | None:
    """The rows of results.parquet when it lists the manifest's runs in order, each done row's
    stamps hold (so its metrics equal its metrics.json and its files have their sizes) and no
    other row's folder has become complete; else None (missing, damaged or stale)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rundir = Path(rundir)
    try:
        rows = pq.read_table(rundir / TABLE).to_pylist()
    except (OSError, pa.ArrowException):
        return None
    if [r.get("run_id") for r in rows] != list(manifest.get("runs") or []):
        return None
    for r in rows:
        done = r.get("status") == "done"
        if (done and not _stamps_hold(rundir, r)) or (not done and (rundir / r["run_id"] / store.MARKER).exists()):
            return None
    return rows


def point_lookup(points: list[dict]) -> dict:
    """The manifest's sweep points by the canon() of their values (what as_result matches)."""
    keys = list(dict.fromkeys(k for p in points for k in p))
    return {"keys": keys, "fixed": set(HEAD) | set(IDENTITY) | set(HEALTH) | set(STAMPS) | set(keys),
            "points": {tuple(canon(p.get(k)) for k in keys): p for p in reversed(points)}}  # the first of equals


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
        if key in fixed:
            continue
        if key.startswith(CASES):
            cases[key[len(CASES):]] = value
        elif key.endswith("_band_lo"):
            lo, hi = value, row.get(key[:-3] + "_hi")
            m[key[:-3]] = None if lo is None and hi is None else [lo, hi]
        elif not key.endswith("_band_hi") and value is not None:
            m[key] = value
    out = {"experiment": row["experiment"], "row": row["row"], "run_index": row["run_index"], "seed": row["seed"],
           "run_id": row["run_id"], "point": dict(point), "metrics": m, "cases": cases}
    out.update({k: row[k] for k in HEALTH if row.get(k) is not None or k in ("failure", "diverged_at_s")})
    return out
