"""What the test files share (imported as `helpers`; the fixtures are in conftest.py): the
repository's paths, a YAML writer, the CLI in a subprocess and its refused imports, the short
two-sensor batch config of the pipeline, CLI and fault tests, and a run's scored metrics."""

import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PAPER_BASE = ROOT / "configs" / "paper" / "base.yaml"
SHORT_RUN = {"extends": str(PAPER_BASE), "duration_s": 120.0, "sensors": ["bd", "dvl"], "filter": {"kind": "ckf"},
             "metrics": {"eval_start_s": 0.0, "record_interval_s": 1.0}}  # 120 s of the paper's run, about 3 s compiled


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def navbench(*args, env=None, timeout=300, cwd=None):
    """The CLI in a subprocess (python -m navbench ARGS), its output captured."""
    return subprocess.run([sys.executable, "-m", "navbench", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=timeout, cwd=cwd)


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
    from navbench.scoring import golden, series
    from navbench.fusion.runner import run_experiment

    r = run_experiment(exp, run_index, motion, streams)
    return golden.scored(series.run_metrics(exp, r, series.series(exp, r, streams))["metrics"])
