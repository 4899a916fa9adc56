"""Experiment configuration: YAML files read into validated pydantic models.

A config file may name another with `extends: other.yaml` (a path relative to it); its keys
are deep-merged over the other's. `--set a.b=value` overrides (value parsed as YAML, list
items addressed by index: `trajectory.segments.1.end_s=700`) are applied before validation.
Every problem is reported as one ConfigError line naming the file and the key path.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path
from typing import Annotated, Any, Literal, Optional

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from navbench import schedule

PositiveFloat = Annotated[float, Field(gt=0)]


class ConfigError(ValueError):
    """A config problem, already phrased as one line: 'FILE: KEY: what is wrong'."""


class _KeyedError(ValueError):
    """A cross-field problem raised by a model validator, with the key path (relative to
    the model that raised it) that the message should name."""

    def __init__(self, key: str, msg: str):
        super().__init__(msg)
        self.key, self.msg = key, msg



class Section(BaseModel):
    """Base of every config section: unknown keys and type coercion from strings are refused."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class Swing(Section):
    """One attitude swing, angle = mean + amplitude sin(2 pi t / period + phase) (section 4)."""

    amplitude_deg: float
    period_s: PositiveFloat
    mean_deg: float = 0.0
    phase_deg: float = 0.0


class Segment(Section):
    """A Table 1 motion state: constant horizontal acceleration in n over [start_s, end_s]."""

    start_s: Annotated[float, Field(ge=0)]
    end_s: float
    accel_east_mps2: float = 0.0
    accel_north_mps2: float = 0.0

    @model_validator(mode="after")
    def _ordered(self):
        if self.end_s <= self.start_s:
            raise _KeyedError("end_s", f"must be greater than start_s ({self.start_s}), got {self.end_s}")
        return self


class Trajectory(Section):
    """Truth trajectory of the paper's section 4: start point, swings, Table 1 segments."""

    start_lat_deg: Annotated[float, Field(gt=-89.0, lt=89.0)]
    start_lon_deg: Annotated[float, Field(ge=-180.0, le=360.0)]
    height_m: float = 0.0
    pitch: Swing
    roll: Swing
    heading: Swing
    segments: Annotated[list[Segment], Field(min_length=1)]


