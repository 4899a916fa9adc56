"""`navbench import onavdata` (issue 21 item 5, docs/real-data.md) on a small synthetic drive in
the HGuide n380's own CSV format, written here from a simulated recording: the import replays as
the recording it was made from; every bad drive is refused in one line and leaves nothing."""

import zipfile

import numpy as np
import pytest
import yaml

from helpers import PAPER_BASE, SMALL_ERRORS, assert_import_refused, navbench, scored
from navbench.imports import onavdata
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording

T0 = 100.0  # the synthetic drive's SystemTov at the recording's t = 0

HEAD = {
    "attitude": "SystemTov,GpsTov,EulerAttitude[0],EulerAttitude[1],EulerAttitude[2],EulerAttitudeStdv[0],"
    "EulerAttitudeStdv[1],EulerAttitudeStdv[2],\t\t\t\tInsGnssBIT.InsMode",
    "position": "SystemTov,GpsTov,Latitude,Longitude,AltitudeAboveEllipsoid,InsGnssBIT.InsMode, StdvNED[0],StdvNED[1]",
    "velocity": "SystemTov,GpsTov,VelocityNED[0],VelocityNED[1],VelocityNED[2],InsGnssBIT.InsMode",
    "imu-nav": "SystemTov,DeltaTheta[0],DeltaTheta[1],DeltaTheta[2],DeltaVelocity[0],DeltaVelocity[1],"
    "DeltaVelocity[2],InsGnssBIT.InsMode",
    "gnss-pvt": "SystemTov,GpsTov,GnssLatitude,GnssLongitude,GnssStdvLat,GnssStdvLon",
}


def _n380(rec, folder):
    """The recording rec as an n380 drive: IMU increments in the n380's axes, the reference as its
    INS solution (two non-navigation epochs first, as the log has), the fixes as its PVT."""
    ref = recording.read_csv(rec / "reference.csv")
    imu = recording.read_csv(rec / "imu.csv")
    fix = recording.read_csv(rec / "bdfix.csv")
    r = {c: ref.data[:, j] for j, c in enumerate(ref.columns)}
    t = np.concatenate([[-1.0, -1.0], r["t_s"] + T0])
    mode = np.concatenate([[1, 1], np.full(len(r["t_s"]), onavdata.NAVIGATION_MODE)])

    def pad(x):
        return np.concatenate([[0.0, 0.0], x])

    sigma = np.full(len(t), np.deg2rad(0.1))
    cols = {
        "attitude": [t, t, pad(r["roll_rad"]), pad(r["pitch_rad"]), pad(r["heading_rad"]), sigma, sigma, sigma, mode],
        "position": [t, t, pad(r["lat_rad"]), pad(r["lon_rad"]), pad(r["h_m"]), mode, t * 0 + 0.3, t * 0 + 0.3],
        "velocity": [t, t, pad(r["vN_mps"]), pad(r["vE_mps"]), -pad(r["vU_mps"]), mode],
    }
    raw = imu.data[:, 1:].reshape(-1, 2, 3) @ np.array(onavdata.MOUNTING)  # RFU = M @ raw, M orthonormal
    cols["imu-nav"] = [imu.data[:, 0] + T0, *raw.reshape(-1, 6).T, np.full(len(imu.data), 4.0)]
    f = {c: fix.data[:, j] for j, c in enumerate(fix.columns)}
    sigma_m = yaml.safe_load((rec / "recording.yaml").read_text())["streams"]["bdfix"]["noise"]["noise_m"]
    cols["gnss-pvt"] = [f["t_s"] + T0, f["t_s"] + T0, f["lat_rad"], f["lon_rad"], *(f["t_s"] * 0 + sigma_m,) * 2]
    folder.mkdir()
    for name, c in cols.items():
        lines = [HEAD[name]] + [",".join(repr(float(v)) for v in row) for row in np.column_stack(c)]
        with zipfile.ZipFile(folder / f"n380-{name}.csv.zip", "w") as z:
            z.writestr(f"n380-{name}.csv", "\n".join(lines) + "\n")
    return folder


EXACT = ["bdfix.noise_m=0"]  # fixes without noise: the import measures a lever arm of 0 exactly


