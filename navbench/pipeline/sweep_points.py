"""Sweep points, each a dict of config key -> value: a point's label and the keys of points."""

from __future__ import annotations


def label(point: dict) -> str:
    """'initial_errors.phi_z_deg=30, filter.kind=ekf' (empty for no point)."""
    return ", ".join(f"{k}={v}" for k, v in point.items())


def keys(points) -> list[str]:
    """The keys of the points, each once, in order of first appearance."""
    return list(dict.fromkeys(k for p in points for k in p))
