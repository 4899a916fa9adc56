"""How a replay starts (issue 21 item 3, docs/recordings.md): from the reference at t = 0 plus
the configured initial errors, or, where the experiment configures an alignment stage, from the
coarse alignment of the recording's own IMU (navbench.models.alignment), which replaces a drawn attitude."""

import pytest

from helpers import PAPER_BASE
from navbench import config
from navbench.fusion.runner import run_experiment
from navbench.pipeline import batch_file, execute
from navbench.recordings import recording
from navbench.scoring import series
from navbench.sensors import simulation

START = [
    "duration_s=120",
    "metrics.eval_start_s=0",
    "sensors=[dvl]",
    "initial_errors.lat_deg=0.0",
    "initial_errors.lon_deg=0.0",
    "initial_errors.phi_z_deg=5.0",
]


@pytest.fixture(scope="module")
def moored(tmp_path_factory):
    """A 120 s recording of the paper's mooring (the ship at rest, swinging)."""
    folder = tmp_path_factory.mktemp("moored")
    exp = config.load(PAPER_BASE, ["duration_s=120", "metrics.eval_start_s=0"])
    recording.write(folder, exp, simulation.recording_tables(exp), "tests/test_replay_start.py")
    return folder


def _heading_error_deg(folder, *overrides):
    exp = batch_file.load(PAPER_BASE, START + [f"recording={folder}", *overrides])[0].exp
    motion, s = execute.run_inputs(exp, 0)
    r = run_experiment(exp, 0, motion, s)
    return abs(series.run_metrics(exp, r, series.series(exp, r, s))["metrics"]["max_heading_error_deg"])


def test_a_replay_starts_from_the_reference_plus_its_errors_or_from_an_alignment_of_its_imu(moored):
    assert _heading_error_deg(moored) > 3.0  # the configured 5 deg of phi_z (measured 3.7 deg of heading at most)
    aligned = _heading_error_deg(moored, "alignment.kind=coarse", "alignment.duration_s=60")
    assert aligned < 0.5, aligned  # the alignment's heading (measured 0.11 deg); the 5 deg replaced
