"""ROS 2 bags (MCAP, cdr messages with ros2msg schemas) in and out (docs/recordings.md, "ROS 2
bags"): `navbench import ros2` reads sensor_msgs/Imu, sensor_msgs/NavSatFix (bdfix),
geometry_msgs/TwistWithCovarianceStamped (dvl) and nav_msgs/Odometry (reference) from the topics a
topic map names into a recording; `navbench export ros2` writes a recording as such a bag and the
topic map that imports it back. Beidou pseudo-ranges have no standard ROS message: not exported."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Optional

import numpy as np
from mcap.exceptions import InvalidMagic, McapError
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from pydantic import Field, ValidationError

from navbench.config import ConfigError, Section
from navbench.config.base import NonNegFloat, PositiveFloat
from navbench.config.files import parse_yaml, validation_message
from navbench.imports import ros2_frames as frames
from navbench.imports import ros2_msgs as msgs
from navbench.imports import write_recording
from navbench.physics import earth
from navbench.recordings import recording
from navbench.sensors.aiding import Table

# the columns of navbench.sensors.bdfix and .dvl (COLUMNS; those modules import JAX)
BDFIX_COLUMNS = ("t_s", "arrival_s", "lat_deg", "lon_deg", "lat_rad", "lon_rad")
DVL_COLUMNS = ("t_s", "arrival_s", "speed_mps", "drift_angle_deg", "v_forward_mps", "v_right_mps", "drift_angle_rad")
TYPES = {"imu": msgs.IMU, "bdfix": msgs.NAVSATFIX, "dvl": msgs.TWIST, "reference": msgs.ODOMETRY}
TOPICS = {"imu": "/imu/data", "bdfix": "/bdfix/fix", "dvl": "/dvl/twist", "reference": "/odom"}  # export's
NS = 10**9
DEG = np.pi / 180.0
SERVICE_COMPASS = 4  # NavSatStatus: Beidou
DIAGONAL_KNOWN = 2  # NavSatFix.position_covariance_type


class Origin(Section):
    """The geodetic origin of the Odometry's world frame (ENU axes, position in m from it)."""

    lat_deg: float = Field(ge=-90.0, le=90.0)
    lon_deg: float = Field(ge=-180.0, le=360.0)
    h_m: float = 0.0


class ImuTopic(Section):
    """The IMU's topic, nominal rate and longest interval that is not a gap (recording.yaml's imu)."""

    topic: str
    rate_hz: PositiveFloat
    max_interval_s: Optional[PositiveFloat] = None


class StreamTopic(Section):
    """An aiding stream's topic and its nominal sampling (default: the median stamp interval and
    the first sample's phase, each to the microsecond)."""

    topic: str
    interval_s: Optional[PositiveFloat] = None
    phase_s: Optional[NonNegFloat] = None


class ReferenceTopic(Section):
    topic: str
    origin: Origin


class TopicMap(Section):
    """The topic map (YAML) of `navbench import ros2 --topics`."""

    imu: ImuTopic
    bdfix: Optional[StreamTopic] = None
    dvl: Optional[StreamTopic] = None
    reference: Optional[ReferenceTopic] = None
    time_origin: str = ""
    provenance: str = ""
    licence: str = ""


def read_map(path: Path) -> TopicMap:
    """The topic map, checked: one ConfigError line naming the file and key."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        return TopicMap.model_validate(parse_yaml(text, str(path)) or {})
    except ValidationError as exc:
        raise ConfigError(f"{path}: {': '.join(validation_message(exc))}") from None


def _seconds(ns: int) -> str:
    return f"{ns // NS}.{ns % NS:09d}"


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


def _decoder(bag: Path, factory: DecoderFactory, schema, channel, name: str, want: str):
    """The decoder of a channel's messages, which must be of the ros2msg type `want`, in cdr."""
    if schema is None or not msgs.same_type(schema.name, want):
        raise ConfigError(
            f"{bag}: topic {channel.topic}: {schema.name if schema else 'no schema'}, not {want} ({name})"
        )
    decoder = factory.decoder_for(channel.message_encoding, schema)
    if decoder is None:
        raise ConfigError(
            f"{bag}: topic {channel.topic}: {channel.message_encoding} messages with a "
            f"{schema.encoding} schema, not cdr with ros2msg"
        )
    return decoder


