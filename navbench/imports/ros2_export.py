"""`navbench export ros2`: a recording written as a ROS 2 bag (MCAP: the ros2msg schemas of
navbench.imports.ros2_msgs, cdr messages) and the topic map that imports it back (docs/recordings.md,
"ROS 2 bags"): IMU rates in FLU axes, the Beidou fixes, the DVL as a body velocity, the reference as
Odometry in the ENU tangent plane at its first position. What no standard message carries (Beidou
pseudo-ranges, the reference's true error states, latencies) is left out, each with a note."""

from __future__ import annotations

import heapq
from pathlib import Path

import numpy as np
import yaml
from mcap_ros2.writer import Writer

from navbench import store
from navbench.imports import ros2_frames as frames
from navbench.imports import ros2_msgs as msgs
from navbench.imports.ros2 import DEG, DIAGONAL_KNOWN, NS, SERVICE_COMPASS, TOPICS, TYPES, Origin, plane_of
from navbench.physics import earth
from navbench.recordings import recording, recording_meta
from navbench.sensors.aiding import column

BODY, WORLD = "base_link", "odom"  # the frame ids (REP-105)
ZERO3 = {"x": 0.0, "y": 0.0, "z": 0.0}


def _header(ns: int, frame: str) -> dict:
    return {"stamp": {"sec": ns // NS, "nanosec": ns % NS}, "frame_id": frame}


def _xyz(v) -> dict:
    return {"x": v[0], "y": v[1], "z": v[2]}


def _diag(values) -> list[float]:
    n = len(values)
    return [float(values[i // n]) if i % (n + 1) == 0 else 0.0 for i in range(n * n)]


def _imu(rec: recording.Recording, stamps):
    """The IMU's Imu messages: rates in FLU axes (an irregular IMU's increments over their own
    intervals), the stated noise as covariances (no orientation)."""
    imu, table = rec.meta.imu, rec.tables[recording.IMU]
    axes = np.asarray(imu.mounting_rotation if imu.mounting_rotation is not None else recording_meta.AXES[imu.axes])
    t = column(table, "t_s")
    scale = (
        1.0
        if imu.quantity == "rates"
        else (imu.rate_hz if recording.regular(t, imu.rate_hz) else 1.0 / recording.intervals(t, imu.rate_hz)[:, None])
    )
    rot, force = (
        (np.column_stack([column(table, q.format(a)) for a in "xyz"]) * scale) @ axes.T @ frames.FLU
        for q in recording_meta.IMU_COLUMNS[imu.quantity]
    )
    cov = {}
    for key, field, per_s in (
        ("arw_deg_per_sqrt_h", "angular_velocity_covariance", DEG / 60.0),
        ("vrw_g0_per_sqrt_hz", "linear_acceleration_covariance", earth.G0_MPS2),
    ):
        sigma = np.asarray(imu.noise[key]) * per_s if key in imu.noise else None  # RFU axes
        cov[field] = [-1.0] + [0.0] * 8 if sigma is None else _diag((sigma[[1, 0, 2]] ** 2 * imu.rate_hz).tolist())
    for ns, w, f in zip(stamps(t), rot.tolist(), force.tolist()):
        yield (
            ns,
            {
                "header": _header(ns, BODY),
                "orientation": {**ZERO3, "w": 1.0},
                "orientation_covariance": [-1.0] + [0.0] * 8,
                "angular_velocity": _xyz(w),
                "linear_acceleration": _xyz(f),
                **cov,
            },
        )


def _bdfix(rec: recording.Recording, stamps):
    """NavSatFix messages (altitude unknown: NaN, its variance infinite)."""
    table, noise = rec.tables["bdfix"], rec.meta.streams["bdfix"].noise
    cov = _diag([noise["noise_m"] ** 2] * 2 + [np.inf]) if "noise_m" in noise else [0.0] * 9
    for ns, lat, lon in zip(
        stamps(column(table, "t_s")), *(np.rad2deg(column(table, c)).tolist() for c in ("lat_rad", "lon_rad"))
    ):
        yield (
            ns,
            {
                "header": _header(ns, BODY),
                "status": {"status": 0, "service": SERVICE_COMPASS},
                "latitude": lat,
                "longitude": lon,
                "altitude": float("nan"),
                "position_covariance": cov,
                "position_covariance_type": DIAGONAL_KNOWN if "noise_m" in noise else 0,
            },
        )


def _dvl(rec: recording.Recording, stamps):
    """TwistWithCovarianceStamped messages: the level-frame velocity along and across the heading
    (ros2_frames.dvl_twist); the stated speed noise as the x and y variances."""
    table, noise = rec.tables["dvl"], rec.meta.streams["dvl"].noise
    v = frames.dvl_twist(column(table, "speed_mps"), column(table, "drift_angle_rad"))
    var = noise.get("speed_noise_mps", 0.0) ** 2
    cov = _diag([var, var] + [0.0] * 4)
    for ns, lin in zip(stamps(column(table, "t_s")), v.tolist()):
        yield (
            ns,
            {
                "header": _header(ns, BODY),
                "twist": {"twist": {"linear": _xyz(lin), "angular": ZERO3}, "covariance": cov},
            },
        )


def _reference(rec: recording.Recording, stamps, origin: Origin):
    """Odometry messages: position and orientation in the tangent plane at `origin`, the velocity
    in the body's FLU axes (the angular velocity is not recorded: zero)."""
    t, lat, lon, h, ve, vn, vu, pitch, roll, heading = (
        column(rec.tables[recording.REFERENCE], c) for c in recording.REFERENCE_COLUMNS
    )
    plane = plane_of(origin)
    c = frames.body_to_plane(plane, lat, lon, pitch, roll, heading)
    v_flu = np.einsum("nji,njk,nk->ni", c, plane.level_to_plane(lat, lon), np.column_stack([ve, vn, vu]))
    zero = [0.0] * 36
    for ns, p, q, v in zip(
        stamps(t), plane.to_enu(lat, lon, h).tolist(), frames.quaternion(c).tolist(), v_flu.tolist()
    ):
        yield (
            ns,
            {
                "header": _header(ns, WORLD),
                "child_frame_id": BODY,
                "pose": {"pose": {"position": _xyz(p), "orientation": dict(zip("xyzw", q))}, "covariance": zero},
                "twist": {"twist": {"linear": _xyz(v), "angular": ZERO3}, "covariance": zero},
            },
        )


def _tagged(name: str, messages):
    for ns, message in messages:
        yield ns, name, message


def export(folder: Path, out: Path, time_origin_s: int) -> tuple[list[Path], list[str]]:
    """Write the recording `folder` as the bag `out` and its topic map (out with .topics.yaml),
    the ROS time time_origin_s (s) at t_s = 0: the paths written and a note on each thing left out."""
    rec = recording.read(folder)

    def stamps(t):  # the ns stamps of times t_s
        return (time_origin_s * NS + np.rint(np.asarray(t) * NS).astype(np.int64)).tolist()

    tmap = {
        "imu": {"topic": TOPICS["imu"], "rate_hz": rec.meta.imu.rate_hz}
        | ({"max_interval_s": rec.meta.imu.max_interval_s} if rec.meta.imu.max_interval_s else {})
    }
    streams = {"imu": _imu(rec, stamps)}
    notes = [
        f"{name}.csv left out: "
        + ("Beidou pseudo-ranges have no standard ROS 2 message" if name == "beidou" else "no ROS 2 message for it")
        for name in rec.meta.streams
        if name not in TYPES
    ]
    for name, make in (("bdfix", _bdfix), ("dvl", _dvl)):
        if name in rec.meta.streams:
            s = rec.meta.streams[name]
            tmap[name] = {"topic": TOPICS[name], "interval_s": s.interval_s, "phase_s": s.phase_s}
            streams[name] = make(rec, stamps)
            if s.latency_s or (column(rec.tables[name], "arrival_s") != column(rec.tables[name], "t_s")).any():
                notes.append(f"{name}.csv: arrival_s left out (a ROS message has its sample stamp only)")
    if recording.REFERENCE in rec.tables:
        ref = rec.tables[recording.REFERENCE]
        origin = Origin(
            lat_deg=float(np.rad2deg(column(ref, "lat_rad")[0])),
            lon_deg=float(np.rad2deg(column(ref, "lon_rad")[0])),
            h_m=float(column(ref, "h_m")[0]),
        )
        tmap["reference"] = {"topic": TOPICS["reference"], "origin": origin.model_dump()}
        streams["reference"] = _reference(rec, stamps, origin)
        if any(c.startswith("true_") for c in ref.columns):
            notes.append("reference.csv: the true error states (true_*) left out (no ROS message carries them)")
    tmap |= {"time_origin": rec.meta.time_origin, "provenance": rec.meta.provenance, "licence": rec.meta.licence}
    with store.atomic_path(Path(out)) as tmp, open(tmp, "wb") as fh:
        writer = Writer(fh)
        schemas = {name: writer.register_msgdef(TYPES[name], msgs.SCHEMAS[TYPES[name]]) for name in streams}
        for ns, name, message in heapq.merge(*(_tagged(n, g) for n, g in streams.items()), key=lambda m: m[0]):
            writer.write_message(TOPICS[name], schemas[name], message, log_time=ns, publish_time=ns)
        writer.finish()
    map_path = Path(out).with_name(Path(out).stem + ".topics.yaml")
    store.atomic_write_bytes(map_path, yaml.safe_dump(tmap, sort_keys=False).encode())
    return [Path(out), map_path], notes