NonNegFloat = Annotated[float, Field(ge=0)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
NonNegVec3 = Annotated[list[NonNegFloat], Field(min_length=3, max_length=3)]


class Imu(Section):
    """Inertial measurement unit: sampling and error model (section 4, items 5-8; MODEL.md).

    Per body axis (x, y, z = right, forward, up). Defaults are the paper's values; the paper
    gives accelerometer values for x and y only (its model is horizontal), so z is 0.
    Applied to the increments: dtheta += sf dtheta + (bias + GM) dt + ARW sqrt(dt) N(0, 1),
    likewise dv with the accelerometer terms (navbench.sensors.imu.corrupt_increments).
    """

    rate_hz: PositiveFloat = 100.0
    gyro_bias_deg_per_h: Vec3 = [0.01, 0.01, 0.01]  # constant drift, item 5
    arw_deg_per_sqrt_h: NonNegVec3 = [0.005, 0.005, 0.005]  # angle random walk, item 6 (MODEL.md reading)
    accel_bias_g0: Vec3 = [1e-4, 1e-4, 0.0]  # item 7
    vrw_g0_per_sqrt_hz: NonNegVec3 = [1e-5, 1e-5, 0.0]  # velocity random walk, item 8 (MODEL.md reading)
    gyro_scale_factor_ppm: Vec3 = [0.0, 0.0, 0.0]
    accel_scale_factor_ppm: Vec3 = [0.0, 0.0, 0.0]
    gyro_bias_instability_deg_per_h: NonNegVec3 = [0.0, 0.0, 0.0]  # first-order Gauss-Markov sigma
    gyro_bias_instability_tau_s: PositiveFloat = 3600.0
    accel_bias_instability_g0: NonNegVec3 = [0.0, 0.0, 0.0]
    accel_bias_instability_tau_s: PositiveFloat = 3600.0


Window = Annotated[list[float], Field(min_length=2, max_length=2)]


class Stream(Section):
    """Sampling of an aiding sensor: samples at phase_s + k interval_s, arriving latency_s after
    they are taken; none inside an outage window [start_s, end_s] (closed)."""

    interval_s: PositiveFloat
    phase_s: NonNegFloat = 0.0
    latency_s: NonNegFloat = 0.0
    outages_s: list[Window] = []

    @model_validator(mode="after")
    def _sampling(self):
        if self.phase_s >= self.interval_s:
            raise _KeyedError("phase_s", f"must be smaller than interval_s ({self.interval_s}), got {self.phase_s}")
        for i, (start, end) in enumerate(self.outages_s):
            if end <= start:
                raise _KeyedError(f"outages_s.{i}", f"end ({end}) must be greater than start ({start})")
        return self


class Satellite(Section):
    """A Beidou satellite: geostationary at geo_lon_deg, or a circular orbit of radius_m,
    inclination_deg, raan_deg (longitude of the ascending node at t = 0, i.e. in the inertial
    frame that coincides with ECEF at t = 0) and arg_lat_deg (argument of latitude at t = 0)."""

    name: str
    geo_lon_deg: float | None = None
    radius_m: PositiveFloat | None = None
    inclination_deg: float | None = None
    raan_deg: float | None = None
    arg_lat_deg: float | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        orbit = ("radius_m", "inclination_deg", "raan_deg", "arg_lat_deg")
        if self.geo_lon_deg is not None:
            for key in orbit:
                if getattr(self, key) is not None:
                    raise _KeyedError(key, "not allowed with geo_lon_deg (a GEO has a fixed orbit)")
        else:
            for key in orbit:
                if getattr(self, key) is None:
                    raise _KeyedError(key, "required for a circular orbit (or give geo_lon_deg)")
        return self


class Clock(Section):
    """Receiver clock, MODEL.md's reading of eq. (8): bias' = drift, drift' = -drift/tau + w,
    w scaled so that the drift's stationary std is drift_sigma_mps (items 9-11)."""

    bias_m: float = 30.0
    drift_mps: float = 0.01
    drift_sigma_mps: NonNegFloat = 0.01
    drift_tau_s: PositiveFloat = 1800.0


def _default_satellites():
    return [
        Satellite(name="C03", geo_lon_deg=110.5),
        Satellite(name="C04", geo_lon_deg=160.0),
        Satellite(name="IGSO-1", radius_m=42164172.0, inclination_deg=55.0, raan_deg=58.0, arg_lat_deg=60.0),
        Satellite(name="IGSO-2", radius_m=42164172.0, inclination_deg=55.0, raan_deg=-2.0, arg_lat_deg=120.0),
    ]


class Beidou(Stream):
    """Beidou pseudo-ranges and pseudo-range rates (paper section 2.2; MODEL.md)."""

    interval_s: PositiveFloat = 0.5
    elevation_mask_deg: Annotated[float, Field(ge=-90.0, lt=90.0)] = 10.0
    pseudorange_noise_m: NonNegFloat = 5.0
    pseudorange_rate_noise_mps: NonNegFloat = 0.05
    light_time: bool = True
    clock: Clock = Clock()
    satellites: Annotated[list[Satellite], Field(min_length=1)] = Field(default_factory=_default_satellites)

    @model_validator(mode="after")
    def _unique_names(self):
        seen = set()
        for i, sat in enumerate(self.satellites):
            if sat.name in seen:
                raise _KeyedError(f"satellites.{i}.name", f"duplicate satellite name {sat.name!r}")
            seen.add(sat.name)
        return self


class Dvl(Stream):
    """Doppler velocity log: speed over ground and drift angle (paper section 2.3, eqs. 9-13)."""

    interval_s: PositiveFloat = 0.1
    velocity_drift_sigma_mps: NonNegFloat = 0.05  # dVd, item 12
    velocity_drift_tau_s: PositiveFloat = 300.0  # 1/beta_d, item 15
    drift_angle_sigma_arcmin: NonNegFloat = 1.0  # dDelta, item 14
    drift_angle_tau_s: PositiveFloat = 900.0  # 1/beta_Delta, item 15
    scale_factor_ppm: float = 100.0  # dC = 1e-4, item 13
    speed_noise_mps: NonNegFloat = 0.01  # not in the paper
    drift_angle_noise_deg: NonNegFloat = 0.0  # not in the paper
    min_speed_mps: PositiveFloat = 1e-6  # below it the drift angle is defined as 0


class InitialErrors(Section):
    """The SINS's initial errors, computed minus true (section 4, items 1, 2 and 4)."""

    lat_deg: float = 0.5
    lon_deg: float = 0.5
    vE_mps: float = 0.8
    vN_mps: float = 0.8
    phi_x_deg: float = 1.0
    phi_y_deg: float = 1.0
    phi_z_deg: float = 5.0


class InitialSigma(Section):
    """The filters' initial standard deviations. Navigation states take |initial error| with
    these floors; the sensor states take these values (the paper's error magnitudes)."""

    position_floor_m: PositiveFloat = 10.0
    velocity_floor_mps: PositiveFloat = 0.05
    attitude_floor_deg: PositiveFloat = 0.05
    accel_bias_g0: PositiveFloat = 1e-4
    gyro_drift_deg_per_h: PositiveFloat = 0.01
    clock_bias_m: PositiveFloat = 30.0
    clock_drift_mps: PositiveFloat = 0.01
    dvl_velocity_drift_mps: PositiveFloat = 0.05
    dvl_drift_angle_arcmin: PositiveFloat = 1.0
    dvl_scale_factor_ppm: PositiveFloat = 100.0


class Filter(Section):
    """The local filters: kind (paper: ckf; its baseline: ekf), UKF parameters, feedback."""

    kind: Literal["ekf", "ckf", "srckf", "ukf"] = "ckf"
    backend: Literal["jax", "filterpy"] = "jax"  # filterpy: the reference oracle, eager and slow
    ukf_alpha: PositiveFloat = 1.0
    ukf_beta: float = 2.0
    ukf_kappa: float = 0.0
    feedback: Literal["closed", "open"] = "closed"
    initial_sigma: InitialSigma = InitialSigma()


class Fusion(Section):
    """Asynchronous fusion (section 3.2): the SINS solution interval T1, the fusion rule, and
    optionally a fusion tick coarser than the GCD (the conventional subdivision).

    Rules (navbench.fusion): paper (the printed information sum), paper_exact (the same cases,
    the shared prior counted once; the default with two sensors), federated, centralized.
    With one sensor the run is a single filter."""

    rule: Optional[Literal["paper", "paper_exact", "federated", "centralized"]] = None  # None: paper_exact with two sensors
    sins_interval_s: PositiveFloat = 0.05
    tick_s: Optional[PositiveFloat] = None
    federated_betas: Annotated[list[PositiveFloat], Field(min_length=2, max_length=2)] = [0.5, 0.5]


class Metrics(Section):
    """Scoring (Tables 2 and 3): errors from eval_start_s (the paper's 15 min alignment), and the
    interval of the stored series."""

    eval_start_s: NonNegFloat = 900.0
    record_interval_s: PositiveFloat = 1.0


class Earth(Section):
    g0_mps2: PositiveFloat = 9.7805


class Log(Section):
    """Per-run logs for playback (navbench.logs, docs/logs.md): log.mcap (Foxglove) and
    log.rrd (Rerun), with the series decimated to rate_hz (at most the record rate)."""

    mcap: bool = True
    rerun: bool = True
    rate_hz: PositiveFloat = 1.0


from pydantic import AfterValidator, ValidationInfo  # noqa: E402  (kept beside the Log section)


def _log_within_record_rate(log: Log, info: ValidationInfo) -> Log:
    """log.rate_hz must not exceed the record rate; left at its default it is lowered to it."""
    metrics = info.data.get("metrics")
    if metrics is not None and log.rate_hz * metrics.record_interval_s > 1.0 + 1e-9:
        if "rate_hz" not in log.model_fields_set:
            return log.model_copy(update={"rate_hz": 1.0 / metrics.record_interval_s})
        raise _KeyedError("rate_hz", f"must not exceed the record rate 1 / metrics.record_interval_s "
                                     f"({1.0 / metrics.record_interval_s:g} Hz), got {log.rate_hz}")
    return log


SWEEP_FORBIDDEN = ("name", "row", "rows", "sweep", "monte_carlo")


class Sweep(Section):
    """Sweep points over any key paths: `grid` (cartesian product of its lists) crossed with
    `zip` (lists of one length, taken together). Each point's values override the row's."""

    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}
    zip: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}

    @model_validator(mode="after")
    def _keys(self):
        for part in ("grid", "zip"):
            for key in getattr(self, part):
                if key.split(".")[0] in SWEEP_FORBIDDEN or not all(key.split(".")):
                    raise _KeyedError(f"{part}.{key}", "cannot be swept (not a config key path of a run)")
        both = set(self.grid) & set(self.zip)
        if both:
            raise _KeyedError(f"zip.{sorted(both)[0]}", "is also in grid")
        lengths = {key: len(v) for key, v in self.zip.items()}
        if len(set(lengths.values())) > 1:
            raise _KeyedError("zip", f"lists must have one length, got {lengths}")
        return self