def _decoded(bag: Path, topics: dict[str, tuple[str, str]]) -> dict[str, list]:
    """{name: decoded messages} of the bag's topics {name: (topic, type)}, in log-time order; a bag
    that cannot be read is one ConfigError line."""
    by_topic = {topic: name for name, (topic, _) in topics.items()}
    got, decoders, factory = {name: [] for name in topics}, {}, DecoderFactory()
    try:
        with open(bag, "rb") as fh:
            for schema, channel, message in make_reader(fh).iter_messages(topics=list(by_topic)):
                name = by_topic[channel.topic]
                if channel.id not in decoders:
                    decoders[channel.id] = _decoder(bag, factory, schema, channel, name, topics[name][1])
                try:
                    got[name].append(decoders[channel.id](message.data))
                except Exception as exc:  # the decoder's errors on bad bytes are of many kinds
                    raise ConfigError(
                        f"{bag}: topic {channel.topic}, message {len(got[name]) + 1}: cannot decode "
                        f"as {schema.name} ({exc})"
                    ) from None
    except ConfigError:
        raise
    except OSError as exc:
        raise ConfigError(f"{bag}: cannot read ({exc.strerror or exc})") from None
    except InvalidMagic:
        raise ConfigError(f"{bag}: not an MCAP file (it does not start with the MCAP magic bytes)") from None
    except (McapError, struct.error, EOFError, ValueError, KeyError, IndexError) as exc:
        raise ConfigError(
            f"{bag}: not a readable MCAP file (damaged or cut short: {type(exc).__name__}: {exc})"
        ) from None
    return got


def _stamps(bag: Path, topic: str, name: str, found: list) -> np.ndarray:
    """The header stamps (ns) of a topic's messages, which must be there and increase."""
    if not found:
        raise ConfigError(f"{bag}: topic {topic}: not in the bag (or no messages), mapped as {name}")
    ns = np.array([_stamp_ns(m) for m in found], dtype=np.int64)
    back = np.diff(ns) <= 0
    if back.any():
        k = int(np.argmax(back))
        raise ConfigError(
            f"{bag}: topic {topic}, message {k + 2}: stamp {_seconds(int(ns[k + 1]))} s is not after "
            f"the one before ({_seconds(int(ns[k]))} s): stamps must increase"
        )
    return ns


def _read_bag(bag: Path, topics: dict[str, tuple[str, str]]) -> dict[str, tuple[np.ndarray, list]]:
    """{name: (header stamps in ns, decoded messages)} of the bag's topics {name: (topic, type)},
    in log-time order; the stamps checked to increase."""
    return {name: (_stamps(bag, topics[name][0], name, found), found) for name, found in _decoded(bag, topics).items()}


def _vec(items, path: str) -> np.ndarray:
    """The x, y, z (N, 3) of the field at `path` (a.b.c) of each message."""

    def field(msg):
        for part in path.split("."):
            msg = getattr(msg, part)
        return msg

    return np.array([[getattr(v, a) for a in "xyz"] for v in map(field, items)], dtype=float).reshape(-1, 3)


def _time_origin(bag: Path, tmap: TopicMap, data) -> tuple[int, int]:
    """(t = 0 in ns, the first IMU message kept): the reference's first stamp where the first IMU
    message after it is within one IMU interval (a recording's rule for its first sample), else
    one IMU interval before that message; without a reference, one interval before the first."""
    ns, dt_ns = data["imu"][0], round(NS / tmap.imu.rate_hz)
    if "reference" not in data:
        return int(ns[0] - dt_ns), 0
    start = int(data["reference"][0][0])
    first = int(np.searchsorted(ns, start, side="right"))
    if first == len(ns):
        raise ConfigError(f"{bag}: topic {tmap.reference.topic}: starts after the last IMU message")
    within = ns[first] - start <= dt_ns + round(recording.TIME_TOLERANCE_S * NS)
    return (start if within else int(ns[first] - dt_ns)), first


