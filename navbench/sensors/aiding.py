"""The aiding-sensor interface: what the fusion loop, the simulator's outputs, the series and
the logs need of Beidou, the DVL, the Beidou fix, or any other.

An aiding sensor is a small hashable object (part of the compiled structure of a run) with the
methods of `Aiding`, each documented there once (key, dim, from_config, simulate, samples,
params, measurement, error_model, true_errors, table, log_topic; optionally from_table and
with_imu).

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
    """The column `name` of a table.

    An angle `X_rad` may be given as `X_deg` instead (the radians are read where both are: they
    round-trip exactly, degrees do not).

    Parameters
    ----------
    table : Table
    name : str
        With its unit ("t_s", "lat_rad").

    Returns
    -------
    (rows,)
        In the unit of `name`; MissingColumn if absent.
    """
    if name in table.columns:
        return table.data[:, table.columns.index(name)]
    deg = name.removesuffix("_rad") + "_deg"
    if name.endswith("_rad") and deg in table.columns:
        return np.deg2rad(table.data[:, table.columns.index(deg)])
    raise MissingColumn(name)


def rows(record, keep: np.ndarray):
    """A sensor record with the samples `keep` only.

    Parameters
    ----------
    record
        A frozen dataclass with sample times t_s (M,).
    keep : (M,) bool or int indices

    Returns
    -------
    record
        Every array of M rows indexed by keep.
    """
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
    """A record's true errors when it is read from a table: not known.

    Parameters
    ----------
    n : int

    Returns
    -------
    (n,)
        NaN.
    """
    return np.full(n, np.nan)


def true_at(t, t_s, values) -> np.ndarray:
    """A record's true error at times t, interpolated between its samples.

    Parameters
    ----------
    t : (N,), s
    t_s : (M,), s
        The record's sample times.
    values : (M,)
        The true error at them, in its unit.

    Returns
    -------
    (N,)
        NaN when the record has no sample (an outage over the whole run).
    """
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
    """The aiding-sensor interface. `key`: its name in a row's `sensors:` list ("bd", "dvl");
    `dim`: the rows m of its measurement vector. Optional: from_table(exp, table) -> record, its
    record read back from its `table`, the true errors unknown (NaN: a replayed recording,
    navbench.recordings.recording, docs/recordings.md); with_imu(record, imu_t_s, dtheta_rad,
    dv_mps) -> record, the record given what the IMU measured (sensors.simulation.with_imu)."""

    key: str
    dim: int

    @classmethod
    def from_config(cls, exp) -> "Aiding":
        """The sensor of a run config.

        Parameters
        ----------
        exp : navbench.config.Experiment

        Returns
        -------
        Aiding
        """

    def simulate(self, exp, motion, run_index: int):
        """Its record of one Monte Carlo run (the simulator side).

        Parameters
        ----------
        exp : navbench.config.Experiment
        motion : navbench.physics.trajectory.Motion
            The truth.
        run_index : int

        Returns
        -------
        record
            A frozen dataclass whose arrays of one row per sample, in sample-time order, include
            t_s (M,), s (the logs decimate it by those rows: rows).
        """

    def samples(self, record) -> Samples:
        """Its sample times, arrival times and measurements.

        Parameters
        ----------
        record
            Of simulate.

        Returns
        -------
        Samples
            t_s, arrival_s (M,), s; z (M, m).
        """

    def params(self, exp):
        """Its numeric parameters for the filters.

        Parameters
        ----------
        exp : navbench.config.Experiment

        Returns
        -------
        pytree
            Passed to measurement inside the jitted loop.
        """

    def measurement(self, params, nom, t, z) -> Measurement:
        """The measurement update of the latest sample, inside the jitted loop, every filter step.

        Parameters
        ----------
        params : pytree
            Of params.
        nom : navbench.models.error_state.Nominal
            The SINS solution.
        t : (), s
            The sample's time.
        z : (m_z,)
            The sample's row of Samples.z.

        Returns
        -------
        Measurement
            z (m,), h(x, nom, *args) predicting z from the 17 error states x (17,) about nom,
            R (m, m), args and late_args.
        """

    def error_model(self, exp) -> dict:
        """The parameters of the error states its errors are.

        Parameters
        ----------
        exp : navbench.config.Experiment

        Returns
        -------
        dict
            Fields of models.error_state.Params and NoiseDensities (s, and their units^2 / s);
            {} for a sensor with none.
        """

    def true_errors(self, record, t: np.ndarray) -> dict[str, np.ndarray]:
        """The true values of those states at times t, by state name, for the series.

        Parameters
        ----------
        record
            Of simulate.
        t : (N,), s

        Returns
        -------
        dict of str to (N,)
            In each state's unit (its name's suffix).
        """

    def table(self, exp, motion, record) -> Table:
        """Its record as the columns of `navbench simulate`'s CSV.

        Parameters
        ----------
        exp : navbench.config.Experiment
        motion : navbench.physics.trajectory.Motion
        record
            Of simulate.

        Returns
        -------
        Table
            (M, columns), each column's unit in its name.
        """

    def log_topic(self, record) -> LogTopic:
        """Its raw measurements as an MCAP topic.

        Parameters
        ----------
        record
            Of simulate.

        Returns
        -------
        LogTopic
        """
