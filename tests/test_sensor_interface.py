"""Aiding sensors through the interface of navbench.sensors.aiding, defined here alone: a
velocity log measuring the horizontal ENU velocity (m/s) with white noise, fused with Beidou by
the loop and the fusion rules without any change to them; a speed log measuring |v| (m/s),
registered with its config section (navbench.sensors.registry.register), in every output of a run."""

import csv
import json
from dataclasses import dataclass
from typing import ClassVar

import jax.numpy as jnp
import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from typer.testing import CliRunner

from helpers import PAPER_BASE, VelocityLog
from navbench import config
from navbench.cli import main as cli
from navbench.config.base import NonNegFloat, PositiveFloat
from navbench.fusion.runner import run_experiment
from navbench.models import error_state as es
from navbench.physics.trajectory import Motion
from navbench.sensors import registry
from navbench.sensors.aiding import LogTopic, Measurement, Samples, Table


def _velocity_rms(exp, result, motion):
    truth = motion.truth(result.t_record_s)
    lat, lon, v = es.corrected(result.records["x"], result.records["lat"], result.records["lon"], result.records["v"])
    err = np.asarray(v)[:, :2] - truth.v_n[:, :2]
    keep = result.t_record_s >= 30.0
    return float(np.sqrt(np.mean(err[keep] ** 2)))


@pytest.fixture(scope="module")
def short():
    exp = config.load(
        PAPER_BASE,
        [
            "duration_s=300",
            "metrics.eval_start_s=0",
            "sensors=[bd]",
            "initial_errors.vE_mps=0.8",
            "initial_errors.vN_mps=0.8",
        ],
    )
    return exp, Motion(exp.trajectory)


@pytest.mark.parametrize("rule", ["paper_exact", "centralized"])
def test_a_third_sensor_is_fused_through_the_interface(short, rule):
    exp, motion = short
    exp = exp.model_copy(
        update={"fusion": exp.fusion.model_copy(update={"rule": None if rule == "paper_exact" else rule})}
    )
    alone = run_experiment(exp, 0, motion)
    with_log = run_experiment(exp, 0, motion, aiding=registry.aiding(exp) + (VelocityLog(),))
    assert not alone.failure and not with_log.failure
    rms_alone, rms_log = _velocity_rms(exp, alone, motion), _velocity_rms(exp, with_log, motion)
    # SINS/BD alone: about 8 mm/s RMS from 30 s on; with a 2 cm/s log every second about 5 mm/s
    assert rms_log < 0.8 * rms_alone, (rms_log, rms_alone)
    paper = ("a_bd_only", "b_dvl_only", "c_both", "d_none")  # count Beidou and the DVL only
    assert {k: with_log.cases[k] for k in paper} == alone.cases
    assert sum(n for k, n in with_log.cases.items() if "vel" in k) == 300  # a log sample every second


def test_a_noise_free_third_sensor_pins_the_velocity(short):
    exp, motion = short
    exact = VelocityLog(interval_s=0.05, noise_mps=1e-4)
    result = run_experiment(exp, 0, motion, aiding=(exact,))  # the velocity log alone
    assert _velocity_rms(exp, result, motion) < 2e-3


class SpeedLogSection(config.Stream):
    """The speed log's config section (speed_log:)."""

    interval_s: PositiveFloat = 1.0
    noise_mps: NonNegFloat = 0.02


@dataclass(frozen=True)
class SpeedRecord:
    t_s: np.ndarray
    arrival_s: np.ndarray
    speed_mps: np.ndarray


def speed_predicted(x, nom):
    return jnp.linalg.norm(es.corrected(x, nom.lat, nom.lon, nom.v)[2][:2])[None]


