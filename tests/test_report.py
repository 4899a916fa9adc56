"""Tables and figure titles of run folders take the paper's values, names and note from the
batch manifest's "paper" block (runs/<experiment>/experiment.json), not from code."""

import csv
import io
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from navbench.report import figures, results, tables
from navbench.report.records import AggregatedLine, EnsembleConsistency, MetricStatistics

NOTE = "The CKF row is the configuration of Table 2's SINS/BD/DVL row (so are the paper's figures)."
TABLE3_PAPER = {
    "table": "Table 3",
    "figure": "Figure 6",
    "note": NOTE,
    "rows": {
        "EKF": {"north": -384.4, "east": -255.0, "position": 284.5},
        "CKF": {"north": -118.6, "east": -98.7, "position": 109.1},
    },
}
PAPER_COLUMNS = ["paper_north_m", "paper_east_m", "paper_position_m"]


def fake_experiment(folder: Path, paper, points=({},), runs_per_line=2, series=False, extra=None) -> Path:
    """Run folders of Table 3's rows (EKF, CKF) and a manifest; paper=False leaves the key out;
    extra(row, run index): more metrics of a run."""
    rng, runs = np.random.default_rng(1), []
    for row in ("EKF", "CKF"):
        for j, point in enumerate(points):
            for k in range(runs_per_line):
                d = folder / f"{row.lower()}{f'_p{j}' if point else ''}_r{k:03d}"
                d.mkdir(parents=True)
                runs.append(d.name)
                (d / "config.yaml").write_text(
                    json.dumps({"sensors": ["bd", "dvl"], "metrics": {"eval_start_s": 900.0}})
                )
                m = {
                    "max_north_error_m": rng.normal(0, 3),
                    "max_east_error_m": rng.normal(0, 3),
                    "max_position_error_m": rng.uniform(1, 5),
                    "rmse_position_m": 1.0,
                    "final_position_error_m": 1.0,
                }
                m.update(extra(row, k) if extra else {})
                (d / "metrics.json").write_text(
                    json.dumps(
                        {
                            "experiment": "table3",
                            "row": row,
                            "run_index": k,
                            "point": point,
                            "metrics": m,
                            "diverged": False,
                        }
                    )
                )
                if series:
                    t = np.arange(0.0, 2000.0, 10.0)
                    np.savez(
                        d / "series.npz",
                        t_s=t,
                        north_error_m=t * 0,
                        east_error_m=t * 0,
                        position_error_m=t * 0 + 1,
                        truth_lat_deg=45.0 + t * 1e-6,
                        truth_lon_deg=126.0 + t * 1e-6,
                        est_lat_deg=45.0 + t * 1e-6,
                        est_lon_deg=126.0 + t * 1e-6,
                    )
    manifest = {"experiment": "table3", "rows": ["EKF", "CKF"], "points": list(points), "runs": runs}
    if paper is not False:
        manifest["paper"] = paper
    (folder / "experiment.json").write_text(json.dumps(manifest))
    return folder


def csv_rows(folder: Path) -> list[dict]:
    return list(csv.DictReader(io.StringIO(tables.experiment_table(folder, "csv"))))


def test_paper_values_of_the_manifest_appear_in_md_csv_and_latex(tmp_path):
    folder = fake_experiment(tmp_path / "table3", TABLE3_PAPER)
    rows = csv_rows(folder)
    assert [r["row"] for r in rows] == ["EKF", "CKF"]
    for r in rows:
        printed = TABLE3_PAPER["rows"][r["row"]]
        assert [float(r[c]) for c in PAPER_COLUMNS] == [printed["north"], printed["east"], printed["position"]]
    md = tables.experiment_table(folder, "md")
    tex = tables.experiment_table(folder, "latex")
    assert md.startswith("**table3: maximal errors (m), the layout of the paper's Table 3**\n")
    assert r"\caption{table3: maximal errors (m), the layout of the paper's Table 3}" in tex
    for row, p in TABLE3_PAPER["rows"].items():
        cells = [f"{p['north']:.1f}", f"{p['east']:.1f}", f"{p['position']:.1f}"]
        md_line = next(ln for ln in md.splitlines() if ln.startswith(f"| {row} |"))
        tex_line = next(ln for ln in tex.splitlines() if ln.startswith(f"{row} & "))
        assert all(f"| {c} |" in md_line for c in cells), md_line
        assert all(f"${c}$" in tex_line for c in cells), tex_line
    assert "| North paper |" in md and "East paper" in tex and "Position paper" in tex
    assert "(284.5 < |-384.4|), CKF (109.1 < |-118.6|)" in md  # the self-consistency note, from these values


