"""One interface for every filter kind: Filter(init, predict, update) from make_filter, built
from the registry of kinds (REGISTRY; register adds one, docs/architecture.md)."""

from dataclasses import dataclass
from typing import Callable, Optional

from navbench.config import filter_kinds
from navbench.config.filter_kinds import UkfParams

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


@dataclass(frozen=True)
class FilterKind:
    """A kind of filter: its initial state (state.gauss_init for covariance filters, sqrt_init for
    square-root ones) and steps(params) -> (predict, update) for its parameter record of type
    `params` (None: it takes none, and steps gets None)."""

    init: Callable
    steps: Callable
    params: Optional[type] = None


def _fixed(module):
    return lambda _: (module.predict, module.update)


REGISTRY = {
    "ekf": FilterKind(gauss_init, _fixed(ekf)),
    "ekf_linear": FilterKind(gauss_init, _fixed(ekf_linear)),
    "ckf": FilterKind(sqrt_init, _fixed(ckf)),
    "srckf": FilterKind(sqrt_init, _fixed(srckf)),
    "ukf": FilterKind(sqrt_init, ukf.make, UkfParams),
}


def register(name: str, kind: FilterKind, zero_error: bool = False) -> None:
    """Add a filter kind: `filter.kind: name` is then accepted by the config and built by make_filter.

    Parameters
    ----------
    name : str
    kind : FilterKind
    zero_error : bool
        Linearised at zero error, as ekf_linear (filterpy has no counterpart).
    """
    if name in REGISTRY:
        raise ValueError(f"filter kind {name!r} is already registered")
    REGISTRY[name] = kind
    (filter_kinds.ZERO_ERROR_KINDS if zero_error else filter_kinds.KINDS).append(name)


def make_filter(kind: str, params=None) -> Filter:
    """The Filter of a registered kind.

    Parameters
    ----------
    kind : str
        A name of REGISTRY.
    params : optional
        Its parameter record (UkfParams for the UKF, default UkfParams()); None for the kinds
        without one.

    Returns
    -------
    Filter
    """
    entry = REGISTRY.get(kind)
    if entry is None:
        raise ValueError(f"unknown filter kind {kind!r}; expected one of {filter_kinds.names()}")
    if entry.params is None and params is not None:
        raise TypeError(f"filter {kind!r} takes no parameters, got {params!r}")
    if entry.params is not None:
        params = entry.params() if params is None else params
        if not isinstance(params, entry.params):
            raise TypeError(f"filter {kind!r} takes a {entry.params.__name__}, got {params!r}")
    return Filter(kind, entry.init, *entry.steps(params))
