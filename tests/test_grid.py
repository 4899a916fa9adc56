"""Sweeps from the command line (issue 23 item 11): `navbench run CONFIG --grid KEY=V1,V2,...`
(Hydra's multirun form, a --set sweep.grid.KEY=[V1,V2,...]), `--plan`, the variant folder's
short name (a bad --grid: tests/test_bad_input.py). One real run (two runs of one compile structure)."""

import json

import pytest

from helpers import PAPER_BASE, navbench, write_yaml
from navbench.pipeline import runs

TINY = {
    "extends": str(PAPER_BASE),
    "name": "tiny",
    "duration_s": 20.0,
    "metrics": {"eval_start_s": 0.0, "record_interval_s": 1.0},
    "monte_carlo": 1,
}
GRID = ["--grid", "beidou.interval_s=0.5,2", "--grid", "dvl.interval_s=0.1,1"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return write_yaml(tmp_path_factory.mktemp("grid") / "tiny.yaml", TINY)


def plan_lines(proc) -> list[list[str]]:
    """The cells of --plan's run lines (header left out)."""
    assert proc.returncode == 0, proc.stderr
    rows = [ln.strip("|").split("|") for ln in proc.stdout.splitlines() if ln.startswith("| tiny")]
    return [[c.strip() for c in row] for row in rows]


def test_plan_lists_every_combination_and_its_folder_without_jax_or_running(tiny, tmp_path, no_jax):
    proc = navbench("run", tiny, *GRID, "--out", tmp_path / "runs", "--plan", env=no_jax)
    lines = plan_lines(proc)
    assert [ln[2] for ln in lines] == [
        "beidou.interval_s=0.5, dvl.interval_s=0.1",
        "beidou.interval_s=0.5, dvl.interval_s=1",
        "beidou.interval_s=2, dvl.interval_s=0.1",
        "beidou.interval_s=2, dvl.interval_s=1",
    ]
    assert (
        {ln[3] for ln in lines} == {"ckf"} and {ln[4] for ln in lines} == {"0"} and {ln[5] for ln in lines} == {"run"}
    )
    folder = (
        tmp_path
        / "runs"
        / f"tiny+{runs.variant(['sweep.grid.beidou.interval_s=[0.5,2]', 'sweep.grid.dvl.interval_s=[0.1,1]'])}"
    )
    assert folder.name == "tiny+grid-beidou-interval-s-77cdf8"  # short: the swept keys' paths, the rest in the hash
    assert len({ln[6] for ln in lines}) == 4 and all(
        ln[6].startswith(f"{folder}/tiny_beidou-interval-s-") for ln in lines
    )
    assert f"{folder}: overrides sweep.grid.beidou.interval_s=[0.5,2] sweep.grid.dvl.interval_s=[0.1,1]" in proc.stdout
    assert "4 runs: 0 done" in proc.stdout and "4 to run" in proc.stdout
    assert not (tmp_path / "runs").exists()  # nothing written
    # --set sweep.grid.KEY=[...] is the same batch, the same folders; validate counts it
    same = navbench(
        "run",
        tiny,
        "--set",
        "sweep.grid.beidou.interval_s=[0.5,2]",
        "--set",
        "sweep.grid.dvl.interval_s=[0.1,1]",
        "--out",
        tmp_path / "runs",
        "--plan",
        env=no_jax,
    )
    assert plan_lines(same) == lines
    counted = navbench("validate", tiny, *GRID, env=no_jax)
    assert counted.returncode == 0 and counted.stdout.endswith(
        "# 4 runs = 1 row(s) x 4 sweep point(s) x 1 Monte Carlo run(s)\n"
    )
    # a --grid over a key the file sweeps replaces its values, and crosses the file's other swept keys
    swept = write_yaml(
        tmp_path / "swept.yaml", {**TINY, "sweep": {"grid": {"beidou.interval_s": [1, 2, 4], "seed": [1, 2]}}}
    )
    crossed = navbench("validate", swept, *GRID, env=no_jax)
    assert crossed.returncode == 0 and "# 8 runs = 1 row(s) x 8 sweep point(s)" in crossed.stdout, crossed.stderr


def test_a_grid_run_goes_to_short_folders_resumes_and_a_wider_grid_copies_what_it_has(tiny, tmp_path, env):
    """Two runs of one compile structure (the noise is no part of it); then --plan sees them done,
    and a grid with a third value copies the two (another variant) and runs one."""
    out = tmp_path / "runs"
    proc = navbench(
        "run", tiny, "--grid", "beidou.pseudorange_noise_m=4,6", "--executor", "serial", "--out", out, env=env
    )
    assert proc.returncode == 0, proc.stderr
    [folder] = out.iterdir()
    assert folder.name == f"tiny+{runs.variant(['sweep.grid.beidou.pseudorange_noise_m=[4,6]'])}"
    assert folder.name.startswith("tiny+grid-beidou-pseudorange-noise-m-")
    manifest = json.loads((folder / "experiment.json").read_text())
    assert manifest["overrides"] == ["sweep.grid.beidou.pseudorange_noise_m=[4,6]"]
    assert manifest["points"] == [{"beidou.pseudorange_noise_m": 4}, {"beidou.pseudorange_noise_m": 6}]
    assert manifest["runs"] == [f"tiny_{runs.point_slug(p)}_r000" for p in manifest["points"]]
    assert sorted(p.parent.name for p in folder.glob("*/metrics.json")) == sorted(manifest["runs"])
    assert "Overrides of every line (--set): sweep.grid.beidou.pseudorange_noise_m=[4,6]." in proc.stdout
    again = navbench("run", tiny, "--grid", "beidou.pseudorange_noise_m=4,6", "--out", out, "--plan", env=env)
    assert [ln[5] for ln in plan_lines(again)] == ["done", "done"] and "2 runs: 2 done" in again.stdout
    wider = navbench("run", tiny, "--grid", "beidou.pseudorange_noise_m=4,6,8", "--out", out, "--plan", env=env)
    assert [ln[5] for ln in plan_lines(wider)] == ["copy", "copy", "run"]
    assert [
        ln[5]
        for ln in plan_lines(
            navbench(
                "run", tiny, "--grid", "beidou.pseudorange_noise_m=4,6,8", "--out", out, "--plan", "--no-reuse", env=env
            )
        )
    ] == ["run"] * 3
    listed = navbench("ls", out, env=env)
    assert listed.returncode == 0 and f"| {folder.name} | - | 2 | 2 | 2 | 0 | 0 | 0 |" in listed.stdout, listed.stdout
    assert "sweep.grid.beidou.pseudorange_noise_m=[4,6] |" in listed.stdout


def test_variant_names_are_short_unique_and_keep_the_folders_of_an_earlier_navbench(tmp_path):
    # the names the README and docs show are unchanged (a readable part of up to 32 characters is as before)
    assert runs.variant(["duration_s=1200"]) == "duration-s-1200-e87a68"
    assert runs.variant(["filter.kind=ekf"]) == "filter-kind-ekf-e0c071"
    many = ["beidou.pseudorange_noise_m=4", "initial_errors.lat_deg=0.1", "dvl.velocity_noise_mps=0.02"]
    name = runs.variant(many)
    assert name == "beidou-pseudorange-noise-m-4-" + name[-6:] and len(name) <= runs.VARIANT_CHARS + 7
    assert runs.variant(many[:2]) != name and runs.variant(many[::-1]) == name
    assert len(runs.variant(["trajectory.segments.1.accel_north_mps2=0.035"])) <= runs.VARIANT_CHARS + 7
    # a folder of the same overrides named by an earlier navbench (up to 64 readable characters) keeps its name
    earlier = tmp_path / f"tiny+beidou-pseudorange-noise-m-4-initial-errors-lat-deg-0-1-dvl-velocity-noi-{name[-6:]}"
    assert runs.experiment_folder(tmp_path, "tiny", many) == tmp_path / f"tiny+{name}"
    earlier.mkdir()
    assert runs.experiment_folder(tmp_path, "tiny", many) == earlier


def test_a_folder_that_records_other_overrides_is_refused(tiny, tmp_path, env):
    """Two override sets whose 6-digit hashes are one would share a folder: experiment.json says
    whose it is, and the other is refused in one line."""
    folder = runs.experiment_folder(tmp_path, "tiny", ["seed=3"])
    folder.mkdir(parents=True)
    (folder / "experiment.json").write_text(json.dumps({"experiment": "tiny", "runs": [], "overrides": ["seed=4"]}))
    proc = navbench("run", tiny, "--set", "seed=3", "--out", tmp_path, "--plan", env=env)
    assert (
        proc.returncode == 2
        and proc.stderr
        == f"error: {folder}: holds the runs of other overrides (seed=4; its "
        "experiment.json): their variant's hash is this one's; use another --out\n"
    )
    (folder / "experiment.json").write_text(
        json.dumps({"experiment": "tiny", "runs": [], "overrides": ["seed=3", "monte_carlo=2"]})
    )
    assert navbench("run", tiny, "--set", "seed=3", "--out", tmp_path, "--plan", env=env).returncode == 0
