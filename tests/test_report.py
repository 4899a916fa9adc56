"""Tables and figure titles of run folders take the paper's values, names and note from the
batch manifest's "paper" block (runs/<experiment>/experiment.json), not from code."""

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest

from navbench import figures, results, tables

NOTE = "The CKF row is the configuration of Table 2's SINS/BD/DVL row (so are the paper's figures)."
TABLE3_PAPER = {"table": "Table 3", "figure": "Figure 6", "note": NOTE,
                "rows": {"EKF": {"north": -384.4, "east": -255.0, "position": 284.5},
                         "CKF": {"north": -118.6, "east": -98.7, "position": 109.1}}}
PAPER_COLUMNS = ["paper_north_m", "paper_east_m", "paper_position_m"]


def fake_experiment(folder: Path, paper, points=({},), runs_per_line=2, series=False) -> Path:
    """Run folders of Table 3's rows (EKF, CKF) and a manifest; paper=False leaves the key out."""
    rng, runs = np.random.default_rng(1), []
    for row in ("EKF", "CKF"):
        for j, point in enumerate(points):
            for k in range(runs_per_line):
                d = folder / f"{row.lower()}{f'_p{j}' if point else ''}_r{k:03d}"
                d.mkdir(parents=True)
                runs.append(d.name)
                (d / "config.yaml").write_text(json.dumps({"sensors": ["bd", "dvl"], "metrics": {"eval_start_s": 900.0}}))
                m = {"max_north_error_m": rng.normal(0, 3), "max_east_error_m": rng.normal(0, 3),
                     "max_position_error_m": rng.uniform(1, 5), "rmse_position_m": 1.0, "final_position_error_m": 1.0}
                (d / "metrics.json").write_text(json.dumps({"experiment": "table3", "row": row, "run_index": k,
                                                             "point": point, "metrics": m, "diverged": False}))
                if series:
                    t = np.arange(0.0, 2000.0, 10.0)
                    np.savez(d / "series.npz", t_s=t, north_error_m=t * 0, east_error_m=t * 0, position_error_m=t * 0 + 1,
                             truth_lat_deg=45.0 + t * 1e-6, truth_lon_deg=126.0 + t * 1e-6)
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
    assert all(g["paper"] is None for g in results.load_experiment(folder).groups)


def test_the_note_of_the_manifest_appears_under_the_table(tmp_path):
    folder = fake_experiment(tmp_path / "table3", TABLE3_PAPER)
    md = tables.experiment_table(folder, "md")
    notes = [ln[2:] for ln in md.splitlines() if ln.startswith("- ")]
    assert notes[-1] == NOTE and notes[-2].startswith("The paper's tables are not self-consistent")
    assert NOTE.replace("_", r"\_") + r"\par" in tables.experiment_table(folder, "latex")
    assert NOTE not in tables.experiment_table(folder, "csv")
    other = fake_experiment(tmp_path / "other", {**TABLE3_PAPER, "note": "Another note."})
    assert "- Another note.\n" in tables.experiment_table(other, "md") and NOTE not in tables.experiment_table(other, "md")


def test_sweep_points_get_no_paper_values(tmp_path):
    folder = fake_experiment(tmp_path / "table3", TABLE3_PAPER, points=({"initial_errors.phi_z_deg": 1.0},
                                                                       {"initial_errors.phi_z_deg": 30.0}))
    assert all(g["paper"] is None for g in results.load_experiment(folder).groups)
    assert "paper_north_m" not in tables.experiment_table(folder, "csv")
    assert NOTE not in tables.experiment_table(folder, "md")


@pytest.mark.parametrize("paper, title", [(TABLE3_PAPER, "table3: position errors (paper Figure 6)"),
                                          (False, "table3: position errors")])
def test_error_figure_title_from_the_manifest(tmp_path, monkeypatch, paper, title):
    folder = fake_experiment(tmp_path / "table3", paper, series=True)
    seen = {}
    monkeypatch.setattr(figures, "save_figure", lambda fig, stem: [str(stem)])
    monkeypatch.setattr(figures, "track_figure", lambda lat, lon: None)
    monkeypatch.setattr(figures, "error_figure", lambda groups, t_from, t: seen.update(title=t, t_from=t_from,
                                                                                       labels=[g[0] for g in groups]))
    assert figures.plot_experiment(folder, tmp_path / "fig") == [str(tmp_path / "fig" / s) for s in ("track", "errors")]
    assert seen == {"title": title, "t_from": 900.0, "labels": ["EKF", "CKF"]}
