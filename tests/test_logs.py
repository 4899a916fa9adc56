"""Run logs (navbench.logs): log.mcap read back with CRCs against its schemas and the series,
by the Foxglove app's indexed TypeScript reader as well (where node is installed),
`rerun rrd verify` / `rerun mcap check` on real logs and on truncated ones, the .rrd read back
with rerun.chunk.RrdReader, two runs logged in parallel, the log config section, `navbench view`."""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import psutil
import pytest
import yaml
from mcap.reader import make_reader
from rerun.chunk import RrdReader
from typer.testing import CliRunner

from navbench import config, logs, store
from navbench.cli import main as cli
from navbench.cli import viewer
from navbench.logs import mcap as nb_mcap
from navbench.logs import rerun as nb_rerun
from navbench.models.error_state import STATE_NAMES
from navbench.pipeline import batch_file
from navbench.pipeline.execute import execute
from navbench.sensors import simulation

ROOT = Path(__file__).resolve().parents[1]
RERUN = [viewer.rerun_executable()]
SERIES_TOPICS = ("/truth/fix", "/estimate/fix", "/errors/position", "/error_states")
NODE = shutil.which("node")
MCAP_JS = ROOT / "tests" / "mcap_js"  # make mcap-js (part of make test) installs its packages where node is
JS_PACKAGES = ("@mcap/core", "@mcap/nodejs", "@mcap/support")


def short_exp():
    """SINS/BD/DVL of Table 2, 120 s, scored from 0 (one JIT compile for the whole file), logged
    at the record rate (so that the metrics can be recomputed from the logs); raw at the default."""
    return batch_file.rows(
        ROOT / "configs/paper/table2.yaml",
        ["duration_s=120", "metrics.eval_start_s=0", "alignment.duration_s=60", "log.rate_hz=1"],
    )[2]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    exp = short_exp()
    folder = tmp_path_factory.mktemp("run") / "sins-bd-dvl_r000"
    metrics = execute(exp, 0, folder)
    streams = simulation.streams(exp, run_index=0)
    return {
        "exp": exp,
        "dir": folder,
        "metrics": metrics,
        "ser": store.read_npz(folder / "series.npz"),
        "streams": streams,
        "raw": logs.raw_decimated(streams, exp.log.raw_rate_hz),
    }


def assert_printed(actual, expected, fmt: str = nb_mcap.NUM):
    """The numbers read back are the values as the MCAP writer prints them (fmt), and within
    the rounding docs/logs.md states for that format."""
    expected = np.asarray(expected, dtype=np.float64)
    actual = np.asarray(actual, dtype=np.float64)
    np.testing.assert_array_equal(
        actual,
        [float(fmt % v) for v in expected.ravel()]
        if expected.ndim < 2
        else np.vectorize(lambda v: float(fmt % v))(expected),
    )
    bound = {
        nb_mcap.NUM: dict(rtol=0.5 * 10.0 ** (1 - nb_mcap.DIGITS), atol=0),
        nb_mcap.LAT_LON: dict(rtol=0, atol=5e-10),
        nb_mcap.RANGE: dict(rtol=0, atol=5e-4),
    }[fmt]
    np.testing.assert_allclose(actual, expected, **bound)


# --- a JSON Schema subset (what the schemas use), so that a message can fail its schema -----

_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}


def _is_kind(value, kind: str) -> bool:
    if kind == "number":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, _TYPES[kind])


def _choice_errors(value, schema: dict, where: str) -> list[str]:
    """oneOf and const."""
    errs = []
    if "oneOf" in schema:
        if sum(not schema_errors(value, s, where) for s in schema["oneOf"]) != 1:
            errs.append(f"{where}: matches not exactly one of oneOf")
    if "const" in schema and not (value == schema["const"] and type(value) is type(schema["const"])):
        errs.append(f"{where}: {value!r} != const {schema['const']!r}")
    return errs


def _object_errors(value: dict, schema: dict, where: str) -> list[str]:
    props = schema.get("properties", {})
    errs = [f"{where}: missing {k}" for k in schema.get("required", []) if k not in value]
    if schema.get("additionalProperties") is False:
        errs += [f"{where}: unexpected {k}" for k in value if k not in props]
    for k, v in value.items():
        if k in props:
            errs += schema_errors(v, props[k], f"{where}.{k}")
    return errs


