"""What a run leaves behind, as plain arrays (no I/O): metrics and the decimated series.

The series (one row per record time, metrics.record_interval_s apart; file format in
docs/series.md) holds the truth, the estimate, the North/East/position errors with their
1-sigma bounds from the fused covariance, every error state estimated beside its true value
where the simulation knows it, and the NEES of the navigation states.
"""

from __future__ import annotations

import numpy as np

from navbench.config import Experiment
from navbench.fusion.runner import RunResult
from navbench.models import error_state as es
from navbench.physics import attitude, earth
from navbench.scoring import metrics
from navbench.sensors.simulation import Streams, true_error_states

# stored as float64 (docs/series.md): the record times and the absolute latitudes and longitudes,
# which float32 would round by up to 0.3 m (a 126.7 deg longitude's spacing is 7.6e-6 deg)
FLOAT64_KEYS = frozenset({"t_s", "truth_lat_deg", "truth_lon_deg", "est_lat_deg", "est_lon_deg"})


def stored(ser: dict) -> dict[str, np.ndarray]:
    """The series as series.npz holds it: FLOAT64_KEYS as float64, every other array as float32
    (errors, sigmas, velocities, headings, error states: float32's relative rounding of 2^-24
    is far below a millimetre or its unit's equivalent; measured maxima in docs/series.md)."""
    return {k: np.asarray(v, dtype=np.float64 if k in FLOAT64_KEYS else np.float32) for k, v in ser.items()}


def _heading_deg(x, q):
    """The heading of the corrected attitude (es.corrected_attitude; the SINS's own in closed loop)."""
    from navbench.lazy_jax import jax

    c_bn = jax.vmap(es.corrected_attitude)(x, attitude.quat_to_dcm(q))
    return np.mod(np.rad2deg(np.asarray(attitude.dcm_to_euler(c_bn)[2])), 360.0)


def series(exp: Experiment, r: RunResult, s: Streams) -> dict[str, np.ndarray]:
    """The decimated series of a run (see docs/series.md for every key)."""
    rec, truth, t = r.records, r.truth_records, r.t_record_s
    x, P = rec["x"], rec["P"]
    lat, lon, v = (np.asarray(a) for a in es.corrected(x, rec["lat"], rec["lon"], rec["v"]))
    north, east, pos = metrics.position_errors(lat, lon, truth.lat, truth.lon)
    r_m, r_n = (np.asarray(a) for a in earth.radii(truth.lat))
    out = {
        "t_s": t,
        "truth_lat_deg": np.rad2deg(truth.lat),
        "truth_lon_deg": np.rad2deg(truth.lon),
        "truth_vE_mps": truth.v_n[:, 0],
        "truth_vN_mps": truth.v_n[:, 1],
        "truth_heading_deg": np.mod(np.rad2deg(truth.euler[:, 2]), 360.0),
        "est_lat_deg": np.rad2deg(lat),
        "est_lon_deg": np.rad2deg(lon),
        "est_vE_mps": v[:, 0],
        "est_vN_mps": v[:, 1],
        "est_heading_deg": _heading_deg(x, rec["q"]),
        "north_error_m": north,
        "east_error_m": east,
        "position_error_m": pos,
        "north_sigma_m": np.sqrt(P[:, es.DLAT, es.DLAT]) * r_m,
        "east_sigma_m": np.sqrt(P[:, es.DLON, es.DLON]) * r_n * np.cos(truth.lat),
        "nees": metrics.nees(rec, truth),
    }
    estimate = x.copy()
    estimate[:, es.ACC] += rec["bias_a"][
        :, : es.ACC.stop - es.ACC.start
    ]  # fed-back IMU biases: compensation + residual
    estimate[:, es.GYRO] += rec["bias_g"]
    sigma = np.sqrt(np.diagonal(P, axis1=1, axis2=2))
    truths = true_error_states(exp, s, t)
    for j, name in enumerate(es.STATE_NAMES):
        out[f"est_{name}"] = estimate[:, j]
        out[f"sigma_{name}"] = sigma[:, j]
        if name in truths:
            out[f"true_{name}"] = truths[name]
    cum = rec.get("nis")
    if (
        cum is not None and cum.ndim == 3
    ):  # each record interval's NIS sum and update count (navbench.scoring.consistency)
        per = np.diff(cum, axis=0, prepend=np.zeros((1,) + cum.shape[1:]))
        for j, sensor in enumerate(r.aiding):
            out[f"nis_{sensor.key}"], out[f"nis_updates_{sensor.key}"] = per[:, j, 0], per[:, j, 1]
    sensor_names = es.STATE_NAMES[es.NAV.stop :]
    # a replay's reference, or a sensor out over the whole run, may not know them
    if all(n in truths and np.isfinite(truths[n]).all() for n in sensor_names):
        out["nees_17"] = metrics.nees_all(
            rec, truth, np.column_stack([truths[n] for n in sensor_names]), estimate[:, es.NAV.stop :]
        )
    return out


