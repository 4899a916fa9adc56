"""The consistency of a table line across its Monte Carlo runs, from their series.npz
(navbench.scoring.consistency): the ensemble NEES and NIS against their chi-square bands for N
runs, and each state's mean normalised squared error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from navbench.report.records import EnsembleConsistency
from navbench.report.results import open_series, read_series


def _common_keys(rs: list[dict]) -> list[str] | None:
    """The sorted keys every run's series.npz holds; None where a run has none."""
    names = None
    for r in rs:
        if not (Path(r["_folder"]) / "series.npz").is_file():
            return None
        with open_series(r["_folder"]) as data:
            names = set(data.files) if names is None else names & set(data.files)
    return sorted(names)


def _stacked(rs: list[dict], keys: list[str]) -> dict[str, np.ndarray]:
    """The series of each key over the runs, (runs, records), cut to the shortest run."""
    ser = [read_series(r["_folder"], keys) for r in rs]
    n = min(len(x["t_s"]) for x in ser)
    return {k: np.stack([x[k][:n] for x in ser]).astype(float) for k in keys}


def ensemble_consistency(rs: list[dict], start_s: float) -> EnsembleConsistency | None:
    """The consistency of one table line across its runs, scored over t >= start_s: the ensembles
    "nees_7", "nees_17" (where the series hold it: not a replay without true sensor errors) and
    "nis_<sensor>", and the normalised squared errors of the north and east position and velocity,
    the heading against phi_z's sigma, and the sensor states whose truth the series hold. None
    when a run has no series.npz or its series lack the 7-state NEES."""
    from navbench.scoring import consistency

    names = _common_keys(rs)
    if names is None or not {"t_s", "nees"} <= set(names):
        return None
    sensors = [k.removeprefix("nis_updates_") for k in names if k.startswith("nis_updates_")]
    states = [k.removeprefix("true_") for k in names if k.startswith("true_")]
    full = "nees_17" in names  # a replay without the true sensor errors has the 7-state NEES only
    navigation = consistency.NAVIGATION_KEYS if set(consistency.NAVIGATION_KEYS) <= set(names) else ()
    keys = ["t_s", "nees", *(["nees_17"] if full else []), "north_error_m", "north_sigma_m", "east_error_m"]
    keys += ["east_sigma_m", *navigation, *(f"nis_{s}" for s in sensors), *(f"nis_updates_{s}" for s in sensors)]
    keys += [f"{p}_{s}" for s in states for p in ("est", "true", "sigma")]
    stack = _stacked(rs, keys)
    scored = stack["t_s"][0] >= start_s - 1e-9
    ensembles = {"nees_7": consistency.ensemble_nees(stack["nees"], 7, scored)}
    if full:
        ensembles["nees_17"] = consistency.ensemble_nees(stack["nees_17"], 17, scored)
    for s in sensors:
        dims = {r["metrics"].get(f"nis_dim_{s}") for r in rs} - {None}
        if len(dims) == 1:
            nis, updates = stack[f"nis_{s}"], stack[f"nis_updates_{s}"]
            ensembles[f"nis_{s}"] = consistency.ensemble_nis(nis, updates, dims.pop(), scored)
    normalised = {
        f"{axis}_position": consistency.normalised_squared_errors(
            stack[f"{axis}_error_m"], stack[f"{axis}_sigma_m"], scored
        )
        for axis in ("north", "east")
    }
    if navigation:
        normalised.update(consistency.navigation_normalised(stack, scored))
    for s in states:
        errors = stack[f"est_{s}"] - stack[f"true_{s}"]
        normalised[s] = consistency.normalised_squared_errors(errors, stack[f"sigma_{s}"], scored)
    return EnsembleConsistency(ensembles, normalised)
