"""`navbench compare` as a paired comparison (issue 20 item 4): the runs of two experiments
paired by Monte Carlo run index, the mean difference's Student-t interval, win rate, paired
t-test and Wilcoxon p-values and the verdict, on fake run folders with known differences
(no JAX run)."""

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest

from helpers import ROOT, navbench
from navbench import config
from navbench.pipeline import batch_file
from navbench.report import compare, results
from navbench.sensors import draws

KEYS = results.METRIC_KEYS


def fake_side(folder: Path, values: dict, seed=2014, row="CKF", config_yaml=None) -> str:
    """An experiment folder with one run per run index: values maps run index -> max position
    error (m), or -> a dict of metrics (the other metrics of the run: 1.0); config_yaml: each
    run's config.yaml (default: a stub)."""
    names = []
    for k, v in values.items():
        d = folder / f"{row.lower()}_r{k:03d}"
        d.mkdir(parents=True)
        names.append(d.name)
        m = dict.fromkeys(KEYS, 1.0) | (v if isinstance(v, dict) else {"max_position_error_m": float(v)})
        (d / "config.yaml").write_text(config_yaml or json.dumps({"metrics": {"eval_start_s": 60.0}}))
        (d / "metrics.json").write_text(
            json.dumps(
                {
                    "experiment": folder.name,
                    "row": row,
                    "run_index": k,
                    "seed": seed,
                    "point": {},
                    "metrics": m,
                    "diverged": False,
                    "files": {},
                }
            )
        )
    (folder / "experiment.json").write_text(
        json.dumps({"experiment": folder.name, "rows": [row], "points": [{}], "runs": names, "paper": None})
    )
    return str(folder)


def compared(tmp_path, a: dict, b: dict, seeds=(2014, 2014)) -> dict:
    """compare.differences of two fake sides, by metric."""
    rows = compare.differences(
        compare.select(fake_side(tmp_path / "a", a, seeds[0])), compare.select(fake_side(tmp_path / "b", b, seeds[1]))
    )
    return {r["metric"]: r for r in rows}


