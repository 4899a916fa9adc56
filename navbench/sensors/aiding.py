"""The aiding-sensor interface: what the fusion loop needs of Beidou, the DVL, or any other.

An aiding sensor is a small hashable object (part of the compiled structure of a run) with

    key                                   its name in a row's `sensors:` list ("bd", "dvl")
    dim                                   the rows m of its measurement vector
    simulate(exp, motion, run_index)      its record of one Monte Carlo run (the simulator side)
    samples(record) -> Samples            sample times, arrival times and measurements (M, m)
    params(exp)                           its numeric parameters for the filters (a pytree)
    measurement(params, nom, t, z)        inside the jitted loop, every filter step, for the latest
                                          sample (taken at t): Measurement(z, h, R, args,
                                          late_args), h(x, nom, *args) predicting z from the 17
                                          error states about the SINS solution nom

The error states a sensor's h reads are those of the paper's 17-state model
(navbench.models.error_state); a sensor adds no states. The fusion loop flags each sensor's
samples by the tick at which they arrive (navbench.integration) and applies them through the
fusion rule (navbench.fusion).
"""

from __future__ import annotations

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


class Aiding(Protocol):
    key: str
    dim: int

    def simulate(self, exp, motion, run_index: int): ...

    def samples(self, record) -> Samples: ...

    def params(self, exp): ...

    def measurement(self, params, nom, t, z) -> Measurement: ...
