"""The filter kinds by name, without JAX: the config accepts them (config.sections), and
navbench.filters.factory builds each one (docs/filters.md)."""

KINDS = ("ekf", "ckf", "srckf", "ukf")  # for any model f, h
ZERO_ERROR_KINDS = ("ekf_linear",)  # for error-state models, linearised at zero error
