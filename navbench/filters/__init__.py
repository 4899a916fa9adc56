"""Gaussian filters as pure JAX functions: EKF, CKF (paper sec. 2.4), SR-CKF, UKF.

See docs/filters.md. Float64 throughout (navbench/__init__.py turns it on).
"""

from navbench.config.filter_kinds import KINDS, UkfParams

from .factory import Filter, FilterKind, make_filter, register
from .sequence import run_sequence
from .state import GaussState, Innovation, SqrtGaussState, Track, failure_message, nis

__all__ = [
    "KINDS",
    "Filter",
    "FilterKind",
    "GaussState",
    "Innovation",
    "SqrtGaussState",
    "Track",
    "UkfParams",
    "failure_message",
    "make_filter",
    "nis",
    "register",
    "run_sequence",
]
