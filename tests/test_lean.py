"""Lean run folders (issue #14): `log.runs: first` writes the logs of run index 0 only, a reused
run is hard links to its source's files (no extra disk; damage to one shows in both, and verify
finds it), a link refused by the file system falls back to a copy, and series.npz holds float32
but for the record times and the absolute latitudes and longitudes."""

from __future__ import annotations

import errno
import json
import os

import numpy as np
import pytest

from helpers import PAPER_BASE, navbench, write_yaml
from navbench import store
from navbench.report import results
from navbench.scoring import series

SHORT = {
    "extends": str(PAPER_BASE),
    "duration_s": 120.0,
    "sensors": ["bd", "dvl"],
    "filter": {"kind": "ckf"},
    "metrics": {"eval_start_s": 0.0},
}
LOGS = {"log.mcap", "log.rrd"}


@pytest.fixture(scope="module")
def out(tmp_path_factory, env):
    """Two experiments of one config (lb's runs are reused from la's), 2 runs each, serial."""
    tmp = tmp_path_factory.mktemp("lean")
    cfgs = [write_yaml(tmp / f"{name}.yaml", {**SHORT, "name": name, "monte_carlo": 2}) for name in ("la", "lb")]
    proc = navbench("run", *cfgs, "--executor", "serial", "--out", tmp / "runs", env=env)
    assert proc.returncode == 0, proc.stderr
    return tmp / "runs"


def listed(folder) -> set[str]:
    return set(json.loads((folder / store.MARKER).read_text())["files"])


def test_log_runs_first_writes_the_logs_of_run_0_only(out):
    for exp in ("la", "lb"):
        first, second = out / exp / f"{exp}_r000", out / exp / f"{exp}_r001"
        assert LOGS <= {p.name for p in first.iterdir()} and LOGS <= listed(first)
        assert not LOGS & {p.name for p in second.iterdir()} and not LOGS & listed(second)
        assert {"series.npz", "config.yaml"} <= listed(second)  # every run keeps its series and metrics


def test_a_reused_run_is_hard_links_and_takes_no_extra_disk(out, env):
    for run in ("r000", "r001"):
        src, copy = out / "la" / f"la_{run}", out / "lb" / f"lb_{run}"
        assert json.loads((copy / store.MARKER).read_text())["reused_from"] == f"la/la_{run}"
        shared = listed(src) - {"config.yaml"}
        assert shared == listed(copy) - {"config.yaml"} and "series.npz" in shared
        for name in shared:
            a, b = (src / name).stat(), (copy / name).stat()
            assert (a.st_ino, a.st_dev) == (b.st_ino, b.st_dev) and b.st_nlink >= 2, name
        own = {p.name for p in copy.iterdir() if p.stat().st_nlink == 1}
        assert own == {"config.yaml", store.MARKER}  # the only bytes the copy adds
    both = results.folder_bytes(out)  # navbench ls: a linked file counted once
    assert both == results.folder_bytes(out / "la") + sum(
        (f.stat().st_size for f in (out / "lb").rglob("*") if f.is_file() and f.stat().st_nlink == 1)
    )
    assert navbench("verify", out / "la", out / "lb", env=env).returncode == 0


def test_damage_to_a_hard_linked_file_shows_in_both_runs(out, env, tmp_path):
    npz = out / "lb" / "lb_r001" / "series.npz"
    with open(npz, "r+b") as fh:  # in place, same size: only the checksums find it
        fh.seek(100)
        fh.write(os.urandom(64))
    res = navbench("verify", out / "la", out / "lb", env=env)
    assert res.returncode == 1
    assert str(out / "la" / "la_r001" / "series.npz") in res.stderr and str(npz) in res.stderr, res.stderr


def test_a_refused_link_falls_back_to_a_copy(tmp_path, monkeypatch):
    src = tmp_path / "src.npz"
    src.write_bytes(os.urandom(1000))
    marker = {"experiment": "e", "row": "", "run_index": 0, "metrics": {}}
    store.write_run(tmp_path / "linked", {"series.npz": src, "config.yaml": b"a: 1\n"}, marker, lambda f: False)
    assert (tmp_path / "linked" / "series.npz").stat().st_ino == src.stat().st_ino

    def refuse(a, b):
        raise OSError(errno.EXDEV, "Invalid cross-device link")

    monkeypatch.setattr(os, "link", refuse)
    store.write_run(tmp_path / "copied", {"series.npz": src, "config.yaml": b"a: 1\n"}, marker, lambda f: False)
    copied = tmp_path / "copied" / "series.npz"
    assert copied.read_bytes() == src.read_bytes() and copied.stat().st_ino != src.stat().st_ino
    assert copied.stat().st_nlink == 1 and src.stat().st_nlink == 2  # src still linked from "linked" only
    for run in ("linked", "copied"):
        assert store.verify_run(tmp_path / run, checksums=True) is None
        assert listed(tmp_path / run) == {"series.npz", "config.yaml"}


def test_series_npz_dtypes_as_docs_series_md_says(out):
    ser = store.read_npz(out / "la" / "la_r000" / "series.npz")
    doubles = {k for k, v in ser.items() if v.dtype == np.float64}
    assert doubles == series.FLOAT64_KEYS
    assert all(v.dtype == np.float32 for k, v in ser.items() if k not in doubles)
    # why the absolute positions stay float64: float32 would round them by decimetres
    lon = ser["truth_lon_deg"]
    lost_m = (
        np.max(np.abs(lon.astype(np.float32).astype(np.float64) - lon))
        * np.pi
        / 180
        * 6.378e6
        * np.cos(np.deg2rad(ser["truth_lat_deg"][0]))
    )
    assert lost_m > 0.01
    assert {"north_error_m", "position_error_m", "nees", "est_clock_bias_m"} <= set(ser) - doubles
    assert np.all(np.diff(ser["t_s"]) == 1.0)  # record times exact