@pytest.mark.parametrize("paper", [False, None], ids=["no-paper-key", "paper-null"])
def test_no_paper_block_no_paper_columns(tmp_path, paper):
    folder = fake_experiment(tmp_path / "table3", paper)
    header = next(csv.reader(io.StringIO(tables.experiment_table(folder, "csv"))))
    assert header[0] == "row" and not [c for c in header if "paper" in c]
    md = tables.experiment_table(folder, "md")
    tex = tables.experiment_table(folder, "latex")
    assert md.startswith("**table3: maximal errors (m)**\n") and r"\caption{table3: maximal errors (m)}" in tex
    md_head = next(ln for ln in md.splitlines() if ln.startswith("| Row |"))
    tex_head = next(ln for ln in tex.splitlines() if ln.startswith("Row & "))
    assert "paper" not in md_head and "paper" not in tex_head and md_head.count("|") == 12  # 11 columns
    for text in (md, tex):
        assert NOTE not in text and "not self-consistent" not in text
    assert all(g.paper is None for g in results.load_experiment(folder).groups)


def test_the_note_of_the_manifest_appears_under_the_table(tmp_path):
    folder = fake_experiment(tmp_path / "table3", TABLE3_PAPER)
    md = tables.experiment_table(folder, "md")
    notes = [ln[2:] for ln in md.splitlines() if ln.startswith("- ")]
    assert notes[-1] == NOTE and notes[-2].startswith("The paper's tables are not self-consistent")
    assert NOTE.replace("_", r"\_") + r"\par" in tables.experiment_table(folder, "latex")
    assert NOTE not in tables.experiment_table(folder, "csv")
    other = fake_experiment(tmp_path / "other", {**TABLE3_PAPER, "note": "Another note."})
    assert "- Another note.\n" in tables.experiment_table(other, "md") and NOTE not in tables.experiment_table(
        other, "md"
    )


def test_sweep_points_get_no_paper_values(tmp_path):
    folder = fake_experiment(
        tmp_path / "table3",
        TABLE3_PAPER,
        points=({"initial_errors.phi_z_deg": 1.0}, {"initial_errors.phi_z_deg": 30.0}),
    )
    assert all(g.paper is None for g in results.load_experiment(folder).groups)
    assert "paper_north_m" not in tables.experiment_table(folder, "csv")
    assert NOTE not in tables.experiment_table(folder, "md")


@pytest.mark.parametrize(
    "paper, title", [(TABLE3_PAPER, "table3: position errors (paper Figure 6)"), (False, "table3: position errors")]
)
def test_error_figure_title_from_the_manifest(tmp_path, monkeypatch, paper, title):
    folder = fake_experiment(tmp_path / "table3", paper, series=True)
    seen = {}
    monkeypatch.setattr(figures, "save_figure", lambda fig, stem: [str(stem)])
    monkeypatch.setattr(figures, "track_figure", lambda lat, lon, *estimates_and_title: None)
    monkeypatch.setattr(
        figures,
        "error_figure",
        lambda groups, t_from, t: seen.update(title=t, t_from=t_from, labels=[g[0] for g in groups]),
    )
    assert figures.plot_experiment(folder, tmp_path / "fig") == [str(tmp_path / "fig" / s) for s in ("track", "errors")]
    assert seen == {"title": title, "t_from": 900.0, "labels": ["EKF", "CKF"]}


def nees_metrics(row: str, k: int) -> dict:
    """CKF consistent; EKF's run 1 with its 17-state NEES far above the band (and no DVL NIS)."""
    out = {
        "mean_nees_7": 7.1,
        "mean_nees_7_band": [5.5, 8.7],
        "mean_nees_17": 17.2 + k,
        "mean_nees_17_band": [14.5, 19.5],
        "mean_nis_bd": 8.0,
        "mean_nis_bd_band": [7.9, 8.1],
        "nis_updates_bd": 100,
    }
    if row == "EKF" and k == 1:
        out["mean_nees_17"] = 361.0
    if row == "CKF":
        out.update(mean_nis_dvl=2.0, mean_nis_dvl_band=[1.98, 2.02], nis_updates_dvl=500)
    return out


