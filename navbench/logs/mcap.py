"""A run as MCAP (Foxglove): JSON messages, each topic with its JSON schema (mcap_schemas), zstd chunks.

Numbers are written with the precision they carry (docs/logs.md, Size and cost): DIGITS
significant digits, latitude/longitude to 1e-9 deg (0.1 mm), pseudo-ranges to 1 mm, times to
1 ns. Every index is written (message indexes, chunk indexes, statistics): the indexed reader of
@mcap/core, which the Foxglove app uses, refuses chunks without message indexes.

Topics (docs/logs.md):
  /truth/fix, /estimate/fix   foxglove.LocationFix (Foxglove's map panel), series at log.rate_hz
  /errors/position            navbench.PositionErrors: N/E/position errors and 3-sigma bounds, NEES
  /error_states               navbench.ErrorStates: every error state, estimate beside truth
  /beidou/raw, /dvl/raw, ...  each of the row's aiding sensors' raw measurements (its log_topic,
                              navbench.sensors.aiding; already decimated to log.raw_rate_hz)
Message log_time is the simulation time in ns (a measurement's arrival time; publish_time its
sample time); messages are written in log_time order. A metadata record "navbench" holds the
resolved config YAML, the seed and the run index. Non-finite values are written as null.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, IndexType, Writer

from navbench import config, store
from navbench.config import Experiment
from navbench.logs.mcap_schemas import (
    LOCATION_FIX,
    POSITION_ERROR_KEYS,
    POSITION_ERRORS,
    error_states_schema,
    raw_schema,
)
from navbench.models.error_state import STATE_NAMES
from navbench.sensors import registry
from navbench.sensors.aiding import LogTopic, Samples
from navbench.sensors.simulation import Streams

PROFILE = ""  # no ROS profile: plain JSON channels
METADATA_NAME = "navbench"
DIGITS = 6  # significant digits of a number: relative rounding error at most 5e-6
NUM, LAT_LON, RANGE, TIME = f"%.{DIGITS}g", "%.9f", "%.3f", "%.13g"  # 1e-9 deg = 0.1 mm, 1 mm, 1 ns to 10^4 s
PRECISION = {"num": NUM, "lat_lon": LAT_LON, "range": RANGE, "time": TIME}  # of a raw topic's fields (LogTopic)

CHUNK_BYTES = 1 << 20  # uncompressed bytes per chunk (larger ones measured no smaller)
INDEXES = IndexType.ALL  # MessageIndex records too (16 B a message): @mcap/core's McapIndexedReader needs them


def _ns(t_s: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)


def _dumps(obj) -> bytes:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


def _json_numbers(a, fmt: str = NUM) -> list[str]:
    """The JSON text of each value of a 1-D array, printed with fmt (%-style), null where the
    value is not finite."""
    a = np.asarray(a, dtype=np.float64)
    out = [fmt % v for v in a.tolist()]
    if not np.isfinite(a).all():
        for i in np.flatnonzero(~np.isfinite(a)).tolist():
            out[i] = "null"
    return out


def _json_arrays(a, fmt: str = NUM) -> list[str]:
    """The JSON array text of each row of a 2-D array (null where not finite)."""
    a = np.asarray(a, dtype=np.float64)
    cols = [_json_numbers(a[:, j], fmt) for j in range(a.shape[1])]
    return ["[" + ",".join(row) + "]" for row in zip(*cols)]


def _render(fields: list[tuple[str, list[str]]], ns: np.ndarray) -> list[bytes]:
    """Messages {"timestamp": {"sec", "nsec"}, field: value, ...} from columns of JSON texts;
    a field name with dots ("clock_bias_m.estimate") goes into nested objects. One %-template
    per topic: json.dumps of every message costs ~10 times as much."""
    tmpl, path = ['{"timestamp":{"sec":%s,"nsec":%s}'], []
    for name, _ in fields:
        parts = name.split(".")
        common = 0
        while common < min(len(path), len(parts) - 1) and path[common] == parts[common]:
            common += 1
        tmpl.append("}" * (len(path) - common))
        path = path[:common]
        for p in parts[common:-1]:
            tmpl.append(f',"{p}":{{')
            path.append(p)
        tmpl.append(f',"{parts[-1]}":%s')
    tmpl.append("}" * len(path) + "}")
    tmpl = "".join(tmpl).replace("{,", "{")
    ns = np.asarray(ns, dtype=np.int64)
    sec, nsec = (ns // 1_000_000_000).tolist(), (ns % 1_000_000_000).tolist()
    return [(tmpl % row).encode() for row in zip(sec, nsec, *(col for _, col in fields))]


def _const(text: str, n: int) -> list[str]:
    return [text] * n


def _fixes(ser: dict, who: str, height_m: float, color: dict) -> tuple[np.ndarray, list[bytes]]:
    """LocationFix messages of the truth or the estimate; rows with a non-finite fix are left out."""
    lat, lon = ser[f"{who}_lat_deg"], ser[f"{who}_lon_deg"]
    heading = np.deg2rad(np.asarray(ser[f"{who}_heading_deg"], dtype=np.float64))
    vE, vN = ser[f"{who}_vE_mps"], ser[f"{who}_vN_mps"]
    if who == "est":
        var_e, var_n = ser["east_sigma_m"] ** 2, ser["north_sigma_m"] ** 2
        cov_type = 2  # DIAGONAL_KNOWN
    else:
        var_e = var_n = np.zeros_like(lat)
        cov_type = 0  # UNKNOWN
    cols = np.column_stack([lat, lon, heading, vE, vN, var_e, var_n])
    keep = np.isfinite(cols).all(axis=1)
    ns, cols = _ns(ser["t_s"])[keep], cols[keep]
    n = len(ns)
    z = np.zeros(n)
    cov = _json_arrays(np.column_stack([cols[:, 5], z, z, z, cols[:, 6], z, z, z, z]))
    fields = [
        ("frame_id", _const(json.dumps("truth" if who == "truth" else "estimate"), n)),
        ("latitude", _json_numbers(cols[:, 0], LAT_LON)),
        ("longitude", _json_numbers(cols[:, 1], LAT_LON)),
        ("altitude", _const(repr(float(height_m)), n)),
        ("position_covariance", cov),
        ("position_covariance_type", _const(str(cov_type), n)),
        ("heading", _json_numbers(cols[:, 2])),
        ("velocity.x", _json_numbers(cols[:, 3])),
        ("velocity.y", _json_numbers(cols[:, 4])),
        ("velocity.z", _const("0.0", n)),
        ("color", _const(json.dumps(color, separators=(",", ":")), n)),
    ]
    return ns, _render(fields, ns)


def _position_errors(ser: dict) -> list[bytes]:
    sn, se = ser["north_sigma_m"], ser["east_sigma_m"]
    cols = {
        "north_m": ser["north_error_m"],
        "east_m": ser["east_error_m"],
        "position_m": ser["position_error_m"],
        "north_3sigma_m": 3.0 * sn,
        "east_3sigma_m": 3.0 * se,
        "position_3sigma_m": 3.0 * np.hypot(sn, se),
        "nees": ser["nees"],
    }
    fields = [("t_s", _json_numbers(ser["t_s"], TIME))] + [(k, _json_numbers(cols[k])) for k in POSITION_ERROR_KEYS]
    return _render(fields, _ns(ser["t_s"]))


def _error_states(ser: dict) -> list[bytes]:
    fields = [("t_s", _json_numbers(ser["t_s"], TIME))]
    for name in STATE_NAMES:
        for field, key in (("estimate", f"est_{name}"), ("sigma", f"sigma_{name}"), ("truth", f"true_{name}")):
            if key in ser:
                fields.append((f"{name}.{field}", _json_numbers(ser[key])))
    return _render(fields, _ns(ser["t_s"]))


def _raw(samples: Samples, raw: LogTopic) -> list[bytes]:
    n = len(samples.t_s)
    fields = [("t_s", _json_numbers(samples.t_s, TIME)), ("arrival_s", _json_numbers(samples.arrival_s, TIME))]
    for name, values, *precision in raw.fields:
        fmt = PRECISION[precision[0] if precision else "num"]
        if isinstance(values, tuple):
            fields.append((name, _const(json.dumps(list(values)), n)))
        else:
            fields.append((name, (_json_arrays if np.ndim(values) == 2 else _json_numbers)(values, fmt)))
    return _render(fields, _ns(samples.t_s))


def topics(exp: Experiment, ser: dict, streams: Streams) -> dict[str, tuple[dict, np.ndarray, np.ndarray, list[bytes]]]:
    """Every topic as (schema, log_time ns, publish_time ns, encoded messages); ser already decimated."""
    out = {}
    height = float(exp.trajectory.height_m) if exp.recording is None else 0.0  # a replay: height is item 3 of issue 21
    for topic, who, color in (
        ("/truth/fix", "truth", {"r": 0.1, "g": 0.7, "b": 0.2, "a": 1.0}),
        ("/estimate/fix", "est", {"r": 0.9, "g": 0.2, "b": 0.1, "a": 1.0}),
    ):
        ns, msgs = _fixes(ser, who, height, color)
        out[topic] = (LOCATION_FIX, ns, ns, msgs)
    ns = _ns(ser["t_s"])
    out["/errors/position"] = (POSITION_ERRORS, ns, ns, _position_errors(ser))
    truth_names = {n for n in STATE_NAMES if f"true_{n}" in ser}
    out["/error_states"] = (error_states_schema(truth_names), ns, ns, _error_states(ser))
    for sensor in registry.registered(exp):  # the row's sensors, in the registry's order
        if sensor.key not in exp.sensors:  # (a replay's streams hold the row's sensors only)
            continue
        record = streams.aiding[sensor.key]
        samples = sensor.samples(record)
        if len(samples.t_s):
            raw = sensor.log_topic(record)
            out[raw.topic] = (raw_schema(raw), _ns(samples.arrival_s), _ns(samples.t_s), _raw(samples, raw))
    return out


def metadata(exp: Experiment, run_index: int | None) -> dict[str, str]:
    """The "navbench" metadata record (MCAP metadata values are strings)."""
    return {
        "config_yaml": config.dump(exp),
        "experiment": exp.name,
        "row": exp.row,
        "seed": str(exp.seed),
        "run_index": "" if run_index is None else str(run_index),
    }


def write(path: Path, exp: Experiment, ser: dict, streams: Streams, run_index: int | None = None) -> Path:
    """Write the MCAP of one run (ser: the series already decimated to log.rate_hz), atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tops = topics(exp, ser, streams)
    with store.atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            w = Writer(
                fh, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD, index_types=INDEXES, enable_data_crcs=True
            )
            w.start(profile=PROFILE, library="navbench")
            chan_ids, times, pubs, chans, datas = [], [], [], [], []
            for topic, (schema, log_ns, pub_ns, msgs) in tops.items():
                sid = w.register_schema(name=schema["title"], encoding="jsonschema", data=_dumps(schema))
                cid = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
                chan_ids.append(cid)
                times.append(log_ns)
                pubs.append(pub_ns)
                chans.append(np.full(len(msgs), cid, dtype=np.int64))
                datas.extend(msgs)
            log_ns, pub_ns, chan = (np.concatenate(a) if a else np.zeros(0, np.int64) for a in (times, pubs, chans))
            order = np.lexsort((chan, log_ns))  # log_time order, ties by channel
            seq = {cid: 0 for cid in chan_ids}
            for i in order.tolist():
                c = int(chan[i])
                w.add_message(
                    channel_id=c, log_time=int(log_ns[i]), publish_time=int(pub_ns[i]), data=datas[i], sequence=seq[c]
                )
                seq[c] += 1
            w.add_metadata(METADATA_NAME, metadata(exp, run_index))
            w.finish()
    return path
