"""The resolved config of one run: what is simulated, for how long, from which seed.

A batch (rows, sweep points, Monte Carlo runs: navbench.batch) expands into these.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Annotated, Literal

from pydantic import AfterValidator, Field, ValidationInfo, model_validator

from navbench import fusion_rules, schedule
from navbench.config.aiding import Beidou, Dvl, Stream
from navbench.config.base import PositiveFloat, Section, _KeyedError
from navbench.config.sections import (Earth, Filter, Fusion, ImuSI, InitialErrors, Log, Metrics, Imu,
                                      Trajectory)

# The aiding sensors a run may list in `sensors`, each with its config section.
SENSOR_SECTIONS = {"bd": "beidou", "dvl": "dvl"}


def _log_within_record_rate(log: Log, info: ValidationInfo) -> Log:
    """log.rate_hz must not exceed the record rate; left at its default it is lowered to it."""
    metrics = info.data.get("metrics")
    if metrics is not None and log.rate_hz * metrics.record_interval_s > 1.0 + 1e-9:
        if "rate_hz" not in log.model_fields_set:
            return log.model_copy(update={"rate_hz": 1.0 / metrics.record_interval_s})
        raise _KeyedError("rate_hz", f"must not exceed the record rate 1 / metrics.record_interval_s "
                                     f"({1.0 / metrics.record_interval_s:g} Hz), got {log.rate_hz}")
    return log


class Experiment(Section):
    """One run's config (its `name` and `row` label it; they do not change its numbers)."""

    name: str
    duration_s: PositiveFloat
    seed: Annotated[int, Field(ge=0)] = 0
    earth: Earth = Earth()
    trajectory: Trajectory
    imu: Imu = Imu()
    beidou: Beidou = Beidou()
    dvl: Dvl = Dvl()
    sensors: Annotated[list[Literal[tuple(SENSOR_SECTIONS)]], Field(min_length=1)] = ["bd", "dvl"]
    initial_errors: InitialErrors = InitialErrors()
    filter: Filter = Filter()
    fusion: Fusion = Fusion()
    metrics: Metrics = Metrics()
    log: Annotated[Log, AfterValidator(_log_within_record_rate), Field(validate_default=True)] = Log()
    row: str = ""

    def stream(self, sensor: str) -> Stream:
        """The config section of an aiding sensor of SENSOR_SECTIONS ("bd" -> beidou)."""
        return getattr(self, SENSOR_SECTIONS[sensor])

    @property
    def imu_si(self) -> ImuSI:
        """The IMU's errors in SI units (g0 = earth.g0_mps2), for the simulator and the filters."""
        return self.imu.si(self.earth.g0_mps2)

    def fusion_tick(self) -> Fraction:
        """The exact fusion tick: the GCD rule of section 3.2 over the sensors in use
        (navbench.schedule), or fusion.tick_s."""
        streams = {SENSOR_SECTIONS[key]: (self.stream(key).interval_s, self.stream(key).phase_s) for key in self.sensors}
        return schedule.fusion_tick(self.fusion.sins_interval_s, schedule.exact(1.0 / self.imu.rate_hz, "imu.rate_hz"),
                                    streams, self.fusion.tick_s)

    def record_ticks(self) -> int:
        """Fusion ticks per stored record."""
        return int(schedule.exact(self.metrics.record_interval_s, "metrics.record_interval_s") / self.fusion_tick())

    @model_validator(mode="after")
    def _schedule_exists(self):
        try:
            tick = self.fusion_tick()
        except schedule.ScheduleError as exc:
            raise _KeyedError(exc.key, exc.detail) from None
        record = schedule.exact(self.metrics.record_interval_s, "metrics.record_interval_s") / tick
        if record.denominator != 1:
            raise _KeyedError("metrics.record_interval_s", f"{self.metrics.record_interval_s} s is not a multiple of the fusion tick {float(tick):g} s")
        n_ticks = Fraction(self.duration_s).limit_denominator(schedule.MAX_DENOMINATOR) / tick
        if n_ticks.denominator != 1 or n_ticks.numerator % record.numerator != 0:
            raise _KeyedError("duration_s", f"{self.duration_s} s is not a whole number of record intervals ({self.metrics.record_interval_s} s)")
        return self

    @model_validator(mode="after")
    def _fusion_fits_sensors(self):
        if len(set(self.sensors)) != len(self.sensors):
            raise _KeyedError("sensors", f"lists a sensor twice: {self.sensors}")
        if len(self.sensors) < 2 and self.fusion.rule in fusion_rules.FUSING:
            raise _KeyedError("fusion.rule", f"{self.fusion.rule!r} fuses two local filters but sensors is {self.sensors}")
        if self.fusion.rule == "federated" and len(self.fusion.federated_betas) != len(self.sensors):
            raise _KeyedError("fusion.federated_betas", f"needs one share per sensor ({len(self.sensors)}), "
                                                        f"got {self.fusion.federated_betas}")
        if self.metrics.eval_start_s >= self.duration_s:
            raise _KeyedError("metrics.eval_start_s", f"must be before the end of the run ({self.duration_s} s)")
        return self

    @model_validator(mode="after")
    def _segments_cover_run(self):
        segs = self.trajectory.segments
        if segs[0].start_s != 0.0:
            raise _KeyedError("trajectory.segments.0.start_s", f"the first segment must start at 0 (got {segs[0].start_s})")
        for i in range(1, len(segs)):
            if segs[i].start_s != segs[i - 1].end_s:
                raise _KeyedError(
                    f"trajectory.segments.{i}.start_s",
                    f"must equal the previous segment's end_s ({segs[i - 1].end_s}), got {segs[i].start_s}",
                )
        if segs[-1].end_s < self.duration_s:
            raise _KeyedError(
                f"trajectory.segments.{len(segs) - 1}.end_s",
                f"segments end at {segs[-1].end_s} s but duration_s is {self.duration_s} s",
            )
        return self

    @model_validator(mode="after")
    def _streams_inside_run(self):
        for name in SENSOR_SECTIONS.values():
            stream = getattr(self, name)
            if stream.interval_s > self.duration_s:
                raise _KeyedError(f"{name}.interval_s", f"must not exceed duration_s ({self.duration_s}), got {stream.interval_s}")
            for i, (start, end) in enumerate(stream.outages_s):
                if start < 0.0 or end > self.duration_s:
                    raise _KeyedError(
                        f"{name}.outages_s.{i}", f"[{start}, {end}] is outside the run [0, {self.duration_s}]"
                    )
        return self