def _array_errors(value: list, schema: dict, where: str) -> list[str]:
    errs = []
    if len(value) < schema.get("minItems", 0) or len(value) > schema.get("maxItems", 1 << 60):
        errs.append(f"{where}: {len(value)} items")
    for i, v in enumerate(value):
        errs += schema_errors(v, schema.get("items", {}), f"{where}[{i}]")
    return errs


def _bound_errors(value, schema: dict, where: str) -> list[str]:
    errs = []
    if "minimum" in schema and value < schema["minimum"]:
        errs.append(f"{where}: {value} < {schema['minimum']}")
    if "maximum" in schema and value > schema["maximum"]:
        errs.append(f"{where}: {value} > {schema['maximum']}")
    return errs


def schema_errors(value, schema: dict, where: str = "$") -> list[str]:
    errs = _choice_errors(value, schema, where)
    if "type" in schema:
        kinds = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(_is_kind(value, k) for k in kinds):
            return errs + [f"{where}: {value!r} is not of type {kinds}"]
    if isinstance(value, dict):
        errs += _object_errors(value, schema, where)
    if isinstance(value, list):
        errs += _array_errors(value, schema, where)
    if _is_kind(value, "number"):
        errs += _bound_errors(value, schema, where)
    return errs


def test_schema_checker_rejects_bad_messages():
    fix = {
        "timestamp": {"sec": 1, "nsec": 0},
        "frame_id": "x",
        "latitude": 1.0,
        "longitude": 2.0,
        "altitude": 0.0,
        "position_covariance": [0.0] * 9,
        "position_covariance_type": 2,
    }
    assert schema_errors(fix, nb_mcap.LOCATION_FIX) == []
    assert schema_errors({**fix, "position_covariance_type": 7}, nb_mcap.LOCATION_FIX)
    assert schema_errors({**fix, "position_covariance": [0.0] * 8}, nb_mcap.LOCATION_FIX)
    assert schema_errors({k: v for k, v in fix.items() if k != "latitude"}, nb_mcap.LOCATION_FIX)
    assert schema_errors({**fix, "latitude": "1"}, nb_mcap.LOCATION_FIX)
    assert schema_errors({**fix, "timestamp": {"sec": 1, "nsec": 10**9}}, nb_mcap.LOCATION_FIX)


# --- MCAP -------------------------------------------------------------------------------------


def read_mcap(path: Path):
    """Every message of an MCAP (CRCs validated), decoded, per topic; the schemas; the metadata."""
    msgs, schemas, times = {}, {}, []
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            schemas[channel.topic] = json.loads(schema.data)
            msgs.setdefault(channel.topic, []).append(
                (message.log_time, message.publish_time, json.loads(message.data))
            )
            times.append(message.log_time)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return msgs, schemas, metadata, summary, times


