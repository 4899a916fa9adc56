"""recording.yaml (docs/recordings.md): its schema (Meta: the IMU, each stream, the lever arms),
read and checked (one ConfigError line naming the file and the key). JAX-free."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Optional

import numpy as np
from pydantic import Field, ValidationError

from navbench.config import SENSOR_SECTIONS, ConfigError, Experiment, Section, validation_message
from navbench.config.base import KeyedError, NonNegFloat, PositiveFloat, Vec3
from navbench.config.files import parse_yaml

META = "recording.yaml"
FORMAT = "navbench-recording-1"
IMU_COLUMNS = {"increments": ("dtheta_{}_rad", "dv_{}_mps"), "rates": ("omega_{}_radps", "f_{}_mps2")}
AXES = {
    "RFU": np.eye(3),
    "FRD": np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]]),
    "FLU": np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]),
}  # RFU body axes = AXES[name] @ the IMU's axes
# the stated noise a recording may carry, by config section (the keys the replayed run takes where its config
# does not set them)
NOISE_KEYS = {
    "imu": ("arw_deg_per_sqrt_h", "vrw_g0_per_sqrt_hz"),
    "beidou": ("pseudorange_noise_m", "pseudorange_rate_noise_mps"),
    "dvl": ("speed_noise_mps", "drift_angle_noise_deg"),
    "bdfix": ("noise_m",),
}


class ImuMeta(Section):
    """The IMU of a recording: its nominal rate, the longest interval between samples that is not
    a gap (default 2.5 / rate_hz), axes (or a mounting rotation), increments or rates, noise."""

    rate_hz: PositiveFloat
    max_interval_s: Optional[PositiveFloat] = None
    axes: Literal[tuple(AXES)] = "RFU"
    mounting_rotation: Optional[Annotated[list[Vec3], Field(min_length=3, max_length=3)]] = None
    quantity: Literal[tuple(IMU_COLUMNS)] = "increments"
    noise: dict[str, Any] = {}


class StreamMeta(Section):
    """An aiding stream's nominal sampling (its rows are the samples), its clock's offset from the
    IMU's, its stated noise, and for Beidou the satellites its pseudo-ranges are of."""

    interval_s: PositiveFloat
    phase_s: NonNegFloat = 0.0
    latency_s: NonNegFloat = 0.0
    clock_offset_s: float = 0.0  # the stream's time stamps minus the IMU's clock
    noise: dict[str, Any] = {}
    satellites: Optional[list[dict[str, Any]]] = None


class Meta(Section):
    """recording.yaml."""

    format: Literal[FORMAT]
    time_origin: str
    provenance: str = ""
    licence: str = ""
    lever_arms_m: dict[Literal["gnss", "dvl"], Vec3] = {}
    imu: ImuMeta
    streams: dict[str, StreamMeta] = {}


def _check_meta(meta: Meta) -> None:
    r = meta.imu.mounting_rotation
    if r is not None and not (np.allclose(np.array(r) @ np.array(r).T, np.eye(3), atol=1e-9) and np.linalg.det(r) > 0):
        raise KeyedError("imu.mounting_rotation", f"must be a rotation matrix (orthonormal, determinant +1), got {r}")
    sections = {
        "imu": Experiment.model_fields["imu"].annotation,
        **{s: Experiment.model_fields[s].annotation for s in SENSOR_SECTIONS.values()},
    }
    for name, noise in [("imu", meta.imu.noise)] + [(s, m.noise) for s, m in meta.streams.items()]:
        if name not in sections:
            raise KeyedError(
                f"streams.{name}", f"no such aiding sensor section (one of {', '.join(SENSOR_SECTIONS.values())})"
            )
        for key in noise:
            if key not in NOISE_KEYS.get(name, ()):
                raise KeyedError(
                    f"{'imu' if name == 'imu' else 'streams.' + name}.noise.{key}",
                    f"not a stated noise of {name} ({', '.join(NOISE_KEYS.get(name, ())) or 'none'})",
                )


def read_meta(folder: Path) -> Meta:
    """recording.yaml of a recording folder, checked (one ConfigError line naming the file and key)."""
    path = Path(folder) / META
    if not Path(folder).is_dir():
        raise ConfigError(f"{folder}: recording: not a folder")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        meta = Meta.model_validate(parse_yaml(text, str(path)) or {})
        _check_meta(meta)
    except ValidationError as exc:
        raise ConfigError(f"{path}: {': '.join(validation_message(exc))}") from None
    except KeyedError as exc:
        raise ConfigError(f"{path}: {exc.key}: {exc.msg}") from None
    return meta
