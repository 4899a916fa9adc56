"""The resolved config of one run: what is simulated, for how long, from which seed.

A batch (rows, sweep points, Monte Carlo runs: navbench.pipeline.batch_file) expands into these.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Annotated, Literal, Optional

from pydantic import AfterValidator, Field, ValidationInfo, field_validator, model_validator
from pydantic.fields import FieldInfo

from navbench.config import fusion_rules, run_checks, schedule
from navbench.config.aiding import Beidou, BeidouFix, Dvl, Stream
from navbench.config.base import KeyedError, PositiveFloat, Section
from navbench.config.sections import (
    Alignment,
    Earth,
    Filter,
    Fusion,
    Imu,
    ImuSI,
    InitialErrors,
    Log,
    Metrics,
    Trajectory,
)

MAX_SEED = 2**63 - 1  # Rerun's metadata holds a signed 64-bit integer (a larger seed is dropped with a warning)

# The aiding sensors a run may list in `sensors`, each with its config section (more: add_sensor).
SENSOR_SECTIONS = {"bd": "beidou", "dvl": "dvl", "bdfix": "bdfix"}

# What a Monte Carlo run may draw instead of taking the configured value (navbench.sensors.draws).
# A new kind is appended: its index is its random stream (navbench.sensors.draws), the others keep theirs.
DRAWS = ("imu_biases", "dvl_scale_factor", "clock_bias", "initial_errors", "clock_drift", "outage_start")


def _log_within_record_rate(log: Log, info: ValidationInfo) -> Log:
    """log.rate_hz must not exceed the record rate; left at its default it is lowered to it."""
    metrics = info.data.get("metrics")
    if metrics is not None and log.rate_hz * metrics.record_interval_s > 1.0 + 1e-9:
        if "rate_hz" not in log.model_fields_set:
            return log.model_copy(update={"rate_hz": 1.0 / metrics.record_interval_s})
        raise KeyedError(
            "rate_hz",
            f"must not exceed the record rate 1 / metrics.record_interval_s "
            f"({1.0 / metrics.record_interval_s:g} Hz), got {log.rate_hz}",
        )
    return log


class Experiment(Section):
    """One run's config (its `name` and `row` label it; they do not change its numbers)."""

    name: str
    duration_s: PositiveFloat
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = 0
    earth: Earth = Earth()
    trajectory: Optional[Trajectory] = None  # required unless the run replays a recording
    recording: Optional[str] = None  # a recording folder (docs/recordings.md) replayed instead of simulating
    imu: Imu = Imu()
    beidou: Beidou = Beidou()
    dvl: Dvl = Dvl()
    bdfix: BeidouFix = BeidouFix()
    sensors: Annotated[list[str], Field(min_length=1)] = ["bd", "dvl"]
    initial_errors: InitialErrors = InitialErrors()
    alignment: Alignment = Alignment()
    monte_carlo_draws: list[Literal[DRAWS]] = []  # drawn per run, N(0, configured value^2)
    filter: Filter = Filter()
    fusion: Fusion = Fusion()
    metrics: Metrics = Metrics()
    log: Annotated[Log, AfterValidator(_log_within_record_rate), Field(validate_default=True)] = Log()
    row: str = ""

    def _unused(self, key: str, value) -> bool:
        """A trajectory or recording that is not there: a simulated run's dump is what it was
        before recordings existed."""
        return key in ("trajectory", "recording") and value is None

    @field_validator("sensors")
    @classmethod
    def _known_sensors(cls, keys: list[str]) -> list[str]:
        for i, key in enumerate(keys):
            if key not in SENSOR_SECTIONS:
                raise KeyedError(
                    str(i), f"Input should be one of {', '.join(map(repr, SENSOR_SECTIONS))} (got {key!r})"
                )
        return keys

    def stream(self, sensor: str) -> Stream:
        """The config section of an aiding sensor of SENSOR_SECTIONS ("bd" -> beidou)."""
        return getattr(self, SENSOR_SECTIONS[sensor])

    def all_streams(self) -> dict[str, Stream]:
        """Every aiding sensor's config section by its name (beidou, dvl, ...), in use or not."""
        return {name: getattr(self, name) for name in SENSOR_SECTIONS.values()}

    @property
    def imu_si(self) -> ImuSI:
        """The IMU's errors in SI units (g0 = earth.g0_mps2), for the simulator and the filters."""
        return self.imu.si(self.earth.g0_mps2)

    def fusion_tick(self) -> Fraction:
        """The exact fusion tick: the GCD rule of section 3.2 over the sensors in use
        (navbench.config.schedule), or fusion.tick_s."""
        streams = {
            SENSOR_SECTIONS[key]: (self.stream(key).interval_s, self.stream(key).phase_s) for key in self.sensors
        }
        return schedule.fusion_tick(
            self.fusion.sins_interval_s,
            schedule.exact(1.0 / self.imu.rate_hz, "imu.rate_hz"),
            streams,
            self.fusion.tick_s,
        )

    def record_ticks(self) -> int:
        """Fusion ticks per stored record."""
        return int(schedule.exact(self.metrics.record_interval_s, "metrics.record_interval_s") / self.fusion_tick())

    @property
    def table_1_track(self) -> bool:
        """Whether the truth is the trajectory's Table 1 keys (not a replay's reference, nor a recorded track)."""
        return self.recording is None and self.trajectory.recording is None

    def unused(self) -> dict[str, str]:
        """The keys set in the config (not defaults) that this run does not use, each with the
        setting that leaves it out: a sensor's section, the UKF's parameters, the federated
        shares, the latency handling. They are validated all the same."""
        rule, _ = fusion_rules.resolve(self.fusion.rule, self.sensors)
        out = {
            name: f"sensors is {self.sensors}"
            for key, name in SENSOR_SECTIONS.items()
            if key not in self.sensors and name in self.model_fields_set
        }
        if self.filter.kind != "ukf":
            out |= {
                f"filter.{k}": f"filter.kind is {self.filter.kind}"
                for k in ("ukf_alpha", "ukf_beta", "ukf_kappa")
                if k in self.filter.model_fields_set
            }
        if rule != "federated" and "federated_betas" in self.fusion.model_fields_set:
            out["fusion.federated_betas"] = f"fusion.rule runs as {rule}"
        if self.recording is not None and "trajectory" in self.model_fields_set:
            out["trajectory"] = "recording is set: its reference is the truth"
        elif self.recording is None and self.trajectory.recording is not None:
            out |= {
                f"trajectory.{k}": "trajectory.recording is set: the track is its reference"
                for k in sorted(self.trajectory.model_fields_set - {"recording"})
            }
        if not any(self.stream(key).latency_s > 0 for key in self.sensors):
            out |= {
                f"fusion.{k}": "no sensor in use has a latency_s"
                for k in ("latency", "latency_buffer_s")
                if k in self.fusion.model_fields_set
            }
        elif self.fusion.latency == "ignore" and "latency_buffer_s" in self.fusion.model_fields_set:
            out["fusion.latency_buffer_s"] = "fusion.latency is ignore"
        return out

    @model_validator(mode="after")
    def _consistent(self):
        """The checks across sections (navbench.config.run_checks)."""
        run_checks.check(self)
        return self


def add_sensor(key: str, section: str, stream: type[Stream]) -> None:
    """Accept `key` in `sensors:`, with its config section `section` read as `stream` (its
    defaults when a config leaves it out): how navbench.sensors.registry.register adds a sensor's config."""
    SENSOR_SECTIONS[key] = section
    Experiment.model_fields[section] = FieldInfo(annotation=stream, default=stream())
    Experiment.model_rebuild(force=True)


def remove_sensor(key: str) -> None:
    """Undo add_sensor(key, ...)."""
    del Experiment.model_fields[SENSOR_SECTIONS.pop(key)]
    Experiment.model_rebuild(force=True)