class Experiment(Section):
    """One experiment: what is simulated, for how long, from which seed."""

    name: str
    duration_s: PositiveFloat
    seed: Annotated[int, Field(ge=0)] = 0
    earth: Earth = Earth()
    trajectory: Trajectory
    imu: Imu = Imu()
    beidou: Beidou = Beidou()
    dvl: Dvl = Dvl()
    sensors: Annotated[list[Literal["bd", "dvl"]], Field(min_length=1)] = ["bd", "dvl"]
    initial_errors: InitialErrors = InitialErrors()
    filter: Filter = Filter()
    fusion: Fusion = Fusion()
    metrics: Metrics = Metrics()
    log: Annotated[Log, AfterValidator(_log_within_record_rate), Field(validate_default=True)] = Log()
    row: str = ""
    rows: list[dict[str, Any]] = []
    monte_carlo: Annotated[int, Field(ge=1)] = 1  # Monte Carlo runs: run indices 0 .. monte_carlo - 1
    sweep: Optional[Sweep] = None

    def fusion_tick(self) -> Fraction:
        """The exact fusion tick: the GCD rule of section 3.2 over the sensors in use
        (navbench.schedule), or fusion.tick_s."""
        streams = {name: (getattr(self, name).interval_s, getattr(self, name).phase_s)
                   for key, name in (("bd", "beidou"), ("dvl", "dvl")) if key in self.sensors}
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
        if len(self.sensors) < 2 and self.fusion.rule in ("paper", "paper_exact", "federated"):
            raise _KeyedError("fusion.rule", f"{self.fusion.rule!r} fuses two local filters but sensors is {self.sensors}")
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
        for name in ("beidou", "dvl"):
            stream = getattr(self, name)
            if stream.interval_s > self.duration_s:
                raise _KeyedError(f"{name}.interval_s", f"must not exceed duration_s ({self.duration_s}), got {stream.interval_s}")
            for i, (start, end) in enumerate(stream.outages_s):
                if start < 0.0 or end > self.duration_s:
                    raise _KeyedError(
                        f"{name}.outages_s.{i}", f"[{start}, {end}] is outside the run [0, {self.duration_s}]"
                    )
        return self




