"""What the test files share (imported as `helpers`; the fixtures are in conftest.py): the
repository's paths, a YAML writer, the CLI in a subprocess and its refused imports, the short
two-sensor batch config of the pipeline, CLI and fault tests, a run's scored metrics, the golden
cases, Table 2's run shortened, recordings made and edited, and a sensor defined outside navbench
(VelocityLog). No test file imports another."""

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import yaml

from navbench import config, store
from navbench.lazy_jax import jnp
from navbench.models import error_state as es
from navbench.sensors.aiding import Measurement, Samples

ROOT = Path(__file__).resolve().parents[1]
PAPER_BASE = ROOT / "configs" / "paper" / "base.yaml"
TABLE2 = ROOT / "configs" / "paper" / "table2.yaml"
SHORT_RUN = {
    "extends": str(PAPER_BASE),
    "duration_s": 120.0,
    "sensors": ["bd", "dvl"],
    "filter": {"kind": "ckf"},
    "metrics": {"eval_start_s": 0.0, "record_interval_s": 1.0},
}  # 120 s of the paper's run, about 3 s compiled


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def navbench(*args, env=None, timeout=300, cwd=None):
    """The CLI in a subprocess (python -m navbench ARGS), its output captured."""
    return subprocess.run(
        [sys.executable, "-m", "navbench", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
        cwd=cwd,
    )


def assert_import_refused(source: str, folder: Path, out: Path, words) -> None:
    """`navbench import SOURCE FOLDER --out OUT` fails in one error line holding every word, exit 2,
    no traceback, and leaves neither OUT nor a hidden folder beside it."""
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    res = CliRunner().invoke(cli.app, ["import", source, str(folder), "--out", str(out)])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1, res.output
    assert all(w in res.output for w in words) and "Traceback" not in res.output, res.output
    assert not out.exists() and not list(out.parent.glob(".*"))


def scored(exp, run_index, motion, streams) -> dict:
    """The golden-scored metrics (navbench.scoring.golden.scored) of one run of exp on the given streams."""
    from navbench.fusion.runner import run_experiment
    from navbench.scoring import golden, series

    r = run_experiment(exp, run_index, motion, streams)
    return golden.scored(series.run_metrics(exp, r, series.series(exp, r, streams))["metrics"])


GOLDEN_SHORT = ["duration_s=60", "metrics.eval_start_s=0", "monte_carlo_draws=[imu_biases, initial_errors]"]
# tests/golden/short.json's cases, id: overrides (each compiles its own loop, about 15-30 s here, shared with
# test_batch's)
GOLDEN_CASES = {
    **{k: [f"filter.kind={k}"] for k in ("ckf", "ekf", "srckf", "ukf", "ekf_linear")},
    **{r: [f"fusion.rule={r}"] for r in ("paper", "federated", "centralized")},
    "bd": ["sensors=[bd]"],
    "dvl": ["sensors=[dvl]"],
    "bdfix": ["sensors=[bdfix]"],
    "bdfix-dvl": ["sensors=[bdfix, dvl]"],
    "latency-compensate": ["beidou.latency_s=0.2", "fusion.latency=compensate"],
    "latency-ignore": ["beidou.latency_s=0.2", "fusion.latency=ignore"],
}
GOLDEN_RUNS = (0, 1)


STREAM_KEYS = ("beidou.", "dvl.", "bdfix.", "imu.")  # the overrides that change the recorded streams


SMALL_ERRORS = [
    f"initial_errors.{k}"
    for k in (
        "lat_deg=1.0e-5",
        "lon_deg=1.0e-5",
        "vE_mps=0.1",
        "vN_mps=0.1",
        "phi_x_deg=0.1",
        "phi_y_deg=0.1",
        "phi_z_deg=0.5",
    )
]


def table2_run(duration_s, **sets):
    """Table 2's SINS/BD/DVL row (CKF), shortened, scored from 60 s, with `key=value` overrides."""
    from navbench.pipeline import batch_file

    exp = batch_file.rows(TABLE2)[2]
    raw = exp.model_dump()
    raw.update(duration_s=duration_s)
    raw["metrics"]["eval_start_s"] = min(900.0, duration_s / 2)
    for key, value in sets.items():
        node = raw
        *path, last = key.split("__")
        for k in path:
            node = node[k]
        node[last] = value
    return config.Experiment.model_validate(raw)


def jitter_imu(folder, rng):
    """imu.csv moved to sample times 0.004-0.016 s apart, one interval of 0.02 s among them: each
    increment the regular increments' running sum between its times."""
    from navbench.recordings import recording

    table = recording.read_csv(folder / "imu.csv")
    t, inc = table.data[:, 0], table.data[:, 1:]
    total = np.vstack([np.zeros(inc.shape[1]), np.cumsum(inc, axis=0)])
    times = np.cumsum(0.01 * rng.uniform(0.4, 1.6, 2 * len(t)))
    times = np.append(times[times < t[-1]], t[-1])
    times = np.delete(times, 1000)  # a dropped sample: the interval 0.02 s on average, its increment kept
    at = np.concatenate([[times[0] - 0.01], times])
    jittered = np.diff(np.column_stack([np.interp(at, np.concatenate([[0.0], t]), c) for c in total.T]), axis=0)
    store.write_csv(folder / "imu.csv", table.columns, np.column_stack([times, jittered]))
    return np.diff(times)


def edit_recording_yaml(change):
    """A function of a recording folder rewriting its recording.yaml through change(meta)."""

    def edit(folder):
        meta = yaml.safe_load((folder / "recording.yaml").read_text())
        change(meta)
        (folder / "recording.yaml").write_text(yaml.safe_dump(meta))

    return edit


def simulate_recording(folder, overrides, run_index=0):
    """The paper's base config with overrides, run run_index, written as a recording in folder."""
    from navbench.recordings import recording
    from navbench.sensors import simulation

    exp = config.load(PAPER_BASE, overrides)
    recording.write(folder, exp, simulation.recording_tables(exp, run_index=run_index), "tests/helpers.py")
    return folder


def velocity_predicted(x, nom):
    """h(x): the corrected horizontal velocity (module level, as the filterpy backend needs)."""
    return es.corrected(x, nom.lat, nom.lon, nom.v)[2][:2]


@dataclass(frozen=True)
class VelocityLog:
    """An aiding sensor defined outside navbench: the horizontal ENU velocity (m/s) with white noise."""

    interval_s: float = 1.0
    noise_mps: float = 0.02
    key: ClassVar[str] = "vel"
    dim: ClassVar[int] = 2

    def simulate(self, exp, motion, run_index):
        t = np.arange(1, int(exp.duration_s / self.interval_s) + 1) * self.interval_s
        _, _, v_n, *_ = motion.state_at(t)
        noise = np.random.default_rng([exp.seed, run_index, 99]).standard_normal((len(t), 2)) * self.noise_mps
        return Samples(t, t, np.asarray(v_n)[:, :2] + noise)

    def samples(self, record):
        return record

    def params(self, exp):
        return jnp.eye(2) * self.noise_mps**2

    def measurement(self, r, nom, t, z):
        return Measurement(z, velocity_predicted, r, ())