def test_nees_outside_its_band_is_flagged_by_line_in_every_format(tmp_path):
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    folder = fake_experiment(tmp_path / "table3", False, extra=nees_metrics)
    flag = "EKF: 1 of 2 runs: mean_nees_17 outside its 95 % band [14.5, 19.5] (mean 189)"
    md, tex = tables.experiment_table(folder, "md"), tables.experiment_table(folder, "latex")
    assert flag in md and flag.replace("_", r"\_").replace("%", r"\%") in tex
    assert "CKF: " not in md.split("NEES outside")[1] and "mean_nees_7 outside" not in md  # consistent: not flagged
    assert "NEES 17" not in md.splitlines()[2]  # the columns only with --consistency
    res = CliRunner().invoke(cli.app, ["table", str(folder), "--consistency"])
    assert res.exit_code == 0, res.output
    head = next(ln for ln in res.output.splitlines() if ln.startswith("| Row |"))
    assert head.endswith("| NEES 7 [95 % band] | NEES 17 [95 % band] | NIS bd [95 % band] | NIS dvl [95 % band] |")
    ekf = next(ln for ln in res.output.splitlines() if ln.startswith("| EKF |"))
    ckf = next(ln for ln in res.output.splitlines() if ln.startswith("| CKF |"))
    assert ekf.endswith("| 7.10 [5.50, 8.70] | 189 [14.5, 19.5] | 8.00 [7.90, 8.10] |  |"), ekf
    assert ckf.endswith("| 7.10 [5.50, 8.70] | 17.7 [14.5, 19.5] | 8.00 [7.90, 8.10] | 2.00 [1.98, 2.02] |"), ckf
    assert flag in res.output and "a consistent filter gives 7, 17" in res.output.lower()
    rows = list(
        csv.DictReader(
            io.StringIO(CliRunner().invoke(cli.app, ["table", str(folder), "--format", "csv", "--consistency"]).output)
        )
    )
    by_row = {r["row"]: r for r in rows}
    assert (
        by_row["EKF"]["mean_nees_17_outside_band_runs"] == "1"
        and by_row["CKF"]["mean_nees_17_outside_band_runs"] == "0"
    )
    assert float(by_row["EKF"]["mean_nees_17"]) == (17.2 + 361.0) / 2 and by_row["EKF"]["mean_nis_dvl"] == ""
    assert [float(by_row["CKF"][f"mean_nis_dvl_band_{e}"]) for e in ("lo", "hi")] == [1.98, 2.02]
    assert "mean_nees_7" not in csv_rows(folder)[0]  # the plain CSV keeps its columns


def test_a_consistent_experiment_gets_no_flag(tmp_path):
    folder = fake_experiment(tmp_path / "table3", False, extra=lambda row, k: {**nees_metrics("CKF", k)})
    for fmt in ("md", "latex"):
        assert "NEES outside" not in tables.experiment_table(folder, fmt)
    assert all(g.consistency["mean_nees_17"].runs_outside == 0 for g in results.load_experiment(folder).groups)


