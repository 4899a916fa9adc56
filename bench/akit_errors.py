"""The A-KIT experiment's horizontal errors against the reference as a share of the distance
travelled (docs/real-data.md, "A-KIT"): each row's mean over its Monte Carlo runs, per trajectory.

    .venv/bin/python -m bench.akit_errors [RUNS/akit-dvl]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from navbench.recordings import recording

METRICS = ("max_position_error_m", "rmse_position_m", "final_position_error_m")


def distance_m(folder: str, duration_s: float) -> float:
    """The reference's horizontal path length over the run (trapezoidal speed)."""
    ref = recording.read_csv(Path(folder) / "reference.csv")
    t, ve, vn = (ref.data[:, ref.columns.index(c)] for c in ("t_s", "vE_mps", "vN_mps"))
    on = t <= duration_s
    return float(np.trapezoid(np.hypot(ve[on], vn[on]), t[on]))


def main(runs: Path) -> None:
    res = pd.read_csv(runs / "results.csv")
    duration = float(res["config.duration_s"].iloc[0])
    mean = res.groupby(["recording", "row"])[[*METRICS, "diverged"]].mean()
    print(
        "| trajectory | distance (m) | row | max (m) | RMSE (m) | final (m) "
        "| max / distance | final / distance | diverged |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for rec in sorted(res["recording"].unique(), key=lambda r: int(r.rsplit("traj", 1)[1])):
        d = distance_m(rec, duration)
        for row in ("EKF", "CKF"):
            m = mean.loc[(rec, row)]
            print(
                f"| {rec.rsplit('akit-', 1)[1]} | {d:.0f} | {row} | {m[METRICS[0]]:.1f} | {m[METRICS[1]]:.1f} | "
                f"{m[METRICS[2]]:.1f} | {100 * m[METRICS[0]] / d:.2f} % | {100 * m[METRICS[2]] / d:.2f} % | "
                f"{m['diverged']:.0%} |"
            )


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "runs/real/akit-dvl"))
