"""The results table at scale: N synthetic complete runs (metrics.json with the metric keys of a
paper run, tiny files), then the table rebuilt from the folders (what the end of a batch does),
one table write (what each periodic update does), and the runs read back for `navbench table`
from the table and from the folders. `python -m bench.results_table [N]` prints the medians.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace

from bench.timing import median_time
from navbench import config, store
from navbench.pipeline import results_table
from navbench.report import results

METRICS = {
    "max_north_error_m": -1.6,
    "max_east_error_m": 1.76,
    "max_position_error_m": 1.9,
    "rmse_position_m": 0.64,
    "final_position_error_m": 1.27,
    "mean_nees_7": 7.19,
    "mean_nees_7_band": [5.3, 8.93],
    "mean_nees_17": 361.1,
    "mean_nees_17_band": [14.6, 19.58],
    "mean_nees": 7.19,
    "mean_nis_bd": 8.01,
    "mean_nis_bd_band": [7.94, 8.06],
    "nis_updates_bd": 19802,
    "mean_nis_dvl": 1.0,
    "mean_nis_dvl_band": [1.99, 2.01],
    "nis_updates_dvl": 99010,
    "nees_in_band": True,
}


def make_experiment(root: Path, n: int) -> tuple[Path, list]:
    """n complete runs of a one-key sweep (10 points) under root/exp, and their tasks (with the
    paper's base config: its keys are the table's config.* columns)."""
    rundir, tasks = root / "exp", []
    exp = config.load(Path(__file__).resolve().parents[1] / "configs" / "paper" / "base.yaml", ["name=exp"])
    for i in range(n):
        point = {"initial_errors.phi_z_deg": float(i % 10)}
        run_id = f"exp_p{i % 10}_r{i // 10:04d}"
        marker = {
            "experiment": "exp",
            "row": None,
            "run_index": i // 10,
            "seed": 2014,
            "run_id": run_id,
            "point": point,
            "config_key": "0123456789abcdef",
            "metrics": dict(METRICS),
            "cases": {"c_both": 21600},
            "fusion_tick_s": 0.05,
            "diverged": False,
            "failure": "",
            "diverged_at_s": None,
            "wall_s": 10.0,
        }
        store.write_run(rundir / run_id, {"config.yaml": b"{}\n", "series.npz": b"x" * 64}, marker, lambda f: False)
        tasks.append(
            SimpleNamespace(folder=rundir / run_id, exp=exp, run_index=i // 10, point=point, label=f"exp/{run_id}")
        )
    store.write_json(
        rundir / "experiment.json",
        {
            "experiment": "exp",
            "rows": [None],
            "runs": [t.folder.name for t in tasks],
            "points": [{"initial_errors.phi_z_deg": float(p)} for p in range(10)],
        },
    )
    return rundir, tasks


def run(n: int = 2000) -> list[dict]:
    with tempfile.TemporaryDirectory(prefix="navbench-bench-table-") as tmp:
        rundir, tasks = make_experiment(Path(tmp), n)
        writer = results_table.Writer(tasks)
        rebuild = median_time(lambda: writer.close({}), repeat=3)
        rows = [writer.rows[t.folder] for t in tasks]
        write = median_time(lambda: results_table.write_table(rundir, rows, ["initial_errors.phi_z_deg"]), repeat=5)
        manifest = results.read_manifest(rundir)
        from_table = median_time(lambda: results.load_results(rundir, manifest), repeat=5)
        assert results.from_table(rundir, manifest) is not None
        (rundir / results_table.TABLE).unlink()
        from_folders = median_time(lambda: results.load_results(rundir, manifest), repeat=5)
        size = (rundir / results_table.CSV).stat().st_size
    return [
        {
            "runs": n,
            "rebuild from folders (s)": rebuild,
            "write parquet+csv (s)": write,
            "load_results from table (s)": from_table,
            "load_results from folders (s)": from_folders,
            "results.csv (kB)": size / 1e3,
        }
    ]


if __name__ == "__main__":
    for row in run(int(sys.argv[1]) if len(sys.argv) > 1 else 2000):
        print(row)
