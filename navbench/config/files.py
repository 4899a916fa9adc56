"""Config files: YAML read into validated run configs, with `extends:` and overrides.

A config file may name another with `extends: other.yaml` (a path relative to it); its keys
are deep-merged over the other's; `recording:` (a folder to replay) and `trajectory.recording:` (a
recorded track) are relative to their file too, and so are the folders of a sweep over either.
`--set a.b=value` overrides (value parsed as YAML, list items addressed by index:
`trajectory.segments.1.end_s=700`) are applied before validation,
by the same set_key that sets a sweep point's values (navbench.pipeline.batch_file).
Every problem is reported as one ConfigError line naming the file and the key path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from navbench.config.base import ConfigError, KeyedError
from navbench.config.experiment import Experiment

MAX_DEPTH = 32  # nesting of mappings and lists a config may have (the paper's needs 5)


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys (the last would silently win) and aliases
    (`*name`: a few lines could expand to gigabytes); a config is plain data."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.MarkedYAMLError(
                problem=f"aliases (*{event.anchor}) are not allowed in a config", problem_mark=event.start_mark
            )
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.MarkedYAMLError(
                    problem=f"nested deeper than {MAX_DEPTH} levels", problem_mark=self.peek_event().start_mark
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, (str, int, float, bool)) and key in seen:
                raise yaml.MarkedYAMLError(problem=f"duplicate key {key!r}", problem_mark=key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


def parse_yaml(text: str, where: str):
    """YAML text parsed by _StrictLoader; a problem is one ConfigError line starting with where."""
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f"line {mark.line + 1}: " if mark else ""
        raise ConfigError(f"{where}: {line}not valid YAML ({getattr(exc, 'problem', None) or exc})") from None
    except RecursionError:
        raise ConfigError(f"{where}: nested too deeply") from None


def _read_text(path: Path, named_by: str = "") -> str:
    """A config file's text (UTF-8); problems name the file (and the file whose extends: named it)."""
    by = f"{named_by}: extends: " if named_by else ""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{by}{path}: file not found") from None
    except IsADirectoryError:
        raise ConfigError(f"{by}{path}: is a folder, not a config file") from None
    except OSError as exc:
        raise ConfigError(f"{by}{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})") from None


def _read_yaml(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    path = path.resolve()
    if path in seen:
        raise ConfigError(f"{path}: extends: cycle through {' -> '.join(str(p) for p in seen)}")
    data = parse_yaml(_read_text(path, str(seen[-1]) if seen else ""), str(path))
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of keys")
    track = data.get("trajectory")
    for section in (data, track if isinstance(track, dict) else {}):
        if isinstance(
            section.get("recording"), str
        ):  # a recording folder (replayed, or a track) is relative to its file
            section["recording"] = str(path.parent / section["recording"])
    grid = data.get("sweep", {}).get("grid") if isinstance(data.get("sweep"), dict) else None
    for key in ("recording", "trajectory.recording"):
        if isinstance(grid, dict) and isinstance(grid.get(key), list):  # so are those of a sweep over recordings
            grid[key] = [str(path.parent / r) if isinstance(r, str) else r for r in grid[key]]
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str) or not parent.strip():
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


def set_key(data: dict, path: str, value: Any, where: str) -> dict:
    """A copy of a raw mapping with the key path `a.b.c` set to value (list items by index,
    missing sections made); problems are ConfigErrors starting with `where`."""
    keys = path.split(".")
    out = deep_merge(data, {})
    node: Any = out
    for i, key in enumerate(keys):
        last = i == len(keys) - 1
        if isinstance(node, list):
            if not key.isdigit() or int(key) >= len(node):
                raise ConfigError(f"{where}: {'.'.join(keys[: i + 1])}: no such list item")
            key = int(key)
        elif not isinstance(node, dict):
            raise ConfigError(f"{where}: {'.'.join(keys[:i])}: is not a section")
        if last:
            node[key] = value
        else:
            node[key] = _copy(node[key] if isinstance(node, list) else node.get(key, {}))
            node = node[key]
    return out


