"""Sensor models: ideal signals from the truth, then their error models (paper section 2, 4)."""
