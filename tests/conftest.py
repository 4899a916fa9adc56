import copy
from pathlib import Path

import pytest
import yaml

import navbench  # noqa: F401  (turns on JAX float64)

ROOT = Path(__file__).resolve().parents[1]
PAPER_BASE = ROOT / "configs" / "paper" / "base.yaml"


@pytest.fixture
def base_raw():
    """The paper's base config as a raw mapping (a fresh copy per test)."""
    return copy.deepcopy(yaml.safe_load(PAPER_BASE.read_text()))


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