def _ensemble_experiment(folder: Path, inflate: dict, full: bool = True) -> Path:
    """Table 3's rows with 20 runs each whose series hold chi-square NEES (7, 17) and Beidou NIS
    (dim 8) draws, each row's statistic multiplied by inflate[row] (1: consistent); full=False:
    without the 17-state NEES, as a replay without true sensor errors."""
    rng, runs = np.random.default_rng(2), []
    t = np.arange(1.0, 1201.0)
    for row in ("EKF", "CKF"):
        for k in range(20):
            d = folder / f"{row.lower()}_r{k:03d}"
            d.mkdir(parents=True)
            runs.append(d.name)
            (d / "config.yaml").write_text(json.dumps({"sensors": ["bd"], "metrics": {"eval_start_s": 100.0}}))
            m = {
                "max_north_error_m": 1.0,
                "max_east_error_m": 1.0,
                "max_position_error_m": 1.0,
                "rmse_position_m": 1.0,
                "final_position_error_m": 1.0,
                "nis_dim_bd": 8,
            }
            (d / "metrics.json").write_text(
                json.dumps(
                    {"experiment": "table3", "row": row, "run_index": k, "point": {}, "metrics": m, "diverged": False}
                )
            )
            updates = rng.integers(1, 3, len(t)).astype(float)
            np.savez(
                d / "series.npz",
                t_s=t,
                nees=inflate[row] * rng.chisquare(7, len(t)),
                **({"nees_17": rng.chisquare(17, len(t))} if full else {}),
                nis_bd=inflate[row] * np.array([rng.chisquare(8, int(u)).sum() for u in updates]),
                nis_updates_bd=updates,
                north_error_m=rng.normal(0, 2, len(t)),
                north_sigma_m=np.full(len(t), 2.0),
                east_error_m=rng.normal(0, 1, len(t)),
                east_sigma_m=np.full(len(t), 2.0),
                est_clock_bias_m=rng.normal(0, 3, len(t)),
                true_clock_bias_m=np.zeros(len(t)),
                sigma_clock_bias_m=np.full(len(t), 3.0),
                position_error_m=np.ones(len(t)),
                truth_lat_deg=45.0 + t * 1e-6,
                truth_lon_deg=126.0 + t * 1e-6,
                est_lat_deg=45.0 + t * 1e-6,
                est_lon_deg=126.0 + t * 1e-6,
                truth_vE_mps=np.full(len(t), 3.0),
                est_vE_mps=3.0 + rng.normal(0, 0.5, len(t)),
                sigma_dvE_mps=np.full(len(t), 0.5),
                truth_vN_mps=np.zeros(len(t)),
                est_vN_mps=rng.normal(0, 0.5, len(t)),
                sigma_dvN_mps=np.ones(len(t)),
                truth_heading_deg=np.full(len(t), 359.95),  # the error wraps through North
                est_heading_deg=(359.95 + rng.normal(0, 0.1, len(t))) % 360.0,
                sigma_phi_z_rad=np.full(len(t), np.deg2rad(0.1)),
            )
    (folder / "experiment.json").write_text(
        json.dumps({"experiment": "table3", "rows": ["EKF", "CKF"], "points": [{}], "runs": runs})
    )
    return folder


def _normalised_means(table: str, state: str) -> list[float]:
    """The means of a state's row of the normalised-error table, each cell 'mean [lo, hi]' with lo <= mean <= hi."""
    row = next(ln for ln in table.splitlines() if ln.startswith(f"| {state} |"))
    cells = [c.split() for c in row.strip("|").split("|")[1:]]
    assert all(float(lo.strip("[,")) <= float(m) <= float(hi.strip("]")) for m, lo, hi in cells), row
    return [float(m) for m, _, _ in cells]


