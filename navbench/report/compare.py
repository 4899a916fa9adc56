"""Two experiments, rows or sweep points side by side (`navbench compare A B`): per table line
and metric the means of A and B and their Monte Carlo spread, and the paired comparison of
the runs both sides ran (paired by Monte Carlo run index: with one seed, the same random
streams, docs/sensors.md): N pairs, the mean difference B - A with its 95 % Student-t
interval, how often B is better, the p-values of the paired t-test and the Wilcoxon
signed-rank test, and a verdict that says when N is too small to tell.

Every metric is an error: smaller is better. The signed ones (max north and east, the paper's
maximal errors) are paired by magnitude, |B| - |A|.

A side is an experiment folder, optionally narrowed to the lines of one row or one line:
'runs/paper/table3::EKF', 'runs/sweeps/sweep-azimuth::CKF initial_errors.phi_z_deg=30.0'.
With strata (`--strata initial_errors.phi_z_deg=10,30`) each line is split by the magnitude of
a key of each run's config as the run drew it (navbench.sensors.draws), each stratum compared
on its own.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
from scipy import stats

from navbench.report import results
from navbench.report.numbers import fixed

METRICS = (
    ("max_north_error_m", "max north (m)", True),
    ("max_east_error_m", "max east (m)", True),
    ("max_position_error_m", "max position (m)", False),
    ("rmse_position_m", "position RMSE (m)", False),
    ("final_position_error_m", "final position (m)", False),
)  # (key, name, signed)
SEP = "::"
LEVEL = 0.95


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
        raise FileNotFoundError(
            "the two sides have no line in common (narrow each to one line with "
            f"DIR{SEP}ROW; A: {', '.join(map(_line, a))}; B: {', '.join(map(_line, b))})"
        )
    return [(_line(k), a[k], b[k]) for k in common]


def match(ra: list[dict], rb: list[dict]) -> tuple[list[tuple[dict, dict]], list[int], list[int]]:
    """The runs of A and B paired by Monte Carlo run index: ([(run of A, run of B)] in index
    order, the indices only A ran, the indices only B ran)."""
    ia, ib = {r["run_index"]: r for r in ra}, {r["run_index"]: r for r in rb}
    return (
        [(ia[k], ib[k]) for k in sorted(ia.keys() & ib.keys())],
        sorted(ia.keys() - ib.keys()),
        sorted(ib.keys() - ia.keys()),
    )


def parse_strata(spec: str) -> tuple[str, list[float]]:
    """'KEY=E1,E2,...' -> (KEY, edges): increasing finite edges > 0 of |KEY|; ValueError (one
    line) otherwise."""
    key, _, text = spec.partition("=")
    try:
        edges = [float(e) for e in text.split(",")]
    except ValueError:
        edges = []
    if not key or not edges or not all(0 < e < float("inf") for e in edges) or edges != sorted(set(edges)):
        raise ValueError(f"--strata: expected KEY=E1,E2,... (a config key path, increasing edges > 0), got {spec!r}")
    return key, edges


def stratum(value: float, key: str, edges: list[float]) -> tuple[int, str]:
    """(index, label) of the stratum of |value| between the edges: 'abs(KEY) < 10',
    '10 <= abs(KEY) < 30', 'abs(KEY) >= 30' (no '|': the label goes into a markdown cell)."""
    i = int(np.searchsorted(edges, abs(value), side="right"))
    name = f"abs({key})"
    if i == 0:
        return i, f"{name} < {edges[0]:g}"
    return i, (f"{name} >= {edges[-1]:g}" if i == len(edges) else f"{edges[i - 1]:g} <= {name} < {edges[i]:g}")


def drawn_value(run: dict, key: str) -> float:
    """KEY (a path such as initial_errors.phi_z_deg) of a run's config.yaml as its Monte Carlo
    draws made it (navbench.sensors.draws.apply); ValueError (one line) for a key that is not a
    number of the config or a config that cannot be read."""
    from navbench import config
    from navbench.sensors import draws

    path = Path(run["_folder"]) / "config.yaml"
    try:
        node = draws.apply(config.load(path), run["run_index"])
    except config.ConfigError as exc:
        raise ValueError(f"--strata: {exc}") from None
    for part in key.split("."):
        node = getattr(node, part, None)
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ValueError(f"--strata: {key}: not a number of the run config ({path})")
    return float(node)


def stratify(lines: dict, key: str, edges: list[float]) -> dict:
    """The lines with each run's 'stratum' (stratum of its drawn_value) set."""
    for runs in lines.values():
        for r in runs:
            r["stratum"] = stratum(drawn_value(r, key), key, edges)
    return lines