def _read_yaml(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    path = path.resolve()
    if path in seen:
        raise ConfigError(f"{path}: extends: cycle through {' -> '.join(str(p) for p in seen)}")
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark else ""
        raise ConfigError(f"{path}: {where}not valid YAML ({getattr(exc, 'problem', exc)})") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of keys")
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str):
        raise ConfigError(f"{path}: extends: must be a file name")
    return deep_merge(_read_yaml(path.parent / parent, seen + (path,)), data)


def deep_merge(base: dict, over: dict) -> dict:
    """`over` merged into a copy of `base`; mappings merge key by key, anything else replaces."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def apply_override(data: dict, assignment: str) -> dict:
    """Apply one `a.b.c=value` override to a raw config mapping (value parsed as YAML)."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment}: expected KEY=VALUE")
    path, raw = assignment.split("=", 1)
    keys = path.strip().split(".")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        raise ConfigError(f"--set {path}: value {raw!r} is not valid YAML") from None
    out = deep_merge(data, {})
    node: Any = out
    for i, key in enumerate(keys):
        last = i == len(keys) - 1
        if isinstance(node, list):
            if not key.isdigit() or int(key) >= len(node):
                raise ConfigError(f"--set {path}: {'.'.join(keys[:i + 1])}: no such list item")
            idx = int(key)
            node[idx] = value if last else _copy(node[idx])
            node = node[idx]
        elif isinstance(node, dict):
            if last:
                node[key] = value
            else:
                node[key] = _copy(node.get(key, {}))
                node = node[key]
        else:
            raise ConfigError(f"--set {path}: {'.'.join(keys[:i])} is not a section")
    return out