@pytest.fixture
def drive(recorded, tmp_path):
    return recorded(EXACT), _n380(recorded(EXACT), tmp_path / "drive")


def _replay(folder, tmp_path):
    over = [
        "duration_s=59",
        "metrics.eval_start_s=0",
        "sensors=[bdfix]",
        "monte_carlo_draws=[initial_errors]",
        f"recording={folder}",
        *SMALL_ERRORS,
    ]
    exp = batch_file.load(PAPER_BASE, over)[0].exp
    return scored(exp, 0, *execute.run_inputs(exp, 0))


def test_an_imported_drive_replays_as_the_recording_it_was_made_from(drive, tmp_path, no_jax):
    """The import runs without JAX; its replay equals the original's within 1e-6 m (measured: within
    rounding of the time shift, 100 s added and taken off)."""
    rec, folder = drive
    proc = navbench("import", "onavdata", folder, "--out", tmp_path / "imported", env=no_jax)
    assert proc.returncode == 0 and proc.stdout.count("wrote ") == 4 and proc.stdout.count("measured: ") == 4, (
        proc.stderr
    )
    meta = yaml.safe_load((tmp_path / "imported" / "recording.yaml").read_text())
    assert meta["imu"]["mounting_rotation"] == onavdata.MOUNTING and meta["streams"]["bdfix"]["noise"]["noise_m"] == 0.0
    assert meta["lever_arms_m"]["gnss"] == [0.0, 0.0, 0.0]
    assert "not independent" in meta["provenance"] and "no licence" in meta["licence"]
    assert set(p.name for p in (tmp_path / "imported").iterdir()) == {
        "imu.csv",
        "reference.csv",
        "bdfix.csv",
        "recording.yaml",
    }
    imported, original = _replay(tmp_path / "imported", tmp_path), _replay(rec, tmp_path)
    assert set(imported) == set(original) - {"mean_nees_17"}  # no true sensor errors in a real log
    assert max(abs(imported[k] - original[k]) for k in imported if k.endswith("_m")) < 1e-6, {
        k: (imported[k], original[k]) for k in imported
    }


def test_the_import_measures_the_antenna_lever_arm(recorded, tmp_path):
    """Fixes taken 1.4 m aft and 0.3 m right of the IMU (simulated without noise) give that lever
    arm in recording.yaml, within the pitch and roll the measurement neglects (5 and 3 deg swings)."""
    folder = _n380(recorded(EXACT + ["bdfix.lever_arm_m=[0.3, -1.4, 0.0]"]), tmp_path / "drive")
    meta, _ = onavdata.convert(folder)
    np.testing.assert_allclose(meta["lever_arms_m"]["gnss"], [0.3, -1.4, 0.0], atol=0.011)


def _zap(name, fn):
    def damage(folder):
        path = folder / f"n380-{name}.csv.zip"
        with zipfile.ZipFile(path) as z:
            text = z.read(f"n380-{name}.csv").decode()
        path.unlink()
        if fn is not None:
            with zipfile.ZipFile(path, "w") as z:
                z.writestr(f"n380-{name}.csv", fn(text))

    return damage


BAD = {  # class: (damage, words of the one line)
    "a missing file": (_zap("velocity", None), ["n380-velocity.csv(.zip): file not found"]),
    "a missing column": (
        _zap("gnss-pvt", lambda s: s.replace("GnssStdvLon", "Other")),
        ["column GnssStdvLon: missing"],
    ),
    "not a number": (
        _zap("imu-nav", lambda s: s.replace("\n100.", "\nx100.", 1)),
        ["n380-imu-nav.csv.zip: cannot read"],
    ),
    "no navigation epoch": (
        _zap("attitude", lambda s: s.replace(",4.0\n", ",1.0\n")),
        ["no navigation epoch (InsMode 4)"],
    ),
    "other epochs": (
        _zap("position", lambda s: s.replace("\n100.", "\n100.5", 1)),
        ["column SystemTov: not the attitude"],
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_drive_is_refused_in_one_line_and_leaves_nothing(drive, tmp_path, case):
    damage, words = BAD[case]
    folder = drive[1]
    damage(folder)
    assert_import_refused("onavdata", folder, tmp_path / "imported", words)