def test_mcap_reads_back_against_schemas_and_series(run):
    exp, ser, s = run["exp"], run["ser"], run["raw"]
    msgs, schemas, metadata, summary, times = read_mcap(run["dir"] / "log.mcap")
    n = len(ser["t_s"])  # rate 1 Hz = the record rate: every record
    expected = {
        **{t: n for t in SERIES_TOPICS},
        "/beidou/raw": len(s.aiding["bd"].t_s),
        "/dvl/raw": len(s.aiding["dvl"].t_s),
    }
    assert (
        len(s.aiding["dvl"].t_s) == 121 < len(run["streams"].aiding["dvl"].t_s)
    )  # raw at log.raw_rate_hz (1 Hz, 0-120 s), not 10 Hz
    assert {t: len(m) for t, m in msgs.items()} == expected
    assert {c.topic: summary.statistics.channel_message_counts[c.id] for c in summary.channels.values()} == expected
    assert {ci.compression for ci in summary.chunk_indexes} == {"zstd"}
    assert all(ci.message_index_offsets for ci in summary.chunk_indexes)  # MessageIndex records (Foxglove needs them)
    assert times == sorted(times), "messages are written in log_time order"
    assert schemas["/truth/fix"]["title"] == schemas["/estimate/fix"]["title"] == "foxglove.LocationFix"
    for topic, rows in msgs.items():
        for _, _, m in rows:
            assert schema_errors(m, schemas[topic]) == [], topic

    col = lambda topic, key: np.array([m[key] for _, _, m in msgs[topic]], dtype=float)  # noqa: E731
    t_ns = np.round(ser["t_s"] * 1e9).astype(np.int64)
    for topic, who in (("/truth/fix", "truth"), ("/estimate/fix", "est")):
        assert [lt for lt, _, _ in msgs[topic]] == t_ns.tolist()
        assert_printed(col(topic, "latitude"), ser[f"{who}_lat_deg"], nb_mcap.LAT_LON)
        assert_printed(col(topic, "longitude"), ser[f"{who}_lon_deg"], nb_mcap.LAT_LON)
        assert_printed(col(topic, "heading"), np.deg2rad(ser[f"{who}_heading_deg"].astype(np.float64)))
        stamp = np.array([m["timestamp"]["sec"] * 10**9 + m["timestamp"]["nsec"] for _, _, m in msgs[topic]])
        np.testing.assert_array_equal(stamp, t_ns)
    cov = np.array([m["position_covariance"] for _, _, m in msgs["/estimate/fix"]])
    assert_printed(cov[:, 0], ser["east_sigma_m"] ** 2)
    assert_printed(cov[:, 4], ser["north_sigma_m"] ** 2)

    pe = "/errors/position"
    assert_printed(col(pe, "north_m"), ser["north_error_m"])
    assert_printed(col(pe, "east_m"), ser["east_error_m"])
    assert_printed(col(pe, "position_m"), ser["position_error_m"])
    assert_printed(col(pe, "north_3sigma_m"), 3 * ser["north_sigma_m"])
    assert_printed(col(pe, "east_3sigma_m"), 3 * ser["east_sigma_m"])
    assert_printed(col(pe, "nees"), ser["nees"])
    np.testing.assert_array_equal(col(pe, "t_s"), ser["t_s"])

    states = [m for _, _, m in msgs["/error_states"]]
    for name in STATE_NAMES:
        assert_printed([m[name]["estimate"] for m in states], ser[f"est_{name}"])
        assert_printed([m[name]["sigma"] for m in states], ser[f"sigma_{name}"])
        if f"true_{name}" in ser:
            assert_printed([m[name]["truth"] for m in states], ser[f"true_{name}"])
        else:
            assert all("truth" not in m[name] for m in states)
    assert sum(f"true_{n}" in ser for n in STATE_NAMES) == 10  # the sensor errors have a truth

    bd = msgs["/beidou/raw"]
    assert_printed([m["rho_m"] for _, _, m in bd], s.aiding["bd"].rho_m, nb_mcap.RANGE)
    assert_printed([m["rhodot_mps"] for _, _, m in bd], s.aiding["bd"].rhodot_mps)
    assert bd[0][2]["satellites"] == list(s.aiding["bd"].names)
    assert [lt for lt, _, _ in bd] == np.round(s.aiding["bd"].arrival_s * 1e9).astype(np.int64).tolist()
    assert [pt for _, pt, _ in bd] == np.round(s.aiding["bd"].t_s * 1e9).astype(np.int64).tolist()
    assert_printed(col("/dvl/raw", "speed_mps"), s.aiding["dvl"].speed_mps)
    assert_printed(
        col("/dvl/raw", "drift_angle_deg"), np.rad2deg(s.aiding["dvl"].drift_angle_rad)
    )  # dvl.csv's name and unit
    np.testing.assert_array_equal(col("/dvl/raw", "t_s"), s.aiding["dvl"].t_s)

    meta = metadata["navbench"]
    assert config.validate(yaml.safe_load(meta["config_yaml"]), "log.mcap") == exp
    assert meta["config_yaml"] == config.dump(exp)
    assert (meta["seed"], meta["run_index"], meta["row"]) == (str(exp.seed), "0", "SINS/BD/DVL")


