"""Logging cost and size of one paper run (10,800 s, configs/paper/base.yaml, run index 0).

run(): where a run's time goes, medians of `repeat` after a warm-up run: the fusion (the
sensor streams and the jitted loop), the series and metrics, series.npz, and write_logs
(log.mcap + log.rrd at the default log section); the logs' share of the whole; the files'
sizes. Target: logs at most 5 % of a run, at most 3 MB.
writers(): the MCAP of that run written by navbench.logs.mcap (the mcap package's Writer) and
by the Foxglove SDK (`foxglove-sdk`, not a dependency: pip install it to measure), the same
JSON messages with the same zstd level and chunk size, and the SDK with its protobuf
foxglove.LocationFix for the two tracks.
index_cost(): that run's log.mcap with and without MessageIndex records (issue 23): bytes, and
the messages the Python mcap reader and @mcap/core's McapIndexedReader (the Foxglove app's,
tests/mcap_js, where node and its packages are installed) read from each.
`python -m bench.logs` prints the three tables.
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from bench.timing import median_time
from navbench import config, store
from navbench.fusion.runner import run_experiments
from navbench.logs import decimated, mcap, raw_decimated, write_logs
from navbench.pipeline import execute
from navbench.scoring import series

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "paper" / "base.yaml"
INDEXED_READER = ROOT / "tests" / "mcap_js" / "read_indexed.mjs"


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _phases(exp, tmp: Path) -> tuple[dict, dict]:
    (motion, s), t_sim = _timed(lambda: execute.run_inputs(exp, 0))
    result, t_fuse = _timed(lambda: run_experiments([(exp, 0, motion, s)])[0])
    ser, t_ser = _timed(lambda: series.series(exp, result, s))
    _, t_met = _timed(lambda: series.run_metrics(exp, result, ser))
    kept = series.stored(ser)
    npz, t_npz = _timed(lambda: store.npz_bytes(kept))
    paths, t_logs = _timed(lambda: write_logs(tmp, exp, kept, s, run_index=0))
    sizes = {"series.npz": len(npz), **{p.name: p.stat().st_size for p in paths}}
    return {"fusion_s": t_sim + t_fuse, "series_s": t_ser + t_met, "npz_s": t_npz, "logs_s": t_logs}, sizes


def run(repeat: int = 3) -> list[dict]:
    exp = config.load(BASE)
    with tempfile.TemporaryDirectory(prefix="navbench-bench-logs-") as tmp:
        _phases(exp, Path(tmp) / "warm")  # JIT compile, the ideal IMU increments
        runs = [_phases(exp, Path(tmp) / f"r{i}") for i in range(repeat)]
    med = {k: statistics.median(r[0][k] for r in runs) for k in runs[0][0]}
    total = sum(med.values())
    sizes = runs[-1][1]
    logs_bytes = sizes.get("log.mcap", 0) + sizes.get("log.rrd", 0)
    return [
        {
            "benchmark": "paper run (10,800 s), default log section",
            **med,
            "logs_share": med["logs_s"] / total,
            "target_share": 0.05,
            "logs_MB": logs_bytes / 1e6,
            "target_MB": 3.0,
            "note": ", ".join(f"{k} {v / 1e6:.2f} MB" for k, v in sizes.items()) + f"; medians of {repeat}",
        }
    ]


def _sdk_write(path: Path, exp, tops: dict, run_index: int, typed_fixes: bool) -> None:
    """The same topics through the Foxglove SDK's MCAP writer (zstd level 3, 1 MiB chunks,
    message indexes, as mcap.write). typed_fixes: the tracks as the SDK's protobuf LocationFix.
    The SDK takes no publish time (it writes the log time) and numbers its own sequences."""
    import json

    import foxglove
    from foxglove import channels, messages
    from foxglove.mcap import MCAPCompression, MCAPWriteOptions

    ctx = foxglove.Context()
    opts = MCAPWriteOptions(
        compression=MCAPCompression.Zstd,
        compression_level=3,
        chunk_size=mcap.CHUNK_BYTES,
        emit_message_indexes=True,
        compression_threads=0,
    )
    with foxglove.open_mcap(path, allow_overwrite=True, context=ctx, writer_options=opts) as writer:
        logs = []
        for topic, (schema, log_ns, _, msgs) in tops.items():
            if typed_fixes and schema is mcap.LOCATION_FIX:
                ch = channels.LocationFixChannel(topic, context=ctx)
                msgs = [_location_fix(json.loads(m), messages) for m in msgs]
            else:
                ch = foxglove.Channel(
                    topic,
                    schema=foxglove.Schema(name=schema["title"], encoding="jsonschema", data=mcap._dumps(schema)),
                    message_encoding="json",
                    context=ctx,
                )
            logs += [(int(t), i, ch, m) for i, (t, m) in enumerate(zip(log_ns.tolist(), msgs))]
        logs.sort(key=lambda x: (x[0], id(x[2]), x[1]))
        for t, _, ch, m in logs:
            ch.log(m, log_time=t)
        writer.write_metadata(mcap.METADATA_NAME, mcap.metadata(exp, run_index))


_COV_TYPES = [
    lambda ms, n=n: getattr(ms.LocationFixPositionCovarianceType, n)
    for n in ("Unknown", "Approximated", "DiagonalKnown", "Known")
]


def _location_fix(m: dict, messages):
    v = m.get("velocity", {})
    return messages.LocationFix(
        timestamp=messages.Timestamp(m["timestamp"]["sec"], m["timestamp"]["nsec"]),
        frame_id=m["frame_id"],
        latitude=m["latitude"],
        longitude=m["longitude"],
        altitude=m["altitude"],
        position_covariance=[float(c) for c in m["position_covariance"]],
        position_covariance_type=_COV_TYPES[m["position_covariance_type"]](messages),
        heading=m.get("heading"),
        velocity=messages.Vector3(x=v.get("x", 0.0), y=v.get("y", 0.0), z=v.get("z", 0.0)),
    )


def _logged_run():
    """The paper run's config, its series at log.rate_hz and its streams at log.raw_rate_hz."""
    exp = config.load(BASE)
    motion, s = execute.run_inputs(exp, 0)
    kept = series.stored(series.series(exp, run_experiments([(exp, 0, motion, s)])[0], s))
    return exp, decimated(kept, exp.log.rate_hz), raw_decimated(s, exp.log.raw_rate_hz)