def test_table_and_plot_consistency_give_the_ensemble_nees_and_nis_with_their_bands(tmp_path):
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    folder = _ensemble_experiment(tmp_path / "table3", {"EKF": 1.6, "CKF": 1.0})
    res = CliRunner().invoke(cli.app, ["table", str(folder), "--consistency"])
    assert res.exit_code == 0, res.output
    ensemble = res.output.split("**Ensemble consistency")[1]
    ekf = next(ln for ln in ensemble.splitlines() if ln.startswith("| EKF |"))
    ckf = next(ln for ln in ensemble.splitlines() if ln.startswith("| CKF |"))
    cells = {row: [c.strip() for c in ln.strip("|").split("|")] for row, ln in (("EKF", ekf), ("CKF", ckf))}
    assert cells["CKF"][1] == "20" and not any("!" in c for c in cells["CKF"]), ckf  # consistent: about 1, in band
    assert cells["EKF"][2].startswith("1.6") and cells["EKF"][2].endswith("!") and cells["EKF"][4].endswith("!"), ekf
    assert not cells["EKF"][3].endswith("!")  # its 17-state NEES is consistent
    assert "Flagged (!): EKF nees_7; EKF nis_bd." in ensemble
    norm = ensemble.split("Normalised squared errors")[1]
    means = {state: _normalised_means(norm, state) for state in ("north_position", "clock_bias_m")}
    assert all(abs(v - 1.0) < 0.1 for v in means["north_position"] + means["clock_bias_m"]), (
        means
    )  # sigma 2 m, error 2 m
    expected = {"east_velocity": 1.0, "north_velocity": 0.25, "heading": 1.0}  # wrapped, degrees against radians
    for state, value in expected.items():
        assert all(abs(v - value) < 0.1 * value for v in _normalised_means(norm, state)), state
    res = CliRunner().invoke(cli.app, ["plot", str(folder), "--consistency", "--out", str(tmp_path / "figs")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "figs" / "consistency.png").stat().st_size > 10_000


def test_a_replay_without_true_sensor_errors_gets_its_7_state_ensemble_nees(tmp_path):
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    folder = _ensemble_experiment(tmp_path / "table3", {"EKF": 1.0, "CKF": 1.0}, full=False)
    res = CliRunner().invoke(cli.app, ["table", str(folder), "--consistency"])
    assert res.exit_code == 0, res.output
    head = next(ln for ln in res.output.split("**Ensemble consistency")[1].splitlines() if ln.startswith("| Line |"))
    assert "NEES 7" in head and "NEES 17" not in head and "NIS bd" in head, head
    res = CliRunner().invoke(cli.app, ["plot", str(folder), "--consistency", "--out", str(tmp_path / "figs")])
    assert res.exit_code == 0 and (tmp_path / "figs" / "consistency.png").is_file(), res.output


def test_table_consistency_names_the_lines_without_series(tmp_path):
    from typer.testing import CliRunner

    from navbench.cli import main as cli

    folder = fake_experiment(tmp_path / "table3", False, extra=nees_metrics)
    res = CliRunner().invoke(cli.app, ["table", str(folder), "--consistency"])
    assert res.exit_code == 0, res.output
    assert "Left out (a run without the NEES series of series.npz): EKF, CKF." in res.output


def test_table_columns_adds_named_metrics_in_every_format_and_refuses_unknown_ones(tmp_path):
    """`navbench table --columns KEY,...`: each metrics.json key as its mean and std over a line's runs."""
    folder = fake_experiment(
        tmp_path / "table3",
        TABLE3_PAPER,
        extra=lambda row, k: {"cep95_m": 2.0 + k, "max_heading_error_deg": -0.5 if row == "EKF" else 0.25},
    )
    csv_text = tables.experiment_table(folder, "csv", "cep95_m,max_heading_error_deg")
    rows = {r["row"]: r for r in csv.DictReader(io.StringIO(csv_text))}
    assert float(rows["EKF"]["cep95_m_mean"]) == 2.5 and float(rows["EKF"]["cep95_m_std"]) == pytest.approx(
        np.sqrt(0.5)
    )
    assert float(rows["CKF"]["max_heading_error_deg_mean"]) == 0.25
    md = tables.experiment_table(folder, "md", "cep95_m")
    assert "cep95_m mean ± std" in md and "| 2.50 ± 0.707 |" in md
    assert r"cep95\_m mean" in tables.experiment_table(folder, "latex", "cep95_m")
    with pytest.raises(ValueError, match=r"--columns: 'cep50_m' is not a metric of every run \(the metrics: cep95_m, "):
        tables.experiment_table(folder, "md", "cep95_m,cep50_m")
    with pytest.raises(ValueError, match="--columns: must be short, all or metric keys"):
        tables.experiment_table(folder, "md", "cep95_m,")


def _series(n_runs, t_end_s, rng):
    t = np.linspace(0.0, t_end_s, 200)
    return [
        {
            "t_s": t,
            **{k: rng.normal(0, 1, len(t)) for k in ("north_error_m", "east_error_m")},
            "position_error_m": np.abs(rng.normal(0, 1, len(t))),
        }
        for _ in range(n_runs)
    ]


@pytest.mark.parametrize("n_runs", [3, figures.FEW_RUNS + 1])
def test_error_figure_draws_few_runs_each_and_many_as_a_band(n_runs):
    """Issue 23 item 12: up to FEW_RUNS runs each run's line and no band (nor a '5-95 %' label);
    more, the median and the band; panel (d) on its own time axis over the whole run."""
    rng = np.random.default_rng(0)
    groups = [("EKF", _series(n_runs, 510.0, rng)), ("CKF", _series(n_runs, 510.0, rng))]
    fig = figures.error_figure(groups, t_from_s=100.0)
    (a, _, c, d) = fig.axes
    few = n_runs <= figures.FEW_RUNS
    assert len(a.get_lines()) == (2 * n_runs if few else 2) + 1  # + the zero line
    assert bool(a.collections) != few and ("5-95 %" in c.get_xlabel()) != few
    assert c.get_xlabel().startswith("Time (s), from t = 100 s") and a.get_xlim()[0] > 50.0
    assert d.get_xlim()[0] < 50.0 and "the whole run" in d.get_xlabel()  # not sharing (a)-(c)'s axis: no blank half
    figures.plt.close(fig)


def test_the_time_axis_unit_follows_the_window():
    assert [figures.time_unit(s)[0] for s in (510.0, 1200.0, 3600.0, 10800.0, 36000.0)] == ["s", "s", "min", "min", "h"]


def _labelled_ticks(ax) -> list[str]:
    """The y tick labels drawn within the axis's view."""
    ax.figure.canvas.draw()
    lo, hi = sorted(ax.get_ylim())
    return [t.get_text() for t in ax.get_yticklabels() if t.get_text() and lo <= t.get_position()[1] <= hi]


def _figures(span: float, rng) -> list:
    """An error, a consistency and a sweep figure of 3 runs a line, their second line `span` times the first."""
    errors = [
        ("EKF", _series(3, 600.0, rng)),
        ("CKF", [{k: v * (span if k != "t_s" else 1.0) for k, v in r.items()} for r in _series(3, 600.0, rng)]),
    ]
    t = np.linspace(0.0, 600.0, 100)
    ensemble = [
        (
            label,
            EnsembleConsistency(
                {
                    "nees_7": SimpleNamespace(
                        value=m * (6.0 + np.sin(t / 50.0)),
                        lo=np.full(100, 4.4 * m),
                        hi=np.full(100, 10.2 * m),
                        dim=7,
                        runs=3,
                    )
                },
                {},
            ),
            t,
        )
        for label, m in (("SINS/DVL", 1.0), ("SINS/BD", span))
    ]
    points = [
        AggregatedLine(
            "e",
            row,
            {"dvl.interval_s": x},
            runs=3,
            diverged=0,
            metrics=dict.fromkeys(figures.SWEPT, MetricStatistics(m * x, 0.1 * m * x, m * x, 1.3 * m * x)),
        )
        for row, m in (("a", 10.0), ("b", 10.0 * span))
        for x in (1.0, 1.5, 2.0)
    ]
    return [
        figures.error_figure(errors, t_from_s=60.0),
        figures.consistency_figure(ensemble),
        figures.sweep_figure(points),
    ]


@pytest.mark.parametrize("span", [2.0, 300.0], ids=["alike", "apart"])
def test_an_axis_is_logarithmic_only_where_its_lines_are_far_apart_and_always_has_labelled_ticks(span):
    """Issue 23 item 12: with few runs and lines of one size, every y axis is linear; with one line
    300 times another, the axes they share are logarithmic (symlog for signed errors), since a
    linear one would flatten the smaller, while the difference panel, without a transient that
    dwarfs its scored window, stays linear; every y axis shows at least two labelled ticks."""
    apart = span > figures.WIDE
    expected = (
        [["symlog", "symlog", "log", "linear"], ["log"], ["log", "log"]]
        if apart
        else [["linear"] * 4, ["linear"], ["linear"] * 2]
    )
    for fig, scales in zip(_figures(span, np.random.default_rng(1)), expected):
        assert [ax.get_yscale() for ax in fig.axes] == scales
        for ax in fig.axes:
            assert len(_labelled_ticks(ax)) >= 2, (ax.get_ylabel(), ax.get_ylim(), _labelled_ticks(ax))
        figures.plt.close(fig)


def test_a_logarithmic_axis_within_three_decades_is_ticked_at_1_2_5():
    """Values from 2 to 70 hold one decade's tick (10): the 1-2-5 ticks label 2, 5, 10, 20, 50."""
    fig, ax = figures.plt.subplots()
    ax.plot([0.0, 1.0], [2.0, 70.0])
    figures._log_if_wide(ax, [[2.0, 70.0]])
    assert ax.get_yscale() == "log" and {"5", "10", "20", "50"} <= set(_labelled_ticks(ax))
    figures.plt.close(fig)