def split_assignment(assignment: str, option: str = "--set", value: str = "VALUE") -> tuple[str, str]:
    """One `a.b.c=text` of the command line as (key path, text); a malformed one (no '=', an
    empty key or key segment) is a ConfigError naming the option (--set, --grid) and its form."""
    path, eq, raw = assignment.partition("=")
    path = path.strip()
    if not eq:
        raise ConfigError(f"{option} {assignment}: expected KEY={value}")
    if not path:
        raise ConfigError(f"{option} {assignment}: empty key (expected KEY={value})")
    if not all(part.strip() for part in path.split(".")):
        raise ConfigError(f"{option} {assignment}: empty segment in the key path {path!r} (expected a.b.c={value})")
    return path, raw


def parse_override(assignment: str) -> tuple[str, Any]:
    """One --set `a.b.c=value` as (key path, value parsed as YAML); a malformed one is a
    ConfigError naming --set (split_assignment)."""
    path, raw = split_assignment(assignment)
    return path, parse_yaml(raw, f"--set {path}")


def apply_override(data: dict, assignment: str, source: str) -> dict:
    """Apply one `a.b.c=value` override (--set) to the raw config mapping of the file source
    (value parsed as YAML)."""
    path, value = parse_override(assignment)
    return set_key(data, path, value, f"{source}: --set {path}")


def _copy(node):
    if isinstance(node, dict):
        return dict(node)
    if isinstance(node, list):
        return list(node)
    return node


def _format_loc(loc: tuple) -> str:
    return ".".join(str(p) for p in loc if not (isinstance(p, str) and p.startswith("function-")))


def validation_message(exc: ValidationError) -> tuple[str, str]:
    err = exc.errors()[0]
    loc = _format_loc(err["loc"])
    ctx_err = (err.get("ctx") or {}).get("error")
    if isinstance(ctx_err, KeyedError):
        return ".".join(p for p in (loc, ctx_err.key) if p), ctx_err.msg
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    elif err["type"] == "missing":
        msg = "required key is missing"
    elif "input" in err and not isinstance(err["input"], (dict, list)):
        msg = f"{msg} (got {err['input']!r})"
    return loc or "(top level)", msg


def named_key(path: str, named: dict[str, str] | None) -> str:
    """A key path at fault as the command line names it: `--set KEY` (or `--grid KEY`), then the
    path below it, where it is (under) a key of named (key path -> its option and key); else the path."""
    key = next((k for k in named or {} if path == k or path.startswith(k + ".")), None)
    return path if key is None else named[key] + (f": {path}" if path != key else "")


def validate(data: dict, source: str, named: dict[str, str] | None = None) -> Experiment:
    """Validate a raw mapping into a run config, or raise a one-line ConfigError naming source,
    and `--set KEY` where the key at fault is (under) a key the command line set (named_key)."""
    try:
        return Experiment.model_validate(data)
    except ValidationError as exc:
        path, msg = validation_message(exc)
        raise ConfigError(f"{source}: {named_key(path, named)}: {msg}") from None


def load_raw(path: str | Path, overrides: list[str] = ()) -> dict:
    """The merged raw mapping of a config file with its overrides applied."""
    data = _read_yaml(Path(path))
    for assignment in overrides:
        data = apply_override(data, assignment, str(path))
    return data


def load(path: str | Path, overrides: list[str] = ()) -> Experiment:
    """Read, merge, override and validate the config of one run (a batch file: navbench.pipeline.batch_file)."""
    keys = [parse_override(o)[0] for o in overrides]
    return validate(load_raw(path, overrides), str(path), {k: f"--set {k}" for k in keys})


def dump(exp: Experiment) -> str:
    """The resolved run config as YAML (a run's config.yaml)."""
    return yaml.safe_dump(exp.model_dump(mode="json"), sort_keys=False)
