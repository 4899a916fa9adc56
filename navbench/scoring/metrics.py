"""Error metrics of the paper's Tables 2 and 3, plus RMSE, final error, NEES/NIS bands and divergence."""

from __future__ import annotations

import numpy as np
from scipy.stats import chi2

from navbench.models import error_state as es
from navbench.physics import attitude, earth


def signed_max(x: np.ndarray) -> float:
    """The signed value of largest magnitude (the paper's "maximal error")."""
    return float(x[np.argmax(np.abs(x))])


def position_errors(lat, lon, truth_lat, truth_lon):
    """North, East and horizontal position errors (m), computed minus true."""
    north, east = (np.asarray(a) for a in earth.north_east_error_m(lat, lon, truth_lat, truth_lon))
    return north, east, np.hypot(north, east)


def table_metrics(t_s, lat, lon, truth_lat, truth_lon, eval_start_s: float) -> dict:
    """Maximal North / East / position error over t >= eval_start_s, with RMSE and final error."""
    north, east, pos = position_errors(lat, lon, truth_lat, truth_lon)
    w = np.asarray(t_s) >= eval_start_s - 1e-9
    return {
        "max_north_error_m": signed_max(north[w]),
        "max_east_error_m": signed_max(east[w]),
        "max_position_error_m": float(np.max(pos[w])),
        "rmse_position_m": float(np.sqrt(np.mean(pos[w] ** 2))),  # the DRMS (2DRMS: twice it)
        "final_position_error_m": float(pos[-1]),
        "cep50_m": float(np.percentile(pos[w], 50.0)),  # the horizontal error's percentiles over the window
        "cep95_m": float(np.percentile(pos[w], 95.0)),
    }


def state_metrics(ser: dict, eval_start_s: float) -> dict:
    """Beyond position, from a run's series (navbench.scoring.series) over t >= eval_start_s: the
    horizontal velocity error |v_hat - v| and the heading error (estimate minus truth, wrapped
    to +-180 deg; signed maximum as for north and east), maximum and RMS; and each error state's
    estimation error (estimate minus truth) at the last record, where the truth is known."""
    w = np.asarray(ser["t_s"]) >= eval_start_s - 1e-9
    with np.errstate(over="ignore", invalid="ignore"):  # a diverged run: inf or NaN, no warning
        return _state_metrics(ser, w)


def _state_metrics(ser: dict, w: np.ndarray) -> dict:
    dv = np.hypot(ser["est_vE_mps"] - ser["truth_vE_mps"], ser["est_vN_mps"] - ser["truth_vN_mps"])[w]
    heading = (np.asarray(ser["est_heading_deg"] - ser["truth_heading_deg"])[w] + 180.0) % 360.0 - 180.0
    out = {
        "max_velocity_error_mps": float(np.max(dv)),
        "rmse_velocity_mps": float(np.sqrt(np.mean(dv**2))),
        "max_heading_error_deg": signed_max(heading),
        "rmse_heading_deg": float(np.sqrt(np.mean(heading**2))),
    }
    for key in ser:
        if key.startswith("true_"):
            name = key.removeprefix("true_")
            out[f"final_error_{name}"] = float(ser[f"est_{name}"][-1] - ser[key][-1])
    return out


def nav_estimation_error(records: dict, truth) -> np.ndarray:
    """Estimation error x_hat - x of the 7 navigation error states at every record (records, 7):
    d lat, d lon, dvE, dvN, phi, the fused estimate X_f (its navigation part is zero in closed
    loop) minus the true error of the SINS (SINS minus truth, phi read from C_n^n' = C_b^n' C_n^b,
    eq. 1). The one sign convention of every NEES (docs/model.md, "Consistency")."""
    x = records["x"]
    c_bn = np.asarray(attitude.quat_to_dcm(records["q"]))
    c_nb_true = np.swapaxes(
        np.asarray(attitude.euler_to_dcm(truth.euler[:, 0], truth.euler[:, 1], truth.euler[:, 2])), -1, -2
    )
    phi = np.asarray(es.error_angles(c_bn @ c_nb_true))
    dlat = records["lat"] - truth.lat
    dlon = np.mod(records["lon"] - truth.lon + np.pi, 2 * np.pi) - np.pi
    dv = records["v"][:, :2] - truth.v_n[:, :2]
    return x[:, es.NAV] - np.column_stack([dlat, dlon, dv, phi])