def mean_nis(exp: Experiment, r: RunResult, start_s: float) -> dict:
    """mean_nis_<sensor> of the updates of each aiding sensor that ran (RunResult.aiding) from
    start_s (the records' cumulative sums), with the 95 % chi-square band of that many independent
    updates of its dim rows, and the count (nis_updates_<sensor>)."""
    out = {}
    cum = r.records.get("nis")
    if cum is None or cum.ndim != 3:
        return out
    before = r.t_record_s < start_s - 1e-9
    base = cum[np.flatnonzero(before)[-1]] if before.any() else np.zeros(cum.shape[1:])
    total = cum[-1] - base
    for j, sensor in enumerate(r.aiding):
        n = int(round(total[j, 1]))
        out[f"mean_nis_{sensor.key}"] = float(total[j, 0] / n) if n else None
        out[f"mean_nis_{sensor.key}_band"] = metrics.chi2_band(sensor.dim, n) if n else None
        out[f"nis_dim_{sensor.key}"] = sensor.dim
        out[f"nis_updates_{sensor.key}"] = n
    return out


def run_metrics(exp: Experiment, r: RunResult, ser: dict) -> dict:
    """The table metrics over every tick from eval_start_s, velocity, heading and final error-state
    errors (metrics.state_metrics), the case counts, the mean NEES of
    the 7 navigation and all 17 states with their 95 % chi-square bands (for the series'
    effective number of independent records, metrics.effective_samples), and health: diverged
    when a filter failed or by metrics.divergence, with the time and the reason."""
    cfg = exp.metrics
    m = metrics.table_metrics(r.t_s, r.lat, r.lon, r.truth_lat, r.truth_lon, cfg.eval_start_s)
    m.update(metrics.state_metrics(ser, cfg.eval_start_s))
    window = ser["t_s"] >= cfg.eval_start_s
    for key, dim in (("nees", 7), ("nees_17", 17)) if "nees_17" in ser else (("nees", 7),):
        values = ser[key][window]
        name = "mean_nees_7" if dim == 7 else "mean_nees_17"
        m[name] = float(np.mean(values))
        m[f"{name}_band"] = metrics.chi2_band(dim, metrics.effective_samples(values))
    m["mean_nees"] = m["mean_nees_7"]
    m.update(mean_nis(exp, r, cfg.eval_start_s))
    m["nees_in_band"] = bool(m["mean_nees_7_band"][0] <= m["mean_nees_7"] <= m["mean_nees_7_band"][1])
    when, reason = metrics.divergence(
        ser["t_s"],
        ser["position_error_m"],
        ser["nees"],
        cfg.eval_start_s,
        cfg.divergence_error_m,
        cfg.divergence_nees,
        cfg.divergence_window_s,
        cfg.divergence_nees_from_s,
    )
    failure = r.failure or reason
    diverged_at = when if not r.failure else None
    return {
        "metrics": m,
        "cases": r.cases,
        "fusion_tick_s": r.tick_s,
        "diverged": bool(failure),
        "failure": failure,
        "diverged_at_s": diverged_at,
    }