def verdict(n: int, lo: float | None, hi: float | None, p_wilcoxon: float | None) -> str:
    """'B better' / 'A better' where the interval of B - A (an error: negative is B better)
    excludes 0 and the Wilcoxon test agrees (p < 1 - LEVEL: the t interval alone would decide
    three pairs of one sign, whose exact Wilcoxon p is 0.25 at best), else why it cannot tell."""
    if n < 2:
        return "too few pairs (N < 2)"
    if lo <= 0 <= hi:
        return f"cannot tell (N = {n}: CI spans 0)"
    if p_wilcoxon >= 1 - LEVEL:
        return f"cannot tell (N = {n}: Wilcoxon p = {p_wilcoxon:.2g})"
    return "B better" if hi < 0 else "A better"


def paired(d) -> dict:
    """The paired comparison of the differences d = |B| - |A| of an error metric: pairs, mean
    (None for none), its Student-t interval at LEVEL and std (None below two pairs), b_wins
    (pairs with d < 0), ties (d = 0), win_rate (ties counted half), the two-sided p-values of
    the paired t-test (None where the differences do not vary) and of the Wilcoxon signed-rank
    test (scipy's 'auto': exact up to 50 pairs, zero differences dropped; None when all are
    zero), and the verdict."""
    d = np.asarray(d, dtype=float)
    n = len(d)
    out = {
        "pairs": n,
        "paired_diff": float(d.mean()) if n else None,
        "ci_lo": None,
        "ci_hi": None,
        "paired_std": None,
        "b_wins": int(np.sum(d < 0)),
        "ties": int(np.sum(d == 0)),
        "win_rate": float((np.sum(d < 0) + 0.5 * np.sum(d == 0)) / n) if n else None,
        "p_t": None,
        "p_wilcoxon": float(stats.wilcoxon(d).pvalue) if np.any(d != 0) else None,
    }
    if n >= 2:
        s = results.sample_std(d)
        out["paired_std"] = s
        if s > 0:
            t = stats.ttest_1samp(d, 0.0)
            ci = t.confidence_interval(LEVEL)
            out.update(ci_lo=float(ci.low), ci_hi=float(ci.high), p_t=float(t.pvalue))
        else:  # every pair differs by the same amount: the interval is that one value
            out.update(ci_lo=out["paired_diff"], ci_hi=out["paired_diff"])
    out["verdict"] = verdict(n, out["ci_lo"], out["ci_hi"], out["p_wilcoxon"])
    return out


def _mean(v) -> tuple[float | None, float | None]:
    """The mean (None for no runs: a stratum one side lacks) and sample std (None below two)."""
    return (float(v.mean()) if len(v) else None), results.sample_std(v)


def _strata(lines: list[tuple]) -> list[tuple]:
    """(label, runs of A, runs of B) per line and stratum (the runs' 'stratum', stratify), in
    order; the lines as they are where no run has one."""
    out = []
    for label, ra, rb in lines:
        for key in sorted({r.get("stratum") for r in ra + rb}, key=lambda k: k or (0, "")):
            out.append(
                (
                    f"{label} {key[1]}" if key else label,
                    [r for r in ra if r.get("stratum") == key],
                    [r for r in rb if r.get("stratum") == key],
                )
            )
    return out


def differences(a: dict, b: dict) -> list[dict]:
    """One record per line (and stratum, _strata) and metric: a/b mean and std over all their
    runs (None for none), diff = mean B - mean A and its standard error sqrt(sA^2/nA + sB^2/nB),
    the paired comparison (paired) of the runs both ran (match; a signed metric by magnitude),
    only_a / only_b, the run indices left out, non_finite, the pairs left out of this metric for
    a NaN or infinite value, and seeds_a / seeds_b, the seeds of the paired runs (the same draws
    only when equal)."""
    out = []
    for label, ra, rb in _strata(pairs(a, b)):
        matched, only_a, only_b = match(ra, rb)
        seeds = [sorted({str(r.get("seed")) for r in side}) for side in zip(*matched)] or [[], []]
        for key, name, signed in METRICS:
            va = np.array([r["metrics"][key] for r in ra], dtype=float)
            vb = np.array([r["metrics"][key] for r in rb], dtype=float)
            d = np.array([abs(y["metrics"][key]) - abs(x["metrics"][key]) for x, y in matched], dtype=float)
            finite = np.isfinite(d)  # a NaN error (a filter that blew up) has no size to compare
            with np.errstate(over="ignore", invalid="ignore"):  # a diverged run's 1e300 or inf: inf or NaN
                (ma, sa), (mb, sb) = _mean(va), _mean(vb)
            out.append(
                {
                    "line": label,
                    "metric": key,
                    "name": name,
                    "signed": signed,
                    "runs_a": len(va),
                    "runs_b": len(vb),
                    "a_mean": ma,
                    "a_std": sa,
                    "b_mean": mb,
                    "b_std": sb,
                    "diff": None if ma is None or mb is None else mb - ma,
                    "diff_se": None
                    if sa is None or sb is None
                    else float(np.sqrt(np.float64(sa) ** 2 / len(va) + np.float64(sb) ** 2 / len(vb))),
                    **paired(d[finite]),
                    "only_a": only_a,
                    "only_b": only_b,
                    "non_finite": [x["run_index"] for (x, _), ok in zip(matched, finite) if not ok],
                    "seeds_a": seeds[0],
                    "seeds_b": seeds[1],
                }
            )
    return out