def _imu(bag: Path, tmap: TopicMap, ns, found, origin: int, first: int) -> tuple[Table, dict]:
    """imu.csv (rates in FLU axes) from message `first` on, and the noise its covariances state."""
    ns, found = ns[first:], found[first:]
    t = (ns - origin) / NS  # the first by 1 / rate_hz: its interval starts by t = 0
    longest = tmap.imu.max_interval_s or recording.MAX_INTERVAL_SAMPLES / tmap.imu.rate_hz
    step = recording.intervals(t, tmap.imu.rate_hz)
    if (step > longest + recording.TIME_TOLERANCE_S).any():
        i = int(np.argmax(step > longest + recording.TIME_TOLERANCE_S))
        raise ConfigError(
            f"{bag}: topic {tmap.imu.topic}, message {first + i + 1}: a gap of {step[i]:.6g} s "
            f"before it (longer than imu.max_interval_s, {longest:g} s)"
        )
    omega, force = _vec(found, "angular_velocity"), _vec(found, "linear_acceleration")
    noise = {}
    for key, field, per_s in (
        ("arw_deg_per_sqrt_h", "angular_velocity_covariance", 60.0 / DEG),
        ("vrw_g0_per_sqrt_hz", "linear_acceleration_covariance", 1.0 / earth.G0_MPS2),
    ):
        var = np.asarray(getattr(found[0], field), dtype=float)[[4, 0, 8]]  # FLU y, x, z: RFU x, y, z
        if var.min() >= 0 and np.isfinite(var).all():  # orientation-style -1: not given
            noise[key] = (np.sqrt(var / tmap.imu.rate_hz) * per_s).tolist()
    columns = ("t_s", *(f"omega_{a}_radps" for a in "xyz"), *(f"f_{a}_mps2" for a in "xyz"))
    return Table(columns, np.column_stack([t, omega, force])), noise


def _sampling(bag: Path, name: str, cfg: StreamTopic, ns, origin: int) -> dict:
    """A stream's interval_s, phase_s (the map's, or from its stamps ns at or after the origin), latency_s 0."""
    if len(ns) == 0:
        raise ConfigError(f"{bag}: topic {cfg.topic}: no message at or after the time origin ({_seconds(origin)} s)")
    if cfg.interval_s is None and len(ns) < 2:
        raise ConfigError(f"{bag}: topic {cfg.topic}: one message only: give {name}.interval_s in the topic map")
    interval = cfg.interval_s or round(float(np.median(np.diff(ns))) / NS, 6)
    phase = cfg.phase_s if cfg.phase_s is not None else round((int(ns[0] - origin) % round(interval * NS)) / NS, 6)
    return {"interval_s": interval, "phase_s": phase, "latency_s": 0.0}


def _bdfix(ns, found, origin: int) -> tuple[Table, dict]:
    keep = np.array([m.status.status >= 0 for m in found]) & (ns >= origin)  # STATUS_NO_FIX left out
    fixes = [m for m, k in zip(found, keep) if k]
    t = (ns[keep] - origin) / NS
    lat, lon = (np.array([getattr(m, a) for m in fixes], dtype=float) for a in ("latitude", "longitude"))
    known = [m.position_covariance for m in fixes if m.position_covariance_type > 0]
    var = (known[0][0] + known[0][4]) / 2 if known else 0.0  # the first stated fix's East and North variances
    noise = {"noise_m": float(np.sqrt(var))} if 0 < var < np.inf else {}
    return Table(BDFIX_COLUMNS, np.column_stack([t, t, lat, lon, np.deg2rad(lat), np.deg2rad(lon)])), noise


def _dvl(ns, found, origin: int) -> tuple[Table, dict]:
    keep = ns >= origin
    v = _vec([m for m, k in zip(found, keep) if k], "twist.twist.linear")
    t = (ns[keep] - origin) / NS
    speed, angle = frames.dvl_speed_drift(v)
    var = found[0].twist.covariance[0]  # the first message's, along x
    noise = {"speed_noise_mps": float(np.sqrt(var))} if 0 < var < np.inf else {}
    return Table(DVL_COLUMNS, np.column_stack([t, t, speed, np.rad2deg(angle), v[:, 0], -v[:, 1], angle])), noise


def plane_of(origin: Origin) -> frames.TangentPlane:
    return frames.TangentPlane(np.deg2rad(origin.lat_deg), np.deg2rad(origin.lon_deg), origin.h_m)


