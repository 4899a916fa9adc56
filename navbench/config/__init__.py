"""Experiment configuration: YAML files read into strict, validated pydantic models.

base (shared types, ConfigError), sections (vehicle, IMU, filters, scoring), aiding (the aiding
sensors' sections), experiment (one run's config) with run_checks (its checks across sections),
files (YAML, extends, overrides, errors).
The batch around runs (rows, sweeps, Monte Carlo) is navbench.pipeline.batch_file.
"""

from navbench.config.aiding import Beidou, Clock, Dvl, Satellite, Stream
from navbench.config.base import ConfigError, Section
from navbench.config.experiment import SENSOR_SECTIONS, Experiment
from navbench.config.files import (
    apply_override,
    deep_merge,
    dump,
    load,
    load_raw,
    set_key,
    validate,
    validation_message,
)
from navbench.config.sections import (
    Alignment,
    Earth,
    Filter,
    Fusion,
    Imu,
    ImuSI,
    InitialErrors,
    InitialSigma,
    Log,
    Metrics,
    Segment,
    Swing,
    Trajectory,
)

__all__ = [
    "SENSOR_SECTIONS",
    "Alignment",
    "Beidou",
    "Clock",
    "ConfigError",
    "Dvl",
    "Earth",
    "Experiment",
    "Filter",
    "Fusion",
    "Imu",
    "ImuSI",
    "InitialErrors",
    "InitialSigma",
    "Log",
    "Metrics",
    "Satellite",
    "Section",
    "Segment",
    "Stream",
    "Swing",
    "Trajectory",
    "apply_override",
    "deep_merge",
    "dump",
    "load",
    "load_raw",
    "set_key",
    "validate",
    "validation_message",
]
