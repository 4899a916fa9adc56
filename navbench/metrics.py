"""Error metrics of the paper's Tables 2 and 3, plus RMSE, final error and NEES."""

from __future__ import annotations

import numpy as np

from navbench import attitude, earth
from navbench.models import error_state as es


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
        "rmse_position_m": float(np.sqrt(np.mean(pos[w] ** 2))),
        "final_position_error_m": float(pos[-1]),
    }


def nav_error_state(records: dict, truth) -> np.ndarray:
    """True error of the estimate (records, 7): d lat, d lon, dvE, dvN, phi, where the estimate
    is the SINS corrected by the fused error state X_f (X_f's navigation part is zero in
    closed loop), and phi is read from C_n^n' = C_b^n' C_n^b (eq. 1)."""
    x = records["x"]
    c_bn = np.asarray(attitude.quat_to_dcm(records["q"]))
    c_nb_true = np.swapaxes(np.asarray(attitude.euler_to_dcm(truth.euler[:, 0], truth.euler[:, 1], truth.euler[:, 2])), -1, -2)
    phi = np.asarray(es.error_angles(c_bn @ c_nb_true))
    dlat = records["lat"] - truth.lat
    dlon = np.mod(records["lon"] - truth.lon + np.pi, 2 * np.pi) - np.pi
    dv = records["v"][:, :2] - truth.v_n[:, :2]
    return np.column_stack([dlat, dlon, dv, phi]) - x[:, es.NAV]


def nees(records: dict, truth) -> np.ndarray:
    """Normalised estimation error squared of the 7 navigation states at every record."""
    e = nav_error_state(records, truth)
    p = records["P"][:, es.NAV, es.NAV]
    return np.einsum("ki,ki->k", e, np.linalg.solve(p, e[..., None])[..., 0])
