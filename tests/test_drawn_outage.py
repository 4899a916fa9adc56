"""Outages drawn per Monte Carlo run (monte_carlo_draws: outage_start, a stream's drawn_outage;
navbench.sensors.draws): each run's outage starts uniformly in its window, on its own random
stream; simulated and replayed runs drop the samples inside it; a bad drawn outage is refused in
one line."""

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from helpers import PAPER_BASE
from navbench import config
from navbench.cli import main as cli
from navbench.recordings import replay
from navbench.sensors import draws, simulation

OUTAGE = {"duration_s": 10.0, "start_from_s": 5.0, "start_to_s": 40.0}
DRAWN = [
    "duration_s=60",
    "metrics.eval_start_s=0",
    "monte_carlo_draws=[initial_errors, outage_start]",
    f"bdfix.drawn_outage={OUTAGE}".replace("'", ""),
]


def _starts(exp, runs=range(8)):
    return [draws.apply(exp, k).bdfix.outages_s[-1][0] for k in runs]


def test_each_run_draws_its_outage_start_in_the_window_on_its_own_stream():
    exp = config.load(PAPER_BASE, DRAWN)
    starts = _starts(exp)
    assert all(5.0 <= s <= 40.0 for s in starts) and len(set(starts)) == len(starts)
    assert all(draws.apply(exp, k).bdfix.outages_s[-1][1] - s == pytest.approx(10.0) for k, s in enumerate(starts))
    assert _starts(exp) == starts  # from (seed, run index) only
    alone = config.load(PAPER_BASE, DRAWN[:2] + ["monte_carlo_draws=[initial_errors]"])
    for k in range(3):  # drawing the outage does not move another draw
        assert draws.apply(exp, k).initial_errors == draws.apply(alone, k).initial_errors
    assert (
        "drawn_outage" not in yaml.safe_load(config.dump(alone))["bdfix"]
    )  # absent: the dump (run identity) as before


def test_simulated_and_replayed_runs_drop_the_samples_of_the_drawn_outage(small):
    folder, _ = small
    exp = config.load(PAPER_BASE, DRAWN)
    rexp = config.load(PAPER_BASE, DRAWN + ["sensors=[bdfix]", f"recording={folder}"])
    for k in (0, 1):
        start, end = draws.apply(exp, k).bdfix.outages_s[-1]
        simulated = simulation.streams(exp, None, k).aiding["bdfix"].t_s
        replayed = replay.streams(rexp, k)[1].aiding["bdfix"].t_s
        for t in (simulated, replayed):
            assert not ((t >= start) & (t <= end)).any() and len(t) == 61 - len(
                np.arange(np.ceil(start), end + 1e-9)
            )  # fixes at 0, 1, ..., 60 s


@pytest.mark.parametrize(
    "overrides, words",
    [
        (
            ["monte_carlo_draws=[initial_errors]"],
            "bdfix.drawn_outage: is set, but monte_carlo_draws does not list outage_start",
        ),
        (
            ["bdfix.drawn_outage.start_to_s=55"],
            "bdfix.drawn_outage: can end at 65 s (start_to_s + duration_s), after duration_s",
        ),
        (
            ["bdfix.drawn_outage.start_to_s=1"],
            "bdfix.drawn_outage.start_to_s: must be at least start_from_s (5.0), got 1.0",
        ),
        (["bdfix.drawn_outage.duration_s=0"], "bdfix.drawn_outage.duration_s"),
    ],
)
def test_a_bad_drawn_outage_is_refused_in_one_line(overrides, words):
    args = ["validate", str(PAPER_BASE), *(a for o in DRAWN + overrides for a in ("--set", o))]
    res = CliRunner().invoke(cli.app, args)
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1 and words in res.output, res.output