def nees(records: dict, truth) -> np.ndarray:
    """Normalised estimation error squared of the 7 navigation states at every record."""
    e = nav_estimation_error(records, truth)
    p = records["P"][:, es.NAV, es.NAV]
    return np.einsum("ki,ki->k", e, np.linalg.solve(p, e[..., None])[..., 0])


def nees_all(records: dict, truth, true_sensor_states: np.ndarray, estimated_sensor_states: np.ndarray) -> np.ndarray:
    """NEES of all 17 states at every record against the full fused P: the estimation error
    x_hat - x of the navigation states (nav_estimation_error) and of the 10 sensor states
    (estimate minus truth, records x 10), one sign convention for all 17."""
    e = np.column_stack([nav_estimation_error(records, truth), estimated_sensor_states - true_sensor_states])
    return _normalised_square(e, records["P"])


def _normalised_square(e, p):
    """e^T P^-1 e per record, solved on the correlation matrix (P's scales span 1e-13 to 1e3)."""
    d = np.sqrt(np.diagonal(p, axis1=1, axis2=2))
    es_, c = e / d, p / (d[:, :, None] * d[:, None, :])
    return np.einsum("ki,ki->k", es_, np.linalg.solve(c, es_[..., None])[..., 0])


def effective_samples(x: np.ndarray) -> float:
    """The number of independent samples a correlated series x is worth, N / (1 + 2 sum rho_k),
    the autocorrelations summed up to the first that is not positive (Geyer's initial sequence)."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n, var = len(x), float(np.dot(x, x))
    if n < 3 or var == 0.0:
        return float(n)
    f = np.fft.rfft(x, 2 * n)
    rho = np.fft.irfft(f * np.conj(f))[:n] / var
    stop = int(np.argmax(rho[1:] <= 0.0)) + 1 if np.any(rho[1:] <= 0.0) else n
    return float(min(n, n / (1.0 + 2.0 * np.sum(rho[1:stop]))))


def chi2_band(dim: int, samples: float, level: float = 0.95) -> list[float]:
    """The two-sided `level` band of the mean of `samples` independent chi-square(dim) values:
    chi2.ppf((1 -+ level) / 2, dim N) / N (Bar-Shalom's time-average NEES/NIS test)."""
    n = max(samples, 1.0)
    return [float(chi2.ppf((1.0 - level) / 2.0, dim * n) / n), float(chi2.ppf((1.0 + level) / 2.0, dim * n) / n)]


def divergence(
    t_s,
    position_error_m,
    nees_7,
    start_s: float,
    max_error_m: float,
    max_nees: float,
    window_s: float,
    nees_start_s: float = 0.0,
) -> tuple[float | None, str]:
    """The first time from start_s at which the position error exceeds max_error_m, or (from
    max(start_s, nees_start_s): after the convergence transient) the NEES of the navigation
    states stays above max_nees for window_s (records t_s), with the reason; (None, "") when
    neither happens."""
    t, err, nees_ = (np.asarray(a, dtype=float) for a in (t_s, position_error_m, nees_7))
    w = t >= start_s - 1e-9
    t, err, nees_ = t[w], err[w], nees_[w]
    nees_ = np.where(t >= nees_start_s - 1e-9, nees_, 0.0)  # before nees_start_s: not counted
    found = []
    if np.any(err > max_error_m):
        k = int(np.argmax(err > max_error_m))
        found.append(
            (t[k], f"position error {err[k]:.4g} m above divergence_error_m ({max_error_m:g}) at t = {t[k]:g} s")
        )
    high = ~(nees_ <= max_nees)  # NaN counts as high
    start = None
    for k in range(len(t)):
        if not high[k]:
            start = None
            continue
        start = t[k] if start is None else start
        if t[k] - start >= window_s - 1e-9:
            found.append(
                (
                    start,
                    f"NEES of the navigation states above divergence_nees ({max_nees:g}) for "
                    f"{window_s:g} s from t = {start:g} s",
                )
            )
            break
    if not found:
        return None, ""
    return min(found, key=lambda f: f[0])