def _copy(node):
    if isinstance(node, dict):
        return dict(node)
    if isinstance(node, list):
        return list(node)
    return node


def _format_loc(loc: tuple) -> str:
    return ".".join(str(p) for p in loc if not (isinstance(p, str) and p.startswith("function-")))


def _validation_message(exc: ValidationError) -> tuple[str, str]:
    err = exc.errors()[0]
    loc = _format_loc(err["loc"])
    ctx_err = (err.get("ctx") or {}).get("error")
    if isinstance(ctx_err, _KeyedError):
        return ".".join(p for p in (loc, ctx_err.key) if p), ctx_err.msg
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    elif err["type"] == "missing":
        msg = "required key is missing"
    elif "input" in err and not isinstance(err["input"], (dict, list)):
        msg = f"{msg} (got {err['input']!r})"
    return loc or "(top level)", msg


def validate(data: dict, source: str = "<config>") -> Experiment:
    """Validate a raw mapping into an Experiment, or raise a one-line ConfigError."""
    try:
        return Experiment.model_validate(data)
    except ValidationError as exc:
        path, msg = _validation_message(exc)
        raise ConfigError(f"{source}: {path}: {msg}") from None


def load_raw(path: str | Path, overrides: list[str] = ()) -> dict:
    """The merged raw mapping of a config file with its overrides applied."""
    data = _read_yaml(Path(path))
    for assignment in overrides:
        data = apply_override(data, assignment)
    return data


def load(path: str | Path, overrides: list[str] = ()) -> Experiment:
    """Read, merge, override and validate an experiment config."""
    return validate(load_raw(path, overrides), str(path))


