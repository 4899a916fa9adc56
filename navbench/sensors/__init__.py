"""Sensor models: ideal signals from the truth, then their error models (paper section 2, 4).

The aiding sensors a row may list are registered in navbench.sensors.registry (AIDING), which
this package does not import: its modules without JAX (noise, draws) import without it.
"""
