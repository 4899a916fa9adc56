"""Gaussian filters as pure JAX functions: EKF, CKF (paper sec. 2.4), SR-CKF, UKF.

See docs/filters.md. Float64 throughout (navbench/__init__.py turns it on).
"""
from .factory import KINDS, Filter, make_filter
from .sequence import run_sequence
from .state import GaussState, Innovation, SqrtGaussState, Track, failure_message, nis

__all__ = ["KINDS", "Filter", "GaussState", "Innovation", "SqrtGaussState", "Track",
           "failure_message", "make_filter", "nis", "run_sequence"]