def _f(x, digits=2) -> str:
    """x to `digits` decimals, '-' for none, '> 1e6' beyond +-1e6 (numbers.fixed)."""
    return fixed(x, digits, "-")


def _p(x) -> str:
    return "-" if x is None else f"{x:.2g}"


CSV_KEYS = tuple(
    "line metric signed runs_a runs_b a_mean a_std b_mean b_std diff diff_se pairs paired_diff ci_lo ci_hi paired_std "
    "b_wins ties win_rate p_t p_wilcoxon verdict only_a only_b non_finite seeds_a seeds_b".split()
)


def _csv_cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, list):
        return " ".join(map(str, x))
    return repr(x) if isinstance(x, float) else str(x)


def _notes(rows: list[dict]) -> list[str]:
    """Per line: the runs left out of the pairs (of every metric, or of one for a non-finite
    value), and seeds that differ between the pairs' sides."""
    notes = [
        f"- {r['line']}, {r['name']}: run indices {', '.join(map(str, r['non_finite']))} non-finite on a side: "
        "left out of its pairs."
        for r in rows
        if r["non_finite"]
    ]
    for r in {r["line"]: r for r in rows}.values():
        left = [f"{', '.join(map(str, r[k]))} only in {side}" for k, side in (("only_a", "A"), ("only_b", "B")) if r[k]]
        if left:
            notes.append(f"- {r['line']}: run indices {'; '.join(left)}: left out of the pairs.")
        if r["seeds_a"] != r["seeds_b"]:
            notes.append(
                f"- {r['line']}: A ran seed {', '.join(r['seeds_a'])}, B seed {', '.join(r['seeds_b'])}: "
                "the pairs share run indices, not random draws."
            )
    return notes


def format_differences(rows: list[dict], a: str, b: str, fmt: str = "md") -> str:
    """The differences as markdown (2 decimals, p-values to 2 digits, '-' where a value needs
    more runs) or CSV (every key, floats as repr, lists of run indices space-separated)."""
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(CSV_KEYS)
        for r in rows:
            w.writerow([_csv_cell(r[k]) for k in CSV_KEYS])
        return buf.getvalue()
    pct = int(round(100 * LEVEL))
    out = [
        f"**B - A: B = {b}, A = {a}**",
        "",
        f"| Line | Metric | A mean ± std | B mean ± std | Pairs | B - A [{pct} % CI] | B better in | p (t) | "
        "p (Wilcoxon) | Verdict |",
        "|" + "---|" * 10,
    ]
    for r in rows:
        ci = "" if r["ci_lo"] is None else f" [{_f(r['ci_lo'])}, {_f(r['ci_hi'])}]"
        win = "-" if r["win_rate"] is None else f"{100 * r['win_rate']:.0f} %"
        out.append(
            f"| {r['line']} | {r['name']}{' †' if r['signed'] else ''} | {_f(r['a_mean'])} ± {_f(r['a_std'])} | "
            f"{_f(r['b_mean'])} ± {_f(r['b_std'])} | {r['pairs']} | {_f(r['paired_diff'])}{ci} | {win} | "
            f"{_p(r['p_t'])} | {_p(r['p_wilcoxon'])} | {r['verdict']} |"
        )
    out += [
        "",
        "- Means and sample standard deviations over each side's Monte Carlo runs. Pairs: the runs both "
        "sides ran, by run index (with one seed, the same random streams); B - A: the mean of the paired "
        f"differences with its {pct} % Student-t interval; B better in: the share of pairs where B's error is "
        "smaller (ties count half); p: two-sided, paired t-test and Wilcoxon signed-rank test (exact up to "
        "50 pairs). Verdict: B or A better where the interval excludes 0 and Wilcoxon's p is below "
        f"{1 - LEVEL:.2g} (which takes at least 6 pairs).",
        "- † signed (the paper's maximal error, sign kept in the means): paired by magnitude, |B| - |A|.",
        "- The CSV (--format csv) adds the difference of the means B - A with its unpaired standard error.",
    ]
    return "\n".join(out + _notes(rows)) + "\n"
