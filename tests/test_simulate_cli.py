"""`navbench simulate` writes unit-named CSVs that read back to the library's numbers."""

import subprocess
import sys

import numpy as np

from helpers import PAPER_BASE
from navbench.recordings import recording


def test_simulate_writes_truth_imu_and_track(tmp_path):
    out = tmp_path / "sim"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "navbench",
            "simulate",
            str(PAPER_BASE),
            "--out",
            str(out),
            "--set",
            "duration_s=400",
            "--set",
            "metrics.eval_start_s=0",
            "--set",
            "trajectory.segments=[{start_s: 0, end_s: 300}, "
            "{start_s: 300, end_s: 400, accel_east_mps2: 0.025, accel_north_mps2: 0.035}]",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    truth_head = (out / "truth.csv").read_text().splitlines()[0]
    assert truth_head == "t_s,lat_deg,lon_deg,h_m,vE_mps,vN_mps,vU_mps,pitch_deg,roll_deg,heading_deg"
    imu_head = (out / "imu.csv").read_text().splitlines()[0]
    assert imu_head.startswith("t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps")
    truth = np.loadtxt(out / "truth.csv", delimiter=",", skiprows=1)
    imu = np.loadtxt(out / "imu.csv", delimiter=",", skiprows=1, usecols=range(7))
    assert truth.shape == (4001, 10) and imu.shape[0] == 40000
    np.testing.assert_allclose(truth[-1, 4:6], [2.5, 3.5], atol=1e-9)
    np.testing.assert_allclose(truth[0, [1, 2, 9]], [45.7796, 126.6705, 30.0], rtol=1e-15)
    np.testing.assert_allclose(imu[:, 0], np.arange(1, 40001) / 100.0)
    assert (out / "track.png").stat().st_size > 10_000 and (out / "track.svg").exists()
    rec = recording.read(out)  # a recording (docs/recordings.md), checked as a replay reads it
    assert set(rec.tables) == {"imu", "reference", "beidou", "dvl", "bdfix"} and rec.meta.imu.rate_hz == 100.0
    np.testing.assert_array_equal(rec.tables["imu"].data, np.loadtxt(out / "imu.csv", delimiter=",", skiprows=1))
    ref = rec.tables["reference"]
    assert ref.columns[:10] == tuple(truth_head.split(",")) and len(ref.data) == 8001  # every 0.05 s fusion tick
    np.testing.assert_array_equal(ref.data[::2, :10], truth)  # truth.csv (10 Hz) at its epochs
