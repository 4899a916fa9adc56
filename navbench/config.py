"""Experiment configuration: YAML files read into validated pydantic models.

A config file may name another with `extends: other.yaml` (a path relative to it); its keys
are deep-merged over the other's. `--set a.b=value` overrides (value parsed as YAML, list
items addressed by index: `trajectory.segments.1.end_s=700`) are applied before validation.
Every problem is reported as one ConfigError line naming the file and the key path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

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


class Imu(Section):
    """Inertial measurement unit sampling."""

    rate_hz: PositiveFloat = 100.0


class Earth(Section):
    g0_mps2: PositiveFloat = 9.7805


class Experiment(Section):
    """One experiment: what is simulated, for how long, from which seed."""

    name: str
    duration_s: PositiveFloat
    seed: Annotated[int, Field(ge=0)] = 0
    earth: Earth = Earth()
    trajectory: Trajectory
    imu: Imu = Imu()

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


def dump(exp: Experiment) -> str:
    """The resolved experiment as YAML."""
    return yaml.safe_dump(exp.model_dump(mode="json"), sort_keys=False)
