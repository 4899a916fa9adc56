"""Two experiments, rows or sweep points side by side (`navbench compare A B`): per table line
and metric the means of A and B, their Monte Carlo spread, the difference B - A with its
standard error, and where both ran the same Monte Carlo run indices (the same random streams,
docs/sensors.md) the spread of the run-by-run differences.

A side is an experiment folder, optionally narrowed to the lines of one row or one line:
'runs/paper/table3::EKF', 'runs/sweeps/sweep-azimuth::CKF initial_errors.phi_z_deg=30.0'.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from navbench import results
from navbench.tables import fixed

METRICS = (("max_north_error_m", "max north (m)"), ("max_east_error_m", "max east (m)"),
           ("max_position_error_m", "max position (m)"), ("rmse_position_m", "position RMSE (m)"),
           ("final_position_error_m", "final position (m)"))
SEP = "::"


def _line(key) -> str:
    row, point = key
    return f"{row} {point}" if point else row


def select(spec: str) -> dict:
    """The lines of one side: (row, point label) -> its runs' metrics.json. FileNotFoundError
    (one line) for a folder without complete runs or a selector that matches no line."""
    folder, _, which = str(spec).partition(SEP)
    exp = results.load_experiment(Path(folder))
    lines = results.group_runs(exp.results)
    if which:
        lines = {k: v for k, v in lines.items() if which in (k[0], _line(k))}
        if not lines:
            names = ", ".join(repr(_line(k)) for k in results.group_runs(exp.results))
            raise FileNotFoundError(f"{spec}: no line {which!r} in {folder} (its lines: {names})")
    return lines


def pairs(a: dict, b: dict) -> list[tuple]:
    """(label, runs of A, runs of B): the one line of each side, or the lines both sides have."""
    if len(a) == 1 and len(b) == 1:
        (ka, ra), (kb, rb) = next(iter(a.items())), next(iter(b.items()))
        return [(_line(ka) if ka == kb else f"{_line(ka)} -> {_line(kb)}", ra, rb)]
    common = [k for k in a if k in b]
    if not common:
        raise FileNotFoundError("the two sides have no line in common (narrow each to one line with "
                                f"DIR{SEP}ROW; A: {', '.join(map(_line, a))}; B: {', '.join(map(_line, b))})")
    return [(_line(k), a[k], b[k]) for k in common]


def _std(v) -> float | None:
    return float(np.std(v, ddof=1)) if len(v) > 1 else None


def differences(a: dict, b: dict) -> list[dict]:
    """One record per line and metric: a/b mean and std, diff = mean B - mean A, its standard
    error sqrt(sA^2/nA + sB^2/nB), and paired_std, the std of the run-by-run differences
    (None unless both sides ran the same run indices)."""
    out = []
    for label, ra, rb in pairs(a, b):
        paired = sorted(r["run_index"] for r in ra) == sorted(r["run_index"] for r in rb)
        for key, name in METRICS:
            va = np.array([r["metrics"][key] for r in sorted(ra, key=lambda r: r["run_index"])], dtype=float)
            vb = np.array([r["metrics"][key] for r in sorted(rb, key=lambda r: r["run_index"])], dtype=float)
            with np.errstate(over="ignore", invalid="ignore"):  # a diverged run's 1e300 or inf: inf or NaN
                sa, sb = _std(va), _std(vb)
                out.append({"line": label, "metric": key, "name": name, "runs_a": len(va), "runs_b": len(vb),
                            "a_mean": float(va.mean()), "a_std": sa, "b_mean": float(vb.mean()), "b_std": sb,
                            "diff": float(vb.mean() - va.mean()),
                            "diff_se": None if sa is None or sb is None else
                            float(np.sqrt(np.float64(sa) ** 2 / len(va) + np.float64(sb) ** 2 / len(vb))),
                            "paired_std": _std(vb - va) if paired else None})
    return out


def format_differences(rows: list[dict], a: str, b: str, fmt: str = "md") -> str:
    """The differences as markdown (2 decimals, '-' where a spread needs two runs, '> 1e6' beyond
    +-1e6: tables.fixed) or CSV (repr)."""
    if fmt == "csv":
        buf = io.StringIO()
        keys = ["line", "metric", "runs_a", "runs_b", "a_mean", "a_std", "b_mean", "b_std", "diff", "diff_se", "paired_std"]
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(keys)
        for r in rows:
            w.writerow(["" if r[k] is None else (repr(r[k]) if isinstance(r[k], float) else r[k]) for k in keys])
        return buf.getvalue()
    out = [f"**B - A: B = {b}, A = {a}**", "",
           "| Line | Metric | A mean ± std | B mean ± std | B - A | ± s.e. | paired std | Runs A/B |", "|" + "---|" * 8]
    for r in rows:
        f = {k: fixed(r[k], 2, "-") for k in ("a_mean", "a_std", "b_mean", "b_std", "diff", "diff_se", "paired_std")}
        out.append(f"| {r['line']} | {r['name']} | {f['a_mean']} ± {f['a_std']} | {f['b_mean']} ± {f['b_std']} | "
                   f"{f['diff']} | {f['diff_se']} | {f['paired_std']} | {r['runs_a']}/{r['runs_b']} |")
    out += ["", "- Means and sample standard deviations over the Monte Carlo runs; s.e. = sqrt(sA^2/nA + sB^2/nB); "
            "paired std: of the run-by-run differences B - A where both sides ran the same run indices (the same "
            "random streams), '-' otherwise."]
    return "\n".join(out) + "\n"