@dataclass(frozen=True)
class SpeedLog:
    """A speed log: |v| over ground with white noise, sampled as its config section says."""

    key: ClassVar[str] = "speed"
    dim: ClassVar[int] = 1

    @classmethod
    def from_config(cls, exp):
        return cls()

    def simulate(self, exp, motion, run_index):
        cfg = exp.speed_log
        t = np.arange(cfg.phase_s, exp.duration_s, cfg.interval_s)
        _, _, v_n, *_ = motion.state_at(t)
        noise = np.random.default_rng([exp.seed, run_index, 98]).standard_normal(len(t)) * cfg.noise_mps
        return SpeedRecord(t, t + cfg.latency_s, np.hypot(*np.asarray(v_n)[:, :2].T) + noise)

    def samples(self, rec):
        return Samples(rec.t_s, rec.arrival_s, rec.speed_mps[:, None])

    def params(self, exp):
        return jnp.eye(1) * exp.speed_log.noise_mps**2

    def measurement(self, r, nom, t, z):
        return Measurement(z, speed_predicted, r, ())

    def error_model(self, exp):
        return {}

    def true_errors(self, rec, t):
        return {}

    def table(self, exp, motion, rec):
        return Table(("t_s", "arrival_s", "speed_mps"), np.column_stack([rec.t_s, rec.arrival_s, rec.speed_mps]))

    def log_topic(self, rec):
        return LogTopic("/speed_log/raw", "test.SpeedLog", "speed over ground", (("speed_mps", rec.speed_mps),))


@pytest.fixture
def speed_log():
    registry.register(SpeedLog, "speed_log", SpeedLogSection)
    yield
    registry.unregister("speed")


def _invoke(*args):
    res = CliRunner().invoke(cli.app, [str(a) for a in args])
    assert res.exit_code == 0, res.output
    return res.output


def test_a_registered_sensor_and_the_fix_reach_every_output(speed_log, tmp_path):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "extends": str(PAPER_BASE),
                "name": "toy",
                "duration_s": 60.0,
                "rows": [{"name": "SINS/BD/BDfix/speed", "sensors": ["bd", "bdfix", "speed"]}],
                "fusion": {"rule": "centralized"},
                "metrics": {"eval_start_s": 0.0},
                "log": {"rerun": False},
                "speed_log": {"interval_s": 1.0, "phase_s": 0.25},
            }
        )
    )
    sim = tmp_path / "sim"
    _invoke("simulate", cfg, "--out", sim)
    for name, head in (
        ("speed_log", ["t_s", "arrival_s", "speed_mps"]),
        ("bdfix", ["t_s", "arrival_s", "lat_deg", "lon_deg", "lat_rad", "lon_rad"]),
    ):
        rows = list(csv.reader((sim / f"{name}.csv").open()))
        assert rows[0] == head and len(rows) > 50

    _invoke("run", cfg, "--executor", "serial", "--out", tmp_path / "runs")
    folder = next((tmp_path / "runs" / "toy").glob("*_r000"))
    m = json.loads((folder / "metrics.json").read_text())
    # of the 1200 ticks (fusion.sins_interval_s 0.05 s), at k + 0.25 s: the speed log; k + 0.5: Beidou;
    # k + 1: Beidou and the fix; the others none
    assert m["cases"] == {
        "a_bd_only": 120,
        "b_dvl_only": 0,
        "c_both": 0,
        "d_none": 1080,
        "sampled_none": 1020,
        "sampled_bd": 60,
        "sampled_bdfix": 0,
        "sampled_bd+bdfix": 60,
        "sampled_speed": 60,
        "sampled_bd+speed": 0,
        "sampled_bdfix+speed": 0,
        "sampled_bd+bdfix+speed": 0,
    }
    assert m["metrics"]["nis_updates_speed"] == 60 and m["metrics"]["nis_updates_bdfix"] == 60
    with (folder / "log.mcap").open("rb") as fh:
        summary = make_reader(fh).get_summary()
    counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
    assert counts["/speed_log/raw"] == 60 and counts["/bdfix/raw"] == 61 and "/beidou/raw" in counts

    table = _invoke("table", tmp_path / "runs" / "toy", "--consistency")
    assert "NIS speed" in table and "NIS bdfix" in table
    head = (tmp_path / "runs" / "toy" / "results.csv").read_text().splitlines()[0].split(",")
    assert {"cases.sampled_speed", "cases.sampled_bd+bdfix", "mean_nis_speed", "mean_nis_bdfix"} <= set(head)


def test_an_unregistered_sensor_is_refused_in_one_line():
    with pytest.raises(
        config.ConfigError, match=r"sensors\.1: Input should be one of 'bd', 'dvl', 'bdfix' \(got 'speed'\)"
    ):
        config.load(PAPER_BASE, ["sensors=[bd, speed]"])
