"""Start-up of the commands that run nothing (issue 22 item 4): the wall time of `navbench
--version` and of `navbench validate configs/paper/table2.yaml` as subprocesses, beside a bare
`python -c "import numpy, yaml"`. `python -m bench.startup [REPEAT]` prints the medians."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from bench.timing import median_time

ROOT = Path(__file__).resolve().parents[1]
NAVBENCH = str(Path(sys.executable).with_name("navbench"))  # the console script, as a user runs it
COMMANDS = [  # (command, argv, budget in s)
    ('python -c "import numpy, yaml" (reference)', [sys.executable, "-c", "import numpy, yaml"], None),
    ("navbench --version", [NAVBENCH, "--version"], 0.5),
    ("navbench validate configs/paper/table2.yaml", [NAVBENCH, "validate", "configs/paper/table2.yaml"], 1.5),
]


def run(repeat: int = 7) -> list[dict]:
    rows = []
    for name, argv, budget in COMMANDS:
        wall = median_time(lambda: subprocess.run(argv, cwd=ROOT, check=True, capture_output=True), repeat)
        rows.append({"command": name, f"wall, median of {repeat} (s)": wall, "budget (s)": budget or "-"})
    return rows


if __name__ == "__main__":
    for row in run(int(sys.argv[1]) if len(sys.argv) > 1 else 7):
        print(row)
