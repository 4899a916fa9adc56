"""One interface for every filter kind: Filter(init, predict, update) from make_filter."""
from dataclasses import dataclass
from typing import Callable

from navbench.config.filter_kinds import KINDS, ZERO_ERROR_KINDS

from . import ckf, ekf, ekf_linear, srckf, ukf
from .state import gauss_init, sqrt_init


@dataclass(frozen=True)
class Filter:
    """init(x, P) -> state; predict(state, f, Q, *args) -> state;
    update(state, z, h, R, mask, *args) -> (state, Innovation). All pure and jit/vmap-able."""
    kind: str
    init: Callable
    predict: Callable
    update: Callable


def make_filter(kind, **params):
    """Filter of `kind` in KINDS or ZERO_ERROR_KINDS; the UKF takes alpha, beta, kappa (defaults 1, 2, 0)."""
    if kind != "ukf" and params:
        raise TypeError(f"filter {kind!r} takes no parameters, got {sorted(params)}")
    if kind == "ekf":
        return Filter(kind, gauss_init, ekf.predict, ekf.update)
    if kind == "ekf_linear":
        return Filter(kind, gauss_init, ekf_linear.predict, ekf_linear.update)
    if kind == "ckf":
        return Filter(kind, sqrt_init, ckf.predict, ckf.update)
    if kind == "srckf":
        return Filter(kind, sqrt_init, srckf.predict, srckf.update)
    if kind == "ukf":
        return Filter(kind, sqrt_init, *ukf.make(**params))
    raise ValueError(f"unknown filter kind {kind!r}; expected one of {KINDS + ZERO_ERROR_KINDS}")
