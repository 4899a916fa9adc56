"""Gaussian filters as pure JAX functions: EKF, CKF (paper sec. 2.4), SR-CKF, UKF.

See docs/filters.md. Float64 throughout.
"""
import jax

jax.config.update("jax_enable_x64", True)

from .factory import KINDS, Filter, make_filter  # noqa: E402
from .sequence import run_sequence  # noqa: E402
from .state import GaussState, Innovation, SqrtGaussState, Track, failure_message, nis  # noqa: E402

__all__ = ["KINDS", "Filter", "GaussState", "Innovation", "SqrtGaussState", "Track",
           "failure_message", "make_filter", "nis", "run_sequence"]
