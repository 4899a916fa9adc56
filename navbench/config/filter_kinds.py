"""The filter kinds by name and the parameter record the UKF takes, without JAX: the config
accepts the names (config.sections), navbench.filters.factory builds each kind from its registry
entry (and adds kinds: `register`), navbench.filters.reference gives filterpy's counterpart
(docs/filters.md)."""

from __future__ import annotations

from dataclasses import dataclass

KINDS = ["ekf", "ckf", "srckf", "ukf"]  # for any model f, h (filters.factory.register adds to it)
ZERO_ERROR_KINDS = ["ekf_linear"]  # for error-state models, linearised at zero error


def names() -> tuple[str, ...]:
    """Every filter kind a config may name, the registered ones included."""
    return (*KINDS, *ZERO_ERROR_KINDS)


@dataclass(frozen=True)
class UkfParams:
    """The UKF's scaled sigma points (filters.ukf, Van der Merwe 2004): lambda = alpha^2 (n +
    kappa) - n, beta the prior's kurtosis term. (1, 0, 0) are the CKF's cubature points."""

    alpha: float = 1.0
    beta: float = 2.0
    kappa: float = 0.0


CUBATURE_POINTS = UkfParams(alpha=1.0, beta=0.0, kappa=0.0)