def _reference(bag: Path, cfg: ReferenceTopic, ns, found, origin: int) -> Table:
    """reference.csv from Odometry messages (position from the origin, orientation and the body
    twist in its ENU axes), the first row at t = 0 (interpolated between the messages about it)."""
    q = np.array(
        [
            [m.pose.pose.orientation.x, m.pose.pose.orientation.y, m.pose.pose.orientation.z, m.pose.pose.orientation.w]
            for m in found
        ]
    )
    bad = np.abs(np.linalg.norm(q, axis=1) - 1.0) > 1e-3
    if bad.any():
        k = int(np.argmax(bad))
        raise ConfigError(
            f"{bag}: topic {cfg.topic}, message {k + 1}: pose.orientation is not a unit quaternion "
            f"(norm {np.linalg.norm(q[k]):.6g})"
        )
    plane = plane_of(cfg.origin)
    lat, lon, h = plane.to_geodetic(_vec(found, "pose.pose.position"))
    c = frames.rotation(q)
    v_n = np.einsum("nji,njk,nk->ni", plane.level_to_plane(lat, lon), c, _vec(found, "twist.twist.linear"))
    pitch, roll, heading = frames.attitude_of(plane, lat, lon, c)
    data = np.column_stack([(ns - origin) / NS, lat, lon, h, v_n, pitch, roll, heading])
    k = int(np.searchsorted(data[:, 0], 0.0))
    if k == len(data):
        raise ConfigError(f"{bag}: topic {cfg.topic}: ends before the time origin ({_seconds(origin)} s)")
    if data[k, 0] != 0.0:  # interpolated at t = 0 (the heading unwrapped)
        a, b = data[k - 1].copy(), data[k]
        a[9] = b[9] + np.mod(a[9] - b[9] + np.pi, 2 * np.pi) - np.pi
        w = -a[0] / (b[0] - a[0])
        data[k - 1] = a + w * (b - a)
        data[k - 1, 0], data[k - 1, 9] = 0.0, np.mod(data[k - 1, 9], 2 * np.pi)
        k -= 1
    return Table(recording.REFERENCE_COLUMNS, data[k:])


def import_bag(bag: Path, topic_map: Path, out: Path) -> list[Path]:
    """Convert a ROS 2 bag into the recording folder `out` (new or empty; written whole or not at
    all): the paths written. A bad bag or map is one ConfigError line naming the file."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError(f"--out {out}: exists and is not an empty folder")
    tmap = read_map(topic_map)
    topics = {name: (getattr(tmap, name).topic, TYPES[name]) for name in TYPES if getattr(tmap, name) is not None}
    for name, (topic, _) in topics.items():
        other = next(n for n, (t, _) in topics.items() if t == topic)
        if other != name:
            raise ConfigError(f"{topic_map}: {name}.topic: {topic} is also {other}'s topic")
    data = _read_bag(bag, topics)
    origin, first = _time_origin(bag, tmap, data)
    imu, imu_noise = _imu(bag, tmap, *data["imu"], origin, first)
    tables, streams = {recording.IMU: imu}, {}
    for name, convert in (("bdfix", _bdfix), ("dvl", _dvl)):
        if name in data:
            tables[name], noise = convert(*data[name], origin)
            streams[name] = _sampling(
                bag, name, getattr(tmap, name), data[name][0][data[name][0] >= origin], origin
            ) | {"noise": noise}
    if "reference" in data:
        tables[recording.REFERENCE] = _reference(bag, tmap.reference, *data["reference"], origin)
    meta = {
        "format": recording.FORMAT,
        "time_origin": f"t_s = 0 s at ROS time {_seconds(origin)} s"
        + (f" ({tmap.time_origin})" if tmap.time_origin else ""),
        "provenance": f"navbench import ros2 {bag}" + (f": {tmap.provenance}" if tmap.provenance else ""),
        "licence": tmap.licence,
        "lever_arms_m": {"gnss": [0.0, 0.0, 0.0], "dvl": [0.0, 0.0, 0.0]},
        "imu": {"rate_hz": tmap.imu.rate_hz, "axes": "FLU", "quantity": "rates", "noise": imu_noise}
        | ({"max_interval_s": tmap.imu.max_interval_s} if tmap.imu.max_interval_s else {}),
        "streams": streams,
    }
    return write_recording(bag, out, meta, tables)
