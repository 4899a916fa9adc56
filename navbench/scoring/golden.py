"""Golden numbers: the scored metrics of a set of runs, kept in a JSON file, and how far new runs
are from them (the numbers policy, docs/performance.md#the-numbers-policy).

Lengths (`*_m`) are compared by their absolute difference in metres, the consistency figures
(mean NEES and NIS) by their relative difference. No I/O here but for the file's own JSON.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

LENGTH_KEYS = (
    "max_north_error_m",
    "max_east_error_m",
    "max_position_error_m",
    "rmse_position_m",
    "final_position_error_m",
)
RATIO_PREFIXES = ("mean_nees_7", "mean_nees_17", "mean_nis_")
TOLERANCE_M = 1e-6  # the paper's configs, scored after the transient
TRANSIENT_TOLERANCE_M = 1e-4  # configs scored from inside the convergence transient
COLLAPSED = 1e12  # a NEES or NIS above it on both sides compares as equal: its digits are the rounding of a singular P


def scored(metrics: dict) -> dict[str, float]:
    """The golden part of a run's metrics.json "metrics": its lengths and its mean NEES/NIS."""
    return {
        k: float(v)
        for k, v in metrics.items()
        if (k in LENGTH_KEYS or (k.startswith(RATIO_PREFIXES) and not k.endswith("_band")))
        and isinstance(v, (int, float))
        and not isinstance(v, bool)
    }


def run_key(marker: dict) -> str:
    """experiment/run_id: a run's name in a golden file."""
    return f"{marker['experiment']}/{marker['run_id']}"


@dataclass(frozen=True)
class Distance:
    """How far runs are from their golden numbers: the largest difference of a length (m) and the
    largest relative difference of a NEES/NIS, with where each was; runs and metrics missing."""

    runs: int
    length_m: float
    length_at: str
    ratio: float
    ratio_at: str
    missing: tuple[str, ...]

    def within(self, tolerance_m: float, tolerance_ratio: float | None = None) -> bool:
        tolerance_ratio = tolerance_m if tolerance_ratio is None else tolerance_ratio
        return not self.missing and self.length_m <= tolerance_m and self.ratio <= tolerance_ratio

    def summary(self, tolerance_m: float) -> str:
        verdict = "within" if self.within(tolerance_m) else "OUTSIDE"
        text = (
            f"{self.runs} run(s) against the golden numbers: lengths within {self.length_m:.3g} m"
            f"{f' ({self.length_at})' if self.length_at else ''}, NEES/NIS within {self.ratio:.3g} relative"
            f"{f' ({self.ratio_at})' if self.ratio_at else ''}; {verdict} the tolerance of {tolerance_m:g} m"
        )
        if self.missing:
            text += f"; missing: {', '.join(self.missing[:5])}{' ...' if len(self.missing) > 5 else ''}"
        return text


def _gap(a: float, b: float, relative: bool) -> float:
    if math.isnan(a) and math.isnan(b) or a == b:
        return 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.inf
    if relative and min(a, b) > COLLAPSED:
        return 0.0
    return abs(a - b) / max(abs(b), 1e-300) if relative else abs(a - b)


def distance(current: dict[str, dict], golden: dict[str, dict]) -> Distance:
    """Distance of current {run key: scored metrics} from golden ones: every golden run and metric
    must be there (a missing one is listed); metrics the golden file lacks are not compared."""
    worst = {False: (0.0, ""), True: (0.0, "")}
    missing = []
    for key, want in golden.items():
        have = current.get(key)
        if have is None:
            missing.append(key)
            continue
        for name, value in want.items():
            if name not in have:
                missing.append(f"{key}:{name}")
                continue
            relative = name not in LENGTH_KEYS
            gap = _gap(have[name], value, relative)
            if gap > worst[relative][0] or (gap == math.inf and not worst[relative][1]):
                worst[relative] = (gap, f"{key} {name}")
    return Distance(len(golden), worst[False][0], worst[False][1], worst[True][0], worst[True][1], tuple(missing))


def dumps(runs: dict[str, dict], about: str) -> str:
    """A golden file's text: what it holds and {run key: scored metrics}, keys sorted."""
    return json.dumps({"about": about, "runs": {k: runs[k] for k in sorted(runs)}}, indent=1, sort_keys=False) + "\n"


def loads(text: str) -> dict[str, dict]:
    """The runs of a golden file's text; ValueError for a file that is not one."""
    data = json.loads(text)
    if not (isinstance(data, dict) and isinstance(data.get("runs"), dict)):
        raise ValueError("not a navbench golden file (no 'runs' mapping)")
    return data["runs"]
