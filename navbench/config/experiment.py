"""The resolved config of one run: what is simulated, for how long, from which seed.

A batch (rows, sweep points, Monte Carlo runs: navbench.pipeline.batch_file) expands into these.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Annotated, Literal, Optional

from pydantic import AfterValidator, Field, ValidationInfo, field_validator, model_validator
from pydantic.fields import FieldInfo

from navbench.config import fusion_rules, schedule
from navbench.config.aiding import Beidou, BeidouFix, Dvl, Stream
from navbench.config.base import MAX_ABS_LAT_DEG, KeyedError, PositiveFloat, Section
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
MAX_SAMPLES = 10**9  # IMU samples (duration_s x imu.rate_hz) and sensor samples a run may have

# The aiding sensors a run may list in `sensors`, each with its config section (more: add_sensor).
SENSOR_SECTIONS = {"bd": "beidou", "dvl": "dvl", "bdfix": "bdfix"}

# What a Monte Carlo run may draw instead of taking the configured value (navbench.sensors.draws).
# A new kind is appended: its index is its random stream (navbench.sensors.draws), the others keep theirs.
DRAWS = ("imu_biases", "dvl_scale_factor", "clock_bias", "initial_errors", "clock_drift", "outage_start")
REPLAY_DRAWS = ("initial_errors", "outage_start")  # the draws that leave a recording's streams as recorded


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
    def _trajectory_or_recording(self):
        if self.trajectory is None and self.recording is None:
            raise KeyedError("trajectory", "required key is missing (or name a recording: folder to replay)")
        drawn = [d for d in self.monte_carlo_draws if d not in REPLAY_DRAWS]
        if self.recording is not None and drawn:
            raise KeyedError(
                "monte_carlo_draws",
                f"{', '.join(drawn)} would change the sensors' streams, which "
                f"the recording fixes: only {' and '.join(REPLAY_DRAWS)} can be drawn "
                "in a replay",
            )
        return self

    @model_validator(mode="after")
    def _drawn_outages(self):
        """A drawn outage needs the outage_start draw (else it would be silently left out) and ends inside the run."""
        drawn = {s: o for s in SENSOR_SECTIONS.values() if (o := getattr(getattr(self, s, None), "drawn_outage", None))}
        for section, o in drawn.items():
            if "outage_start" not in self.monte_carlo_draws:
                raise KeyedError(f"{section}.drawn_outage", "is set, but monte_carlo_draws does not list outage_start")
            if o.start_to_s + o.duration_s > self.duration_s:
                raise KeyedError(
                    f"{section}.drawn_outage",
                    f"can end at {o.start_to_s + o.duration_s:g} s "
                    f"(start_to_s + duration_s), after duration_s ({self.duration_s:g} s)",
                )
        return self

    @model_validator(mode="after")
    def _bounded_size(self):
        """A finite but absurd rate, interval or duration (1e308, 1e-300) is refused before the
        schedule is made or anything allocates (runs before _schedule_exists)."""
        least = 1.0 / schedule.MAX_DENOMINATOR
        intervals = {
            "imu.rate_hz": 1.0 / self.imu.rate_hz,
            "fusion.sins_interval_s": self.fusion.sins_interval_s,
            **({"fusion.tick_s": self.fusion.tick_s} if self.fusion.tick_s else {}),
            "metrics.record_interval_s": self.metrics.record_interval_s,
            **{f"{name}.interval_s": getattr(self, name).interval_s for name in SENSOR_SECTIONS.values()},
        }
        for key, value in intervals.items():
            if value < least:
                raise KeyedError(key, f"gives an interval of {value:g} s, below the schedule's {least:g} s")
            if value > self.duration_s:
                raise KeyedError(key, f"gives an interval of {value:g} s, longer than duration_s ({self.duration_s} s)")
        if self.duration_s / min(intervals.values()) > MAX_SAMPLES:
            raise KeyedError(
                "duration_s",
                f"{self.duration_s} s at an interval of {min(intervals.values()):g} s "
                f"exceeds {MAX_SAMPLES:.0e} samples",
            )
        if getattr(self.fusion, "latency_buffer_s", 0.0) / self.fusion.sins_interval_s > MAX_SAMPLES:
            raise KeyedError(
                "fusion.latency_buffer_s",
                f"keeps more than {MAX_SAMPLES:.0e} states, got {self.fusion.latency_buffer_s} s",
            )
        return self

    @model_validator(mode="after")
    def _schedule_exists(self):
        try:
            tick = self.fusion_tick()
        except schedule.ScheduleError as exc:
            raise KeyedError(exc.key, exc.detail) from None
        record = schedule.exact(self.metrics.record_interval_s, "metrics.record_interval_s") / tick
        if record.denominator != 1:
            raise KeyedError(
                "metrics.record_interval_s",
                f"{self.metrics.record_interval_s} s is not a multiple of the fusion tick {float(tick):g} s",
            )
        n_ticks = Fraction(self.duration_s).limit_denominator(schedule.MAX_DENOMINATOR) / tick
        if n_ticks.denominator != 1 or n_ticks.numerator % record.numerator != 0:
            raise KeyedError(
                "duration_s",
                f"{self.duration_s} s is not a whole number of record intervals ({self.metrics.record_interval_s} s)",
            )
        return self

    @model_validator(mode="after")
    def _fusion_fits_sensors(self):
        if len(set(self.sensors)) != len(self.sensors):
            raise KeyedError("sensors", f"lists a sensor twice: {self.sensors}")
        if len(set(self.monte_carlo_draws)) != len(self.monte_carlo_draws):
            raise KeyedError("monte_carlo_draws", f"lists a draw twice: {self.monte_carlo_draws}")
        if len(self.sensors) < 2 and self.fusion.rule in fusion_rules.FUSING:
            raise KeyedError(
                "fusion.rule", f"{self.fusion.rule!r} fuses two local filters but sensors is {self.sensors}"
            )
        # checked whatever the rule (wrong if unused too), but not the default a config navbench wrote holds
        configured = (
            "federated_betas" in self.fusion.model_fields_set
            and self.fusion.federated_betas != type(self.fusion).model_fields["federated_betas"].default
        )
        if (configured or self.fusion.rule == "federated") and len(self.fusion.federated_betas) != len(self.sensors):
            raise KeyedError(
                "fusion.federated_betas",
                f"needs one share per sensor ({len(self.sensors)}), got {self.fusion.federated_betas}",
            )
        if self.metrics.eval_start_s >= self.duration_s:
            raise KeyedError("metrics.eval_start_s", f"must be before the end of the run ({self.duration_s} s)")
        return self

    @model_validator(mode="after")
    def _latency_compensable(self):
        """A latency must be shorter than the run, and compensated only within the loop's buffer
        and by the jitted backend (every sensor's, in use or not)."""
        for name in SENSOR_SECTIONS.values():
            latency = getattr(self, name).latency_s
            if latency >= self.duration_s:
                raise KeyedError(
                    f"{name}.latency_s", f"must be shorter than the run (duration_s {self.duration_s} s), got {latency}"
                )
            if self.fusion.latency == "compensate" and latency > self.fusion.latency_buffer_s:
                raise KeyedError(
                    f"{name}.latency_s",
                    f"{latency} s exceeds fusion.latency_buffer_s "
                    f"({self.fusion.latency_buffer_s} s), the longest latency compensated",
                )
            if self.fusion.latency == "compensate" and latency > 0 and self.filter.backend == "filterpy":
                raise KeyedError(
                    "fusion.latency",
                    f"compensate (for {name}.latency_s = {latency}) runs in the jitted "
                    "loop only: use filter.backend jax or fusion.latency ignore",
                )
        return self

    @model_validator(mode="after")
    def _sins_starts_off_the_poles(self):
        if not self.table_1_track:  # a recorded track: its reference is checked with the recording
            return self
        lat = self.trajectory.start_lat_deg + self.initial_errors.lat_deg
        if abs(lat) >= MAX_ABS_LAT_DEG:
            raise KeyedError(
                "initial_errors.lat_deg",
                f"puts the SINS's start at latitude {lat:g} deg (trajectory."
                f"start_lat_deg + lat_deg must be inside +-{MAX_ABS_LAT_DEG:g} deg)",
            )
        return self

    @model_validator(mode="after")
    def _aligned_at_rest(self):
        a = self.alignment
        if a.kind == "none":
            return self
        if a.duration_s > self.duration_s:
            raise KeyedError(
                "alignment.duration_s",
                f"must be within the run (duration_s {self.duration_s} s), got "
                f"{a.duration_s} (--set alignment.duration_s=... for a shorter run)",
            )
        for i, s in enumerate(self.trajectory.segments if self.table_1_track else ()):  # else the track's (tracks)
            if s.start_s < a.duration_s and (s.accel_east_mps2 or s.accel_north_mps2):
                raise KeyedError(
                    "alignment.duration_s",
                    f"the ship must be at rest over it, but trajectory.segments.{i} "
                    f"accelerates from {s.start_s} s (got {a.duration_s} s)",
                )
        return self

    @model_validator(mode="after")
    def _swings_sampled(self):
        for axis in ("pitch", "roll", "heading") if self.table_1_track else ():
            period = getattr(self.trajectory, axis).period_s
            if period < 2.0 / self.imu.rate_hz:
                raise KeyedError(
                    f"trajectory.{axis}.period_s",
                    f"must be at least two IMU intervals (2 / imu.rate_hz = "
                    f"{2.0 / self.imu.rate_hz:g} s), got {period}",
                )
        return self

    @model_validator(mode="after")
    def _segments_cover_run(self):
        if not self.table_1_track:  # a recorded track covers the run: checked with its recording
            return self
        segs = self.trajectory.segments
        if segs[0].start_s != 0.0:
            raise KeyedError(
                "trajectory.segments.0.start_s", f"the first segment must start at 0 (got {segs[0].start_s})"
            )
        for i in range(1, len(segs)):
            if segs[i].start_s != segs[i - 1].end_s:
                raise KeyedError(
                    f"trajectory.segments.{i}.start_s",
                    f"must equal the previous segment's end_s ({segs[i - 1].end_s}), got {segs[i].start_s}",
                )
        if segs[-1].end_s < self.duration_s:
            raise KeyedError(
                f"trajectory.segments.{len(segs) - 1}.end_s",
                f"segments end at {segs[-1].end_s} s but duration_s is {self.duration_s} s",
            )
        return self

    @model_validator(mode="after")
    def _streams_inside_run(self):
        for name in SENSOR_SECTIONS.values():
            stream = getattr(self, name)
            if stream.interval_s > self.duration_s:
                raise KeyedError(
                    f"{name}.interval_s", f"must not exceed duration_s ({self.duration_s}), got {stream.interval_s}"
                )
            for i, (start, end) in enumerate(stream.outages_s):
                if start < 0.0 or end > self.duration_s:
                    raise KeyedError(
                        f"{name}.outages_s.{i}", f"[{start}, {end}] is outside the run [0, {self.duration_s}]"
                    )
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