def expand_rows(data: dict, source: str = "<config>", point: dict | None = None) -> list[Experiment]:
    """The table rows of an experiment: each entry of `rows` (a mapping with a `name` and any
    config keys) deep-merged over the rest of the config; no rows -> the config itself.
    `point` (key path -> value, a sweep point) is set over each merged row."""
    base = {k: v for k, v in data.items() if k != "rows"}
    rows = data.get("rows") or []
    if not isinstance(rows, list):
        raise ConfigError(f"{source}: rows: must be a list of mappings")
    if point:
        source = f"{source}: sweep point {point_label(point)}"
    if not rows:
        return [validate(set_keys(base, point, source), source)]
    out, names = [], set()
    for i, row in enumerate(rows):
        if not isinstance(row, dict) or not isinstance(row.get("name"), str):
            raise ConfigError(f"{source}: rows.{i}: each row needs a name (a mapping with name: ...)")
        if row["name"] in names:
            raise ConfigError(f"{source}: rows.{i}.name: duplicate row name {row['name']!r}")
        names.add(row["name"])
        merged = set_keys(deep_merge(base, {k: v for k, v in row.items() if k != "name"}), point, source)
        merged["row"] = row["name"]
        try:
            out.append(Experiment.model_validate(merged))
        except ValidationError as exc:
            path, msg = _validation_message(exc)
            raise ConfigError(f"{source}: rows.{i} ({row['name']}): {path}: {msg}") from None
    return out


def load_rows(path: str | Path, overrides: list[str] = ()) -> list[Experiment]:
    """Read a config and expand its table rows (see expand_rows)."""
    return expand_rows(load_raw(path, overrides), str(path))


def set_keys(data: dict, point: dict | None, source: str = "<config>") -> dict:
    """A copy of a raw mapping with each `key.path: value` of point set (list items by index)."""
    out = deep_merge(data, {})
    for path, value in (point or {}).items():
        keys, node = path.split("."), out
        for i, key in enumerate(keys):
            last = i == len(keys) - 1
            if isinstance(node, list):
                if not key.isdigit() or int(key) >= len(node):
                    raise ConfigError(f"{source}: {'.'.join(keys[:i + 1])}: no such list item")
                key = int(key)
            elif not isinstance(node, dict):
                raise ConfigError(f"{source}: {'.'.join(keys[:i])}: is not a section")
            elif not last:
                node[key] = node.get(key, {})
            if last:
                node[key] = value
            else:
                node[key] = _copy(node[key])
                node = node[key]
    return out


def point_label(point: dict) -> str:
    """'initial_errors.phi_z_deg=30, filter.kind=ekf' (empty for no point)."""
    return ", ".join(f"{k}={v}" for k, v in point.items())


def sweep_points(sweep: Sweep | None) -> list[dict[str, Any]]:
    """The points of a sweep, each an ordered mapping key path -> value: every zip position
    crossed with every grid combination (zip outermost, grid keys in file order). No sweep: [{}]."""
    import itertools

    if sweep is None:
        return [{}]
    zipped = [dict(zip(sweep.zip, values)) for values in zip(*sweep.zip.values())] if sweep.zip else [{}]
    grid = [dict(zip(sweep.grid, values)) for values in itertools.product(*sweep.grid.values())]
    return [{**z, **g} for z in zipped for g in grid]


def read_sweep(data: dict, source: str = "<config>") -> Sweep | None:
    """The validated `sweep` section of a raw mapping (None without one)."""
    if data.get("sweep") is None:
        return None
    try:
        return Sweep.model_validate(data["sweep"])
    except ValidationError as exc:
        path, msg = _validation_message(exc)
        raise ConfigError(f"{source}: sweep.{path}: {msg}") from None


def expand(data: dict, source: str = "<config>") -> list[tuple[Experiment, dict]]:
    """Every (row, sweep point) of an experiment as (Experiment, point), rows outermost; each
    stands for exp.monte_carlo runs (run indices 0 .. monte_carlo - 1)."""
    points = sweep_points(read_sweep(data, source))
    per_point = [expand_rows(data, source, point) for point in points]
    return [(per_point[p][r], points[p]) for r in range(len(per_point[0])) for p in range(len(points))]


def dump(exp: Experiment) -> str:
    """The resolved experiment as YAML."""
    return yaml.safe_dump(exp.model_dump(mode="json"), sort_keys=False)