@pytest.mark.skipif(
    NODE is None or not all((MCAP_JS / "node_modules" / p).is_dir() for p in JS_PACKAGES),
    reason="node or tests/mcap_js/node_modules absent (make mcap-js installs them where node is)",
)
def test_the_foxglove_apps_indexed_reader_reads_every_message(run):
    """@mcap/core's McapIndexedReader (the Foxglove app's reader; it refused files without
    message indexes) reads, CRCs validated, the messages the Python reader reads, topic by topic."""
    res = subprocess.run(
        [NODE, MCAP_JS / "read_indexed.mjs", run["dir"] / "log.mcap"], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    msgs, _, metadata, summary, _ = read_mcap(run["dir"] / "log.mcap")
    assert got["topics"] == {t: len(m) for t, m in msgs.items()} and len(got["topics"]) == 6
    assert got["total"] == summary.statistics.message_count == sum(map(len, msgs.values()))
    assert got["metadata"] == list(metadata) == ["navbench"]


def _verified(out: str) -> int:
    m = re.search(r"(\d+) files? verified without error", out)
    return int(m.group(1)) if m else -1


def test_rerun_cli_checks_pass_on_real_logs_and_fail_on_truncated(run, tmp_path):
    rrd, mc = run["dir"] / "log.rrd", run["dir"] / "log.mcap"
    res = subprocess.run([*RERUN, "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and _verified(res.stdout + res.stderr) == 1, res.stdout + res.stderr
    res = subprocess.run([*RERUN, "mcap", "check", str(mc)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    for topic in ("/truth/fix", "/estimate/fix", "/errors/position", "/error_states", "/beidou/raw", "/dvl/raw"):
        assert re.search(rf"^ok\s+\d+\s+\d+\s+{re.escape(topic)}\s", res.stdout, re.M), res.stdout

    empty = tmp_path / "empty.rrd"
    empty.write_bytes(b"")
    res = subprocess.run([*RERUN, "rrd", "verify", str(empty)], capture_output=True, text=True, timeout=60)
    assert _verified(res.stdout + res.stderr) == 0  # exits 0 on an empty file: the count tells

    cut_rrd, cut_mcap = tmp_path / "cut.rrd", tmp_path / "cut.mcap"
    cut_rrd.write_bytes(rrd.read_bytes()[: rrd.stat().st_size // 2])
    cut_mcap.write_bytes(mc.read_bytes()[: mc.stat().st_size // 2])
    res = subprocess.run([*RERUN, "rrd", "verify", str(cut_rrd)], capture_output=True, text=True, timeout=60)
    assert res.returncode != 0 and _verified(res.stdout + res.stderr) != 1
    res = subprocess.run([*RERUN, "mcap", "check", str(cut_mcap)], capture_output=True, text=True, timeout=60)
    assert res.returncode != 0
    with open(cut_mcap, "rb") as fh, pytest.raises(Exception):
        list(make_reader(fh, validate_crcs=True).iter_messages())


# --- Rerun ------------------------------------------------------------------------------------


def read_rrd(path: Path):
    """The recording and blueprint entries; per (entity, component) the (times ns, values) of
    its temporal rows, time-ordered; per entity its static components (the value of the last row)."""
    reader = RrdReader(path)
    temporal, static = {}, {}
    for chunk in reader.stream():
        rb = chunk.to_record_batch()
        cols = [c for c in rb.schema.names if c not in ("rerun.controls.RowId", nb_rerun.TIMELINE)]
        if chunk.is_static:
            for c in cols:
                static.setdefault(chunk.entity_path, {})[c] = rb.column(c).to_pylist()[-1]  # the last row
            continue
        t = rb.column(nb_rerun.TIMELINE).cast("int64").to_numpy()
        for c in cols:
            temporal.setdefault((chunk.entity_path, c), []).append((t, rb.column(c).to_pylist()))
    merged = {}
    for key, parts in temporal.items():
        t = np.concatenate([p[0] for p in parts])
        v = [x for p in parts for x in p[1]]
        order = np.argsort(t, kind="stable")
        merged[key] = (t[order], np.array([v[i] for i in order], dtype=float))
    return reader.recordings(), reader.blueprints(), merged, static


def test_rrd_holds_the_series_the_metrics_were_computed_from(run):
    exp, ser, m = run["exp"], run["ser"], run["metrics"]["metrics"]
    recordings, blueprints, data, static = read_rrd(run["dir"] / "log.rrd")
    assert [r.recording_id for r in recordings] == [nb_rerun.recording_id(exp, 0)]
    assert len(blueprints) == 1  # the default blueprint
    t_ns = np.round(ser["t_s"] * 1e9).astype(np.int64)

    t, north = data[("/errors/north", "Scalars:scalars")]
    np.testing.assert_array_equal(t, t_ns)
    np.testing.assert_array_equal(
        north, np.column_stack([ser["north_error_m"], 3 * ser["north_sigma_m"], -3 * ser["north_sigma_m"]])
    )
    _, east = data[("/errors/east", "Scalars:scalars")]
    np.testing.assert_array_equal(east[:, 0], ser["east_error_m"])
    _, pos = data[("/errors/position", "Scalars:scalars")]
    np.testing.assert_array_equal(pos[:, 0], ser["position_error_m"])
    _, nees = data[("/errors/nees", "Scalars:scalars")]
    for who, key in (("truth", "truth"), ("estimate", "est")):
        _, ll = data[(f"/map/{who}", "GeoPoints:positions")]
        ll = ll.reshape(-1, 2)  # one point per row
        np.testing.assert_array_equal(ll[:, 0], ser[f"{key}_lat_deg"])
        np.testing.assert_array_equal(ll[:, 1], ser[f"{key}_lon_deg"])
        track = np.array(static[f"/map/{who}_track"]["GeoLineStrings:line_strings"][0], dtype=float)
        np.testing.assert_array_equal(track, np.column_stack([ser[f"{key}_lat_deg"], ser[f"{key}_lon_deg"]]))
    states = nb_rerun.sensor_states(ser)
    assert len(states) == 10
    for name in states:
        _, v = data[(f"/error_states/{name}", "Scalars:scalars")]
        np.testing.assert_array_equal(v[:, 0], ser[f"est_{name}"])
        np.testing.assert_array_equal(v[:, 1], ser[f"true_{name}"])
        np.testing.assert_array_equal(v[:, 2], ser[f"est_{name}"] + 3 * ser[f"sigma_{name}"])  # float32, as stored
    assert static["/errors/north"]["SeriesLines:names"] == ["north error", "+3 sigma", "-3 sigma"]

    # the run's metrics, recomputed from what the recording holds
    window = t_ns >= exp.metrics.eval_start_s * 1e9
    assert np.mean(nees[window, 0]) == pytest.approx(m["mean_nees"], rel=1e-6)  # the float32 of series.npz
    assert pos[-1, 0] == pytest.approx(m["final_position_error_m"], rel=1e-6)
    props = static["/__properties/navbench"]
    assert props["config_yaml"] == [config.dump(exp)] and props["seed"] == [exp.seed] and props["run_index"] == [0]


def test_two_runs_logged_in_parallel_give_two_clean_recordings(run, tmp_path):
    exp = run["exp"].model_copy(update={"log": run["exp"].log.model_copy(update={"runs": "all"})})
    folders = {k: tmp_path / f"r{k}" for k in (1, 2)}
    errors = []

    def go(k):
        try:
            execute(exp, k, folders[k])
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [threading.Thread(target=go, args=(k,)) for k in folders]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    seen = {}
    for k, folder in folders.items():
        ser = store.read_npz(folder / "series.npz")
        recordings, _, data, static = read_rrd(folder / "log.rrd")
        assert [r.recording_id for r in recordings] == [nb_rerun.recording_id(exp, k)]
        t, north = data[("/errors/north", "Scalars:scalars")]
        assert len(t) == len(ser["t_s"])  # no rows of the other run
        np.testing.assert_array_equal(north[:, 0], ser["north_error_m"])
        assert static["/__properties/navbench"]["run_index"] == [k]
        msgs, _, metadata, _, _ = read_mcap(folder / "log.mcap")
        assert metadata["navbench"]["run_index"] == str(k)
        assert_printed([m["north_m"] for _, _, m in msgs["/errors/position"]], ser["north_error_m"])
        seen[k] = ser["north_error_m"]
    assert not np.array_equal(seen[1], seen[2])  # two different runs


# --- config, decimation, CLI ------------------------------------------------------------------


def test_log_rate_decimates_and_log_flags_switch_files_off(run, tmp_path):
    exp, ser, s = run["exp"], run["ser"], run["streams"]
    slow = exp.model_copy(update={"log": config.Log(rate_hz=0.25)})
    paths = logs.write_logs(tmp_path / "slow", slow, ser, s, run_index=0)
    assert [p.name for p in paths] == ["log.mcap", "log.rrd"]
    keep = logs.decimate(ser["t_s"], 0.25)
    assert np.all(np.diff(ser["t_s"][keep]) == 4.0) and len(keep) == 30
    msgs, _, _, _, _ = read_mcap(tmp_path / "slow" / "log.mcap")
    assert len(msgs["/truth/fix"]) == len(keep)
    assert len(msgs["/dvl/raw"]) == len(logs.decimate(s.aiding["dvl"].t_s, 1.0)) == 121  # raw: log.raw_rate_hz, 1 Hz
    _, _, data, _ = read_rrd(tmp_path / "slow" / "log.rrd")
    np.testing.assert_array_equal(data[("/errors/north", "Scalars:scalars")][1][:, 0], ser["north_error_m"][keep])

    only_mcap = exp.model_copy(update={"log": config.Log(rerun=False)})
    assert [p.name for p in logs.write_logs(tmp_path / "m", only_mcap, ser, s)] == ["log.mcap"]
    assert not (tmp_path / "m" / "log.rrd").exists()
    none = exp.model_copy(update={"log": config.Log(mcap=False, rerun=False)})
    assert logs.write_logs(tmp_path / "none", none, ser, s) == [] and not (tmp_path / "none").exists()

    every = exp.model_copy(update={"log": config.Log(raw_rate_hz=None, rerun=False)})
    logs.write_logs(tmp_path / "every", every, ser, s, run_index=0)
    msgs, _, _, _, _ = read_mcap(tmp_path / "every" / "log.mcap")
    assert len(msgs["/dvl/raw"]) == len(s.aiding["dvl"].t_s) == 1201 and len(msgs["/beidou/raw"]) == len(
        s.aiding["bd"].t_s
    )


@pytest.mark.parametrize("runs, logged", [("first", [0]), ("all", [0, 1, 2]), ("none", [])])
def test_log_runs_says_which_monte_carlo_runs_are_logged(run, tmp_path, runs, logged):
    exp = run["exp"].model_copy(update={"log": config.Log(runs=runs)})
    for k in range(3):
        paths = logs.write_logs(tmp_path / f"r{k}", exp, run["ser"], run["streams"], run_index=k)
        assert [p.name for p in paths] == (["log.mcap", "log.rrd"] if k in logged else [])
        assert sorted(p.name for p in (tmp_path / f"r{k}").glob("*")) == [p.name for p in paths]


def test_non_finite_values_of_a_diverged_run(run, tmp_path):
    ser = {k: v.copy() for k, v in run["ser"].items()}
    ser["est_lat_deg"][5] = np.nan
    ser["north_error_m"][3] = np.inf
    ser["sigma_clock_bias_m"][7] = np.nan
    logs.write_logs(tmp_path, run["exp"], ser, run["streams"], run_index=0)
    msgs, schemas, _, _, _ = read_mcap(tmp_path / "log.mcap")
    for topic, rows in msgs.items():
        for _, _, m in rows:
            assert schema_errors(m, schemas[topic]) == [], topic
    n = len(ser["t_s"])
    assert len(msgs["/estimate/fix"]) == n - 1 and len(msgs["/truth/fix"]) == n  # the row without a fix is left out
    assert msgs["/errors/position"][3][2]["north_m"] is None
    assert msgs["/error_states"][7][2]["clock_bias_m"]["sigma"] is None
    res = subprocess.run(
        [*RERUN, "rrd", "verify", str(tmp_path / "log.rrd")], capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0 and _verified(res.stdout + res.stderr) == 1


def test_log_config_section():
    base = ROOT / "configs/paper/base.yaml"
    exp = config.load(base)
    assert (exp.log.mcap, exp.log.rerun, exp.log.rate_hz, exp.log.raw_rate_hz, exp.log.runs) == (
        True,
        True,
        0.2,
        1.0,
        "first",
    )
    with pytest.raises(config.ConfigError, match=r"log\.rate_hz: must not exceed the record rate"):
        config.load(base, ["log.rate_hz=2"])
    with pytest.raises(config.ConfigError, match=r"log\.rate_hz: must not exceed"):
        config.load(base, ["log.rate_hz=1", "metrics.record_interval_s=2"])
    assert config.load(base, ["metrics.record_interval_s=2"]).log.rate_hz == 0.2
    assert config.load(base, ["metrics.record_interval_s=10"]).log.rate_hz == 0.1  # the default follows the record rate
    assert config.load(base, ["log.raw_rate_hz=null"]).log.raw_rate_hz is None  # every raw sample
    with pytest.raises(config.ConfigError, match=r"log\.runs: Input should be 'first', 'all' or 'none'"):
        config.load(base, ["log.runs=some"])
    for bad in ("0", "-1", ".inf", "1.0e+308"):  # absurd rates: refused, not overflowing the decimation
        with pytest.raises(config.ConfigError, match=r"log\.raw_rate_hz:"):
            config.load(base, [f"log.raw_rate_hz={bad}"])
    assert config.load(base, ["log.raw_rate_hz=1.0e+6"]).log.raw_rate_hz == 1e6
    with pytest.raises(config.ConfigError, match=r"log\.mcap:"):
        config.load(base, ["log.mcap=yes please"])
    with pytest.raises(config.ConfigError, match=r"log\.level: unknown key"):
        config.load(base, ["log.level=1"])


# ------------------------------------------------------------------- navbench view (docs/logs.md)


@pytest.fixture(scope="module")
def tiny_rrd(tmp_path_factory):
    """A one-scalar recording written with rerun-sdk: what the viewer tests open."""
    import rerun as rr

    path = tmp_path_factory.mktemp("rrd") / "tiny.rrd"
    rec = rr.RecordingStream("navbench-view-test")
    rec.save(path)
    rec.log("x", rr.Scalars([1.0]))
    rec.flush()
    rec.disconnect()
    return path


class _Popen:
    """subprocess.Popen recording its command and environment; the viewer exits at once."""

    calls = []

    def __init__(self, cmd, env=None, **kw):
        self.calls.append((cmd, env))
        self.returncode = 0

    def poll(self):
        return 0

    def wait(self, timeout=None):
        return 0


def test_view_command(tiny_rrd, tmp_path, monkeypatch):
    monkeypatch.setattr(subprocess, "Popen", _Popen)
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setenv("FORCE_RERUN_ANALYTICS", "1")
    [grpc] = viewer.free_ports(1)
    res = CliRunner().invoke(cli.app, ["view", str(tiny_rrd), "--grpc-port", str(grpc)])
    assert res.exit_code == 0, res.output
    cmd, env = _Popen.calls[-1]
    # the native viewer's server binds 127.0.0.1 (it listened on every interface before), on the
    # port given (a free one otherwise, not Rerun's default 9876)
    assert cmd[-1] == str(tiny_rrd) and "--serve-web" not in cmd
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1" and cmd[cmd.index("--port") + 1] == str(grpc)
    assert env["CI"] == "1" and "FORCE_RERUN_ANALYTICS" not in env  # Rerun's analytics off in the child only
    res = CliRunner().invoke(cli.app, ["view", str(tiny_rrd)])
    assert res.exit_code == 0 and 0 < int(_Popen.calls[-1][0][_Popen.calls[-1][0].index("--port") + 1]) < 65536
    n = len(_Popen.calls)
    for bad, says in (
        (["--port", "0"], "--port: must be 1-65535, got 0"),
        (["--grpc-port", "70000"], "--grpc-port: must be 1-65535, got 70000"),
        (["--web", "--port", "9200", "--grpc-port", "9200"], "--port and --grpc-port: must differ"),
    ):
        res = CliRunner().invoke(cli.app, ["view", str(tiny_rrd), *bad])
        assert res.exit_code == 2 and says in res.output, res.output
    res = CliRunner().invoke(cli.app, ["view", str(tmp_path)])
    assert res.exit_code == 2 and "no Rerun recording" in res.output
    assert len(_Popen.calls) == n, "a refused view started a viewer"


def test_view_without_a_display_says_to_use_web(tiny_rrd, monkeypatch):
    """The native viewer without a display printed winit's raw error; now one line, before any
    viewer starts."""
    monkeypatch.setattr(sys, "platform", "linux")
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(name, raising=False)
    started = []
    monkeypatch.setattr(subprocess, "Popen", lambda *a, **kw: started.append(a))
    res = CliRunner().invoke(cli.app, ["view", str(tiny_rrd)])
    assert res.exit_code == 2 and not started, res.output
    [line] = res.output.strip().splitlines()
    assert "no display" in line and "navbench view RUN --web" in line


def _viewer(args, env, log: Path) -> subprocess.Popen:
    with open(log, "w") as err:
        return subprocess.Popen(
            [sys.executable, "-m", "navbench", "view", *map(str, args)], env=env, stdout=subprocess.DEVNULL, stderr=err
        )


def _stop(procs) -> None:
    """SIGTERM to each navbench view (which kills its viewer), then any process of theirs left killed."""
    kids = []
    for p in procs:
        with contextlib.suppress(psutil.NoSuchProcess):
            kids += psutil.Process(p.pid).children(recursive=True)
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    for k in kids:
        with contextlib.suppress(psutil.NoSuchProcess):
            k.kill()


def test_two_web_viewers_at_once(tiny_rrd, tmp_path):
    """Two `navbench view --web` at once: the second failed on the fixed gRPC port 9876 after
    printing its address. Each now comes up on free ports, prints its address and both ports once
    they accept connections, and runs Rerun with analytics off (its page says so too)."""
    env = {**os.environ, "FORCE_RERUN_ANALYTICS": "1"}
    logs_ = [tmp_path / f"view{i}.log" for i in (0, 1)]
    procs = []
    try:
        for log in logs_:
            procs.append(_viewer([tiny_rrd, "--web"], env, log))
        ports = []
        for proc, log in zip(procs, logs_):
            t0 = time.monotonic()
            while "ports: web viewer" not in log.read_text():
                assert proc.poll() is None, log.read_text()
                assert time.monotonic() - t0 < 60, "the viewer did not come up"
                time.sleep(0.1)
            text = log.read_text()
            m = re.search(r"^ports: web viewer (\d+), gRPC (\d+);", text, re.M)
            assert m and "Traceback" not in text, text
            web, grpc = int(m[1]), int(m[2])
            assert f"serving {tiny_rrd} at {viewer.url(web, grpc)} (Ctrl-C to stop)" in text, text
            assert f"ssh -L {web}:127.0.0.1:{web} -L {grpc}:127.0.0.1:{grpc} HOST" in text
            ports += [web, grpc]
            page = urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=10).read().decode()
            assert '<meta name="rerun-analytics" content="off"' in page
            [rerun] = psutil.Process(proc.pid).children()
            child = rerun.environ()
            assert child["CI"] == "1" and "FORCE_RERUN_ANALYTICS" not in child, child
            assert {
                (c.laddr.ip, c.laddr.port) for c in rerun.net_connections("inet") if c.status == psutil.CONN_LISTEN
            } == {("127.0.0.1", web), ("127.0.0.1", grpc)}
        assert len(set(ports)) == 4, ports
        assert all(p.poll() is None for p in procs), "a viewer stopped"
    finally:
        _stop(procs)


def test_a_taken_port_is_one_line_before_any_viewer_starts(tiny_rrd, tmp_path):
    """A taken --port: Rerun printed its own error after navbench's address, or hung at exit;
    now one line naming the option, exit 2, nothing started."""
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        for args in (["--web", "--port", port], ["--grpc-port", port], ["--web", "--grpc-port", port]):
            proc = _viewer([tiny_rrd, *args], os.environ, tmp_path / "view.log")
            try:
                assert proc.wait(timeout=60) == 2
            finally:
                _stop([proc])
            text = (tmp_path / "view.log").read_text()
            name = args[-2]
            assert text == f"error: {name} {port}: in use on 127.0.0.1 (leave {name} out for a free port)\n", text


def test_a_viewer_that_exits_before_it_is_up_is_one_line(tiny_rrd, monkeypatch):
    """The viewer process ending before its ports accept connections (a port taken between
    navbench choosing it and Rerun binding it): its cause in one line, no address, exit 1."""
    said = (
        "import sys; print('\\x1b[2m2026-12-17T12:00:00Z\\x1b[0m  INFO re_importer: Loading', file=sys.stderr); "
        "print('\\x1b[2m2026-12-17T12:00:01Z\\x1b[0m  WARN rerun::commands::entrypoint: Address already in use "
        "(os error 98)', file=sys.stderr); print('shutting down', file=sys.stderr); sys.exit(1)"
    )
    monkeypatch.setattr(viewer, "command", lambda *a: [sys.executable, "-c", said])
    res = CliRunner().invoke(cli.app, ["view", str(tiny_rrd), "--web"])
    assert res.exit_code == 1 and "serving" not in res.output, res.output
    assert res.output.strip().splitlines()[-1] == (
        "error: the Rerun viewer exited (status 1) before it was up: Address already in use (os error 98)"
    ), res.output