def writers(repeat: int = 3) -> list[dict]:
    exp, small, raw = _logged_run()
    rows = []
    with tempfile.TemporaryDirectory(prefix="navbench-bench-mcap-") as tmp:
        tmp = Path(tmp)
        render = median_time(lambda: mcap.topics(exp, small, raw), repeat=repeat)
        tops = mcap.topics(exp, small, raw)
        cases = {"navbench.logs.mcap (mcap Writer)": lambda p: mcap.write(p, exp, small, raw, 0)}
        try:
            import foxglove  # noqa: F401

            cases["foxglove-sdk, same JSON messages"] = lambda p: _sdk_write(p, exp, tops, 0, False)
            cases["foxglove-sdk, protobuf LocationFix"] = lambda p: _sdk_write(p, exp, tops, 0, True)
        except ImportError:
            rows.append({"writer": "foxglove-sdk", "note": "not installed (pip install foxglove-sdk)"})
        for name, fn in cases.items():
            path = tmp / f"{len(rows)}.mcap"
            t = median_time(lambda: fn(path), repeat=repeat)
            sdk = name.startswith("foxglove")
            rows.append(
                {
                    "writer": name,
                    "write_s": t + (render if sdk else 0.0),
                    "render_s": render,
                    "size_MB": path.stat().st_size / 1e6,
                    "note": f"median of {repeat}" + ("; render_s included in write_s" if sdk else ""),
                }
            )
    return rows


def _indexed_reader_messages(path: Path) -> str | int:
    """The messages McapIndexedReader reads from path, its error message, or why it did not run."""
    node = shutil.which("node")
    if node is None or not (INDEXED_READER.parent / "node_modules").is_dir():
        return "not run: node or tests/mcap_js/node_modules absent (make mcap-js)"
    res = subprocess.run([node, str(INDEXED_READER), str(path)], capture_output=True, text=True, timeout=120)
    return json.loads(res.stdout)["total"] if res.returncode == 0 else res.stderr.strip().rpartition(": ")[2]


def index_cost() -> list[dict]:
    from mcap.reader import make_reader
    from mcap.writer import IndexType

    exp, small, raw = _logged_run()
    rows, default = [], mcap.INDEXES
    with tempfile.TemporaryDirectory(prefix="navbench-bench-mcap-") as tmp:
        for name, index_types in (
            ("no message indexes", default & ~IndexType.MESSAGE),
            ("message indexes (mcap.INDEXES)", default | IndexType.MESSAGE),
        ):
            path = Path(tmp) / "log.mcap"
            try:
                mcap.INDEXES = index_types
                mcap.write(path, exp, small, raw, 0)
            finally:
                mcap.INDEXES = default
            with open(path, "rb") as fh:
                n_py = sum(1 for _ in make_reader(fh, validate_crcs=True).iter_messages())
            rows.append(
                {
                    "log.mcap": name,
                    "bytes": path.stat().st_size,
                    "python_reader": n_py,
                    "indexed_reader": _indexed_reader_messages(path),
                }
            )
    rows[1]["note"] = f"+{rows[1]['bytes'] - rows[0]['bytes']} B (x{rows[1]['bytes'] / rows[0]['bytes']:.3f})"
    return rows


if __name__ == "__main__":
    from bench.__main__ import print_table

    print_table("Run logs (one core)", run())
    print_table("MCAP writers (one core)", writers())
    print_table("MCAP message indexes", index_cost())