def noisy_pair(n: int, d: float, s: float, seed: int = 7):
    """A's errors around 100 m and B's = A's + N(d, s^2), over run indices 0..n-1."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(80.0, 120.0, n)
    return dict(enumerate(a)), dict(enumerate(a + rng.normal(d, s, n)))


@pytest.mark.parametrize("d, expect", [(-5.0, "B better"), (5.0, "A better")])
def test_thirty_pairs_with_a_large_difference_are_told_apart(tmp_path, d, expect):
    a, b = noisy_pair(30, d, 2.0)
    r = compared(tmp_path, a, b)["max_position_error_m"]
    diffs = np.array([b[k] - a[k] for k in range(30)])
    assert r["pairs"] == 30 and r["paired_diff"] == pytest.approx(diffs.mean())
    assert r["ci_lo"] < d < r["ci_hi"] and (r["ci_hi"] < 0 or r["ci_lo"] > 0)
    half = 2.045229642132703 * diffs.std(ddof=1) / np.sqrt(30)  # t(0.975, 29)
    assert (r["ci_lo"], r["ci_hi"]) == pytest.approx((diffs.mean() - half, diffs.mean() + half), rel=1e-12)
    assert r["verdict"] == expect and r["p_t"] < 1e-6 and r["p_wilcoxon"] < 1e-6
    assert r["win_rate"] == pytest.approx(np.mean(diffs < 0)) and r["b_wins"] == np.sum(diffs < 0)
    assert r["paired_std"] == pytest.approx(diffs.std(ddof=1))


@pytest.mark.parametrize(
    "diffs, p_wilcoxon, why",
    [
        ((-6.0, 1.0, 2.0), 1.0, "CI spans 0"),
        ((-1.0, -2.0, -3.0), 0.25, "CI spans 0"),
        ((-1.0, -1.1, -0.9), 0.25, "Wilcoxon p = 0.25"),
    ],
)
def test_three_pairs_cannot_tell(tmp_path, diffs, p_wilcoxon, why):
    """B better in one or in all three pairs: N = 3 is too few either way, even where the t
    interval excludes 0 (Wilcoxon exact: 2/8 at best for three pairs, where the normal
    approximation gives 0.11)."""
    a = {k: 100.0 + 7.0 * k for k in range(3)}
    r = compared(tmp_path, a, {k: a[k] + diffs[k] for k in range(3)})["max_position_error_m"]
    assert r["pairs"] == 3 and r["verdict"] == f"cannot tell (N = 3: {why})"
    assert r["p_wilcoxon"] == pytest.approx(p_wilcoxon)
    assert (r["ci_lo"] < 0 < r["ci_hi"]) == (why == "CI spans 0")


def test_the_interval_covers_the_true_difference_95_percent_of_the_time():
    """The Student-t interval on 5 pairs (a normal 1.96 would cover about 88 %)."""
    rng = np.random.default_rng(11)
    covered = [(lambda r: r["ci_lo"] < 2.0 < r["ci_hi"])(compare.paired(rng.normal(2.0, 3.0, 5))) for _ in range(2000)]
    assert 0.93 < np.mean(covered) < 0.97


def test_runs_are_paired_by_run_index_and_unpaired_ones_left_out(tmp_path):
    a = {0: 10.0, 1: 20.0, 2: 30.0, 3: 40.0}
    b = {3: 38.0, 1: 19.0, 0: 7.0, 5: 99.0}  # no run 2, a run 5 that A lacks, written out of order
    r = compared(tmp_path, a, b)["max_position_error_m"]
    assert r["pairs"] == 3 and r["only_a"] == [2] and r["only_b"] == [5]
    assert r["paired_diff"] == pytest.approx(np.mean([-3.0, -1.0, -2.0]))
    assert (r["a_mean"], r["b_mean"]) == (25.0, np.mean(list(b.values())))  # each side's mean over all its runs
    md = compare.format_differences(list(compared(tmp_path / "again", a, b).values()), "A", "B")
    assert "- CKF: run indices 2 only in A; 5 only in B: left out of the pairs." in md
    csv_row = next(
        r
        for r in csv.DictReader(
            io.StringIO(compare.format_differences(list(compared(tmp_path / "csv", a, b).values()), "A", "B", "csv"))
        )
        if r["metric"] == "max_position_error_m"
    )
    assert (csv_row["only_a"], csv_row["only_b"], csv_row["pairs"]) == ("2", "5", "3")


def test_a_non_finite_error_leaves_its_pair_out_of_that_metric(tmp_path):
    a = {k: {"max_position_error_m": 10.0 + k, "rmse_position_m": 5.0 + k} for k in range(8)}
    b = {k: {"max_position_error_m": 9.0 + k, "rmse_position_m": 4.0 + k} for k in range(8)}
    b[3]["max_position_error_m"] = float("nan")  # a filter that blew up
    rows = compared(tmp_path, a, b)
    pos, rmse = rows["max_position_error_m"], rows["rmse_position_m"]
    assert (pos["pairs"], pos["non_finite"], pos["paired_diff"], pos["verdict"]) == (7, [3], -1.0, "B better")
    assert (rmse["pairs"], rmse["non_finite"]) == (8, [])
    md = compare.format_differences(list(rows.values()), "A", "B")
    assert "- CKF, max position (m): run indices 3 non-finite on a side: left out of its pairs." in md


def test_signed_metrics_are_paired_by_magnitude(tmp_path):
    """Max north -10 m (A) against +5 m (B): B is better by 5 m, though +5 - (-10) = +15."""
    a = {k: {"max_north_error_m": -10.0 - k, "max_position_error_m": 10.0} for k in range(8)}
    b = {k: {"max_north_error_m": 5.0 + 0.5 * k, "max_position_error_m": 10.0} for k in range(8)}
    rows = compared(tmp_path, a, b)
    north = rows["max_north_error_m"]
    assert north["diff"] == pytest.approx(6.75 - (-13.5))  # the means keep the sign
    assert north["paired_diff"] == pytest.approx(np.mean([5.0 + 0.5 * k - (10.0 + k) for k in range(8)]))
    assert north["win_rate"] == 1.0 and north["verdict"] == "B better" and north["signed"]
    same = rows["max_position_error_m"]  # identical runs: all ties, no test to make
    assert (same["win_rate"], same["p_t"], same["p_wilcoxon"]) == (0.5, None, None)
    assert same["verdict"] == "cannot tell (N = 8: CI spans 0)"
    md = compare.format_differences(list(rows.values()), "A", "B")
    assert "| CKF | max north (m) † |" in md and "paired by magnitude, |B| - |A|" in md


@pytest.mark.parametrize("a, b, pairs", [({0: 1.0}, {0: 2.0}, 1), ({0: 1.0, 1: 2.0}, {2: 1.0, 3: 2.0}, 0)])
def test_below_two_pairs_it_says_too_few(tmp_path, a, b, pairs):
    r = compared(tmp_path, a, b)["max_position_error_m"]
    assert r["pairs"] == pairs and r["verdict"] == "too few pairs (N < 2)" and r["ci_lo"] is None and r["p_t"] is None


def test_different_seeds_are_noted(tmp_path):
    rows = compared(tmp_path, {0: 1.0, 1: 2.0}, {0: 1.5, 1: 2.5}, seeds=(1, 2))
    md = compare.format_differences(list(rows.values()), "A", "B")
    assert "- CKF: A ran seed 1, B seed 2: the pairs share run indices, not random draws." in md


def test_the_command_prints_md_and_csv(tmp_path):
    a, b = noisy_pair(30, -5.0, 2.0)
    fa, fb = fake_side(tmp_path / "a", a), fake_side(tmp_path / "b", b)
    md = navbench("compare", f"{fa}::CKF", fb)
    assert md.returncode == 0, md.stderr
    line = next(ln for ln in md.stdout.splitlines() if ln.startswith("| CKF | max position (m) |"))
    assert line.rstrip().endswith("| B better |") and "| 30 |" in line
    out = navbench("compare", fa, fb, "--format", "csv")
    rows = {r["metric"]: r for r in csv.DictReader(io.StringIO(out.stdout))}
    assert rows["max_position_error_m"]["verdict"] == "B better" and float(rows["max_position_error_m"]["ci_hi"]) < 0
    bad = navbench("compare", fa, fb, "--strata", "initial_errors.phi_z_deg=10")  # the runs' stub configs
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert bad.stderr.startswith("error: --strata: ") and "ckf_r000/config.yaml: name: " in bad.stderr


def test_strata_split_each_line_by_the_drawn_magnitude_of_a_key(tmp_path):
    """Table 3's EKF config (azimuth error drawn from N(0, 30 deg^2)): B is 5 m better only where
    the run drew |phi_z0| >= 30 deg; each stratum holds the runs that drew it."""
    exp = batch_file.load(ROOT / "configs" / "paper" / "table3.yaml", ["initial_errors.phi_z_deg=30"])[0].exp
    phi = {k: draws.apply(exp, k).initial_errors.phi_z_deg for k in range(30)}
    rng = np.random.default_rng(5)
    a = {k: 50.0 + rng.normal(0, 3) for k in range(30)}
    b = {k: a[k] + (-5.0 if abs(phi[k]) >= 30 else 0.0) + rng.normal(0, 1) for k in range(30)}
    yaml_text = config.dump(exp)
    sides = [compare.select(fake_side(tmp_path / n, v, config_yaml=yaml_text)) for n, v in (("a", a), ("b", b))]
    key, edges = compare.parse_strata("initial_errors.phi_z_deg=10,30")
    rows = [
        r
        for r in compare.differences(*(compare.stratify(s, key, edges) for s in sides))
        if r["metric"] == "max_position_error_m"
    ]
    name = "abs(initial_errors.phi_z_deg)"
    assert [r["line"] for r in rows] == [f"CKF {name} < 10", f"CKF 10 <= {name} < 30", f"CKF {name} >= 30"]
    mags = np.abs(list(phi.values()))
    assert [r["pairs"] for r in rows] == [np.sum(mags < 10), np.sum((mags >= 10) & (mags < 30)), np.sum(mags >= 30)]
    assert rows[2]["verdict"] == "B better" and rows[2]["ci_lo"] < -5.0 < rows[2]["ci_hi"]
    assert all(r["verdict"].startswith("cannot tell") for r in rows[:2])


@pytest.mark.parametrize(
    "spec", ["initial_errors.phi_z_deg", "initial_errors.phi_z_deg=30,10", "=10", "x=0", "x=1,nan", "x=a"]
)
def test_bad_strata_are_one_line(spec):
    with pytest.raises(ValueError, match="--strata: expected KEY=E1,E2"):
        compare.parse_strata(spec)
