"""The A-KIT logs' frames and timing, measured (docs/real-data.md, "A-KIT"): not a benchmark of
navbench, the evidence for the corrections navbench.imports.akit applies. Reads the trajectories
straight from a git copy of github.com/ansfl/A-KIT (the IMU of bfab8a0, the GT and DVL of both
bfab8a0 and 42af1b1) and prints one markdown table per question.

    .venv/bin/python -m bench.akit_frames GITDIR [TRAJECTORY ...]
"""

from __future__ import annotations

import io
import subprocess
import sys

import numpy as np

from navbench.imports import akit

OLD, NEW = "bfab8a0", "42af1b1"
EARTH_RATE = 7.292115e-5
GRAVITY = np.array([0.0, 0.0, 9.7946])  # NED, at the A-KIT site (32.8 N, depth 0-35 m)


def load(git: str, n: int, commit: str, kind: str) -> np.ndarray:
    text = subprocess.run(
        ["git", "-C", git, "show", f"{commit}:Data/Trajectory{n}/{kind}_trajectory{n}.csv"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return np.loadtxt(io.StringIO(text.partition("\n")[2]), delimiter=",", ndmin=2)


def corr(a, b) -> float:
    return float(np.corrcoef(a, b)[0, 1])


def lag(score, lags=np.arange(-300, 301) / 100) -> float:
    return float(lags[int(np.argmax([score(x) for x in lags]))])


def imu_lag(gt_t, rates, imu_t, gyro_z, window=(-np.inf, np.inf)) -> float:
    m = (gt_t > max(gt_t[0] + 3, window[0])) & (gt_t < min(gt_t[-1] - 3, window[1]))
    return lag(lambda x: corr(akit.window_mean(imu_t, gyro_z[:, None], gt_t[m] + x)[:, 0], rates[m, 2]))


def trajectory(git: str, n: int) -> dict:
    imu = load(git, n, OLD, "IMU")
    gt = {c: load(git, n, c, "GT") for c in (OLD, NEW)}
    dvl = {c: load(git, n, c, "DVL") for c in (OLD, NEW)}
    t, ti = np.arange(len(gt[NEW])) * 1.0, np.arange(len(imu)) / 100.0
    r, p, y = gt[NEW][:, 7:10].T
    rates, c_bn = akit.body_rates(t, r, p, y), akit.dcm(r, p, y)
    out = {
        "n": n,
        "rows": (len(imu), len(gt[NEW]), len(dvl[NEW])),
        "csv_step": (imu[1, 0] - imu[0, 0], gt[NEW][1, 0] - gt[NEW][0, 0]),
    }
    # the IMU's lag in the first, middle and last third: with the CSV times, and re-timed
    thirds = [(3, 130), (135, 265), (270, 396)]
    out["lag_csv"] = [imu_lag(gt[NEW][:, 0], rates, imu[:, 0], imu[:, 6], w) for w in thirds]
    out["lag_retimed"] = [imu_lag(t, rates, ti, imu[:, 6], w) for w in thirds]
    lag_i = imu_lag(t, rates, ti, imu[:, 6])
    out["imu_lag"] = lag_i
    m = (t > 3) & (t < 395)
    g = akit.window_mean(ti - lag_i, imu[:, 4:7], t[m])
    f = akit.window_mean(ti - lag_i, imu[:, 1:4], t[m])
    for c in (OLD, NEW):  # the raw axes against each GT version
        rr, pp, yy = gt[c][:, 7:10].T
        cc = akit.dcm(rr, pp, yy)[m]
        a_n = np.gradient(gt[c][:, 4:7], t, axis=0)[m]
        f_b = np.einsum("kji,kj->ki", cc, a_n - GRAVITY)
        w_ie = np.column_stack([np.cos(gt[NEW][m, 2]), 0 * t[m], -np.sin(gt[NEW][m, 2])]) * EARTH_RATE
        w_b = akit.body_rates(t, rr, pp, yy)[m] + np.einsum("kji,kj->ki", cc, w_ie)
        out[f"acc_{c}"] = [corr(f[:, i], f_b[:, i]) for i in range(3)]
        out[f"gyro_{c}"] = [corr(g[:, i], w_b[:, i]) for i in range(3)]
    # where the IMU is: the accelerometers' rotational terms (angular acceleration and centripetal)
    # against the GT's point, and the centripetal sign of the corrected y axis
    w = akit.window_mean(ti - lag_i, imu[:, 4:7] * akit.AXIS_SIGNS, t)
    f_c = akit.window_mean(ti - lag_i, imu[:, 1:4] * akit.AXIS_SIGNS, t)
    f_gt = np.einsum("kji,kj->ki", c_bn, np.gradient(gt[NEW][:, 4:7], t, axis=0) - GRAVITY)
    out["imu_from_gt"] = arm_fit(f_c - f_gt, skew(np.gradient(w, t, axis=0)) + skew(w) @ skew(w), m)
    v_b = np.einsum("kji,kj->ki", c_bn, gt[NEW][:, 4:7])
    a = np.column_stack(
        [-GRAVITY[2] * np.sin(r) * np.cos(p), w[:, 2] * v_b[:, 0], np.gradient(v_b[:, 1], t), 1 + 0 * t]
    )
    out["centripetal"] = np.linalg.lstsq(a[m], f_c[m, 1], rcond=None)[0][1]
    out |= _dvl(imu, gt, dvl, t, ti, lag_i, m, c_bn, rates)
    out |= _versions(gt, dvl)
    noise = np.std(np.diff(imu[:, 1:7], axis=0), axis=0) / np.sqrt(2) * np.sqrt(0.01)
    out["arw"], out["vrw"] = np.rad2deg(noise[3:]) * 60, noise[:3] / 9.80665
    return out


def _dvl(imu, gt, dvl, t, ti, lag_i, m, c_bn, rates) -> dict:
    """The DVL: its lag (forward velocity at the IMU), axes (turned by the GT's attitude, against the
    GT's NED velocity), lever arm from the IMU, lateral residual (raw against the GT's point; corrected)."""
    r, p, y = gt[NEW][:, 7:10].T
    v_b = np.einsum("kji,kj->ki", c_bn, gt[NEW][:, 4:7])
    out = {}
    lat, lon, h, v_imu = akit.at_imu(gt[NEW][:, 2], gt[NEW][:, 1], gt[NEW][:, 3], gt[NEW][:, 4:7], c_bn, rates)
    vb_imu = np.einsum("kji,kj->ki", c_bn, v_imu)
    fwd = lambda x: akit.at_the_imu(dvl[NEW][:, 1:4], ti - lag_i, imu[:, 4:7] * akit.AXIS_SIGNS, t + x)[:, 0]  # noqa: E731
    lag_d = lag(lambda x: corr(fwd(x)[m], np.interp(t[m] + x, t, vb_imu[:, 0])))
    out["dvl_lag"] = lag_d
    td = t + lag_d
    c_d = akit.dcm(*(np.interp(td, t, a) for a in (r, p, np.unwrap(y))))
    v_dn = np.einsum("kij,kj->ki", c_d, dvl[NEW][:, 1:4])
    v_gn = np.column_stack([np.interp(td, t, gt[NEW][:, 4 + i]) for i in range(3)])
    out["dvl_ned"] = [corr(v_dn[m, i], v_gn[m, i]) for i in range(3)]
    w_d = akit.window_mean(ti - lag_i, imu[:, 4:7] * akit.AXIS_SIGNS, td)
    at = lambda v: np.column_stack([np.interp(td, t, v[:, i]) for i in range(3)])  # noqa: E731
    out["dvl_from_imu"] = arm_fit(dvl[NEW][:, 1:4] - at(vb_imu), skew(w_d), m)
    corrected = akit.at_the_imu(dvl[NEW][:, 1:4], ti - lag_i, imu[:, 4:7] * akit.AXIS_SIGNS, td) - at(vb_imu)
    out["lateral_rms"] = ((dvl[NEW][:, 1:4] - at(v_b))[m, 1].std(), corrected[m, 1].std())
    return out


def _versions(gt, dvl) -> dict:
    """How the two versions of the DVL (a rotation) and of the GT differ."""
    out = {}
    rot = np.linalg.lstsq(dvl[OLD][:, 1:4], dvl[NEW][:, 1:4], rcond=None)[0].T
    out["dvl_old_new_deg"] = np.rad2deg([rot[2, 1], rot[0, 2], rot[1, 0]])  # about x, y, z
    d = gt[NEW] - gt[OLD]
    out["gt_old_new"] = (
        np.abs(gt[NEW][:, 1] - gt[OLD][:, 2]).max(),
        np.abs(gt[NEW][:, 8] + gt[OLD][:, 8]).max(),
        np.abs(np.angle(np.exp(1j * d[:, 9]))).max(),
        np.abs(d[:, [3, 4, 5, 6, 7]]).max(),
    )
    return out


def skew(v):
    """[v x] of each row of v (N, 3)."""
    o, (x, y, z) = 0 * v[:, 0], v.T
    return np.stack([np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2)


def arm_fit(residual, matrices, m):
    """The lever arm r (3,) of residual = matrices @ r (their means removed) over the rows m."""
    res = residual[m] - residual[m].mean(0)
    return np.linalg.lstsq(matrices[m].reshape(-1, 3), res.reshape(-1), rcond=None)[0]


def _row(*cells) -> str:
    return "| " + " | ".join(cells) + " |"


def fmt(values, f="{:+.2f}") -> str:
    return " ".join(f.format(v) for v in values)


def main(git: str, ns: list[int]) -> None:
    rows = [trajectory(git, n) for n in ns]
    print("\n## Rows and the Time column (s between rows: IMU, GT)\n")
    print(_row("traj", "IMU, GT, DVL rows", "CSV steps")), print(_row(*["---"] * 3))
    for o in rows:
        print(_row(str(o["n"]), ", ".join(map(str, o["rows"])), fmt(o["csv_step"], "{:.9f}")))
    print("\n## The IMU's lag against the GT (s; thirds of the run): with the CSV times, re-timed at 0.01 s / 1 s\n")
    print(_row("traj", "CSV times", "re-timed", "whole run")), print(_row(*["---"] * 4))
    for o in rows:
        print(_row(str(o["n"]), fmt(o["lag_csv"]), fmt(o["lag_retimed"]), f"{o['imu_lag']:+.2f}"))
    print(
        f"\n## The raw IMU axes (x, y, z) against the GT's specific force and body rates: correlation, "
        f"GT of {NEW} and of {OLD}\n"
    )
    print(_row("traj", f"acc {NEW}", f"gyro {NEW}", f"acc {OLD}", f"gyro {OLD}")), print(_row(*["---"] * 5))
    for o in rows:
        print(_row(str(o["n"]), *(fmt(o[k]) for k in (f"acc_{NEW}", f"gyro_{NEW}", f"acc_{OLD}", f"gyro_{OLD}"))))
    print(
        "\n## Where the IMU is: its offset from the GT's point (m, FRD) from the accelerometers' rotational "
        "terms; the corrected y accelerometer's coefficient on the centripetal acceleration w_z v_x (1: right)\n"
    )
    print(_row("traj", "IMU from GT", "centripetal")), print(_row(*["---"] * 3))
    for o in rows:
        print(_row(str(o["n"]), fmt(o["imu_from_gt"]), f"{o['centripetal']:+.2f}"))
    print(
        f"\n## The DVL ({NEW}): lag (s), its velocity turned by the GT's attitude against the GT's NED velocity, "
        "its lever arm from the IMU (m, FRD), the lateral residual (m/s rms): raw against the GT's point, "
        "corrected (at the IMU) against the reference at the IMU\n"
    )
    print(_row("traj", "lag", "corr N E D", "DVL from IMU", "lateral rms")), print(_row(*["---"] * 5))
    for o in rows:
        print(
            _row(
                str(o["n"]),
                f"{o['dvl_lag']:+.2f}",
                fmt(o["dvl_ned"], "{:.3f}"),
                fmt(o["dvl_from_imu"]),
                fmt(o["lateral_rms"], "{:.3f}"),
            )
        )
    print(
        f"\n## {OLD} against {NEW}: GT (max |lon_new - lat_old| rad, |pitch_new + pitch_old|, |yaw difference|, "
        "other columns), DVL (the rotation old -> new, deg about x, y, z); IMU noise (ARW deg/sqrt h, VRW g0/sqrt Hz)\n"
    )
    print(_row("traj", "GT", "DVL rotation", "ARW x y z", "VRW x y z")), print(_row(*["---"] * 5))
    for o in rows:
        print(
            _row(
                str(o["n"]),
                fmt(o["gt_old_new"], "{:.1e}"),
                fmt(o["dvl_old_new_deg"], "{:+.3f}"),
                fmt(o["arw"], "{:.3f}"),
                fmt(o["vrw"], "{:.1e}"),
            )
        )


if __name__ == "__main__":
    main(sys.argv[1], [int(a) for a in sys.argv[2:]] or list(range(1, 14)))
