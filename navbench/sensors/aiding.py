"""The aiding-sensor interface: what the fusion loop, the simulator's outputs, the series and
the logs need of Beidou, the DVL, the Beidou fix, or any other.

An aiding sensor is a small hashable object (part of the compiled structure of a run) with

    key                                   its name in a row's `sensors:` list ("bd", "dvl")
    dim                                   the rows m of its measurement vector
    from_config(exp)                      the sensor of a run config (a classmethod)
    simulate(exp, motion, run_index)      its record of one Monte Carlo run (the simulator side):
                                          a frozen dataclass whose arrays of one row per sample,
                                          in sample-time order, include t_s (the logs decimate
                                          it by those rows)
    samples(record) -> Samples            sample times, arrival times and measurements (M, m)
    params(exp)                           its numeric parameters for the filters (a pytree)
    measurement(params, nom, t, z)        inside the jitted loop, every filter step, for the latest
                                          sample (taken at t): Measurement(z, h, R, args,
                                          late_args), h(x, nom, *args) predicting z from the 17
                                          error states about the SINS solution nom
    error_model(exp) -> dict              the parameters of the error states its errors are
                                          (fields of models.error_state.Params and NoiseDensities;
                                          {} for a sensor with none)
    true_errors(record, t) -> dict        the true values of those states at times t (s), by
                                          state name, for the series
    table(exp, motion, record) -> Table   its record as the columns of `navbench simulate`'s CSV
    from_table(exp, table) -> record      (optional) its record read back from such a table, the
                                          true errors unknown (NaN): a replayed recording
                                          (navbench.recordings.recording, docs/recordings.md)
    log_topic(record) -> LogTopic         its raw measurements as an MCAP topic

The error states a sensor's h reads are those of the paper's 17-state model
(navbench.models.error_state); a sensor adds no states. The fusion loop flags each sensor's
samples by the tick at which they arrive (navbench.fusion.runner) and applies them through the
fusion rule (navbench.fusion.loop).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, NamedTuple, Optional, Protocol

import numpy as np


class Samples(NamedTuple):
    """One sensor's measurements of a run: taken at t_s (M,), available at arrival_s (M,),
    values z (M, m) in the order its h predicts them."""

    t_s: np.ndarray
    arrival_s: np.ndarray
    z: np.ndarray


class Measurement(NamedTuple):
    """What a filter's measurement update takes: z (m,), h(x, nom, *args, *late_args()), R (m, m).
    late_args, if given, computes further inputs of h only when the update runs (Beidou's light
    time: not at the many ticks with no Beidou sample)."""

    z: Any
    h: Callable
    R: Any
    args: tuple
    late_args: Optional[Callable[[], tuple]] = None


class Table(NamedTuple):
    """Columns named with their units, and a (rows, columns) array."""

    columns: tuple[str, ...]
    data: np.ndarray


class MissingColumn(KeyError):
    """A table lacks a column a sensor reads (the name, in its radian form for an angle)."""


def column(table: Table, name: str) -> np.ndarray:
    """The column `name` of a table; an angle `X_rad` may be given as `X_deg` instead (the
    radians are read where both are: they round-trip exactly, degrees do not)."""
    if name in table.columns:
        return table.data[:, table.columns.index(name)]
    deg = name.removesuffix("_rad") + "_deg"
    if name.endswith("_rad") and deg in table.columns:
        return np.deg2rad(table.data[:, table.columns.index(deg)])
    raise MissingColumn(name)


def rows(record, keep: np.ndarray):
    """A sensor record (a frozen dataclass with sample times t_s) with the samples `keep` only."""
    m = len(record.t_s)
    return dataclasses.replace(
        record,
        **{
            f.name: np.asarray(v)[keep]
            for f in dataclasses.fields(record)
            if isinstance(v := getattr(record, f.name), np.ndarray) and v.ndim and len(v) == m
        },
    )


def unknown(n: int) -> np.ndarray:
    """A record's true errors when it is read from a table: not known (NaN)."""
    return np.full(n, np.nan)


def true_at(t, t_s, values) -> np.ndarray:
    """A record's true error at times t, interpolated between its samples; not known (NaN) when
    the record has none (an outage over the whole run)."""
    return np.interp(t, t_s, values) if len(t_s) else unknown(len(np.atleast_1d(t)))


class LogTopic(NamedTuple):
    """A sensor's raw measurements as an MCAP topic (navbench.logs.mcap), one message per sample
    of its Samples (t_s, arrival_s): the topic, its schema's title and description, and the
    message fields after t_s and arrival_s, each (name, values, precision): values (M,) or
    (M, n) numbers, or a tuple of strings that every message carries; precision one of
    navbench.logs.mcap.PRECISION ("num" when left out)."""

    topic: str
    title: str
    description: str
    fields: tuple


class Aiding(Protocol):
    """The aiding-sensor interface; each method's contract is in this module's docstring."""

    key: str
    dim: int

    @classmethod
    def from_config(cls, exp) -> "Aiding": ...

    def simulate(self, exp, motion, run_index: int): ...

    def samples(self, record) -> Samples: ...

    def params(self, exp): ...

    def measurement(self, params, nom, t, z) -> Measurement: ...

    def error_model(self, exp) -> dict: ...

    def true_errors(self, record, t: np.ndarray) -> dict[str, np.ndarray]: ...

    def table(self, exp, motion, record) -> Table: ...

    def log_topic(self, record) -> LogTopic: ...
