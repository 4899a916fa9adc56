"""The commands that make or browse data files, registered by navbench.cli.main: `simulate` (a
run's streams as CSV), `ls` (what a runs folder holds), `prune` (its stale runs), `compare` (two
experiments or rows) and `golden`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from navbench.cli.args import ConfigArg, SetOpt, check_out, fail


def simulate(
    cfg: ConfigArg,
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="Output folder.")],
    set_: SetOpt = None,
    truth_rate_hz: Annotated[float, typer.Option(metavar="HZ", help="Truth sampling rate of truth.csv.")] = 10.0,
    run_index: Annotated[
        int, typer.Option(metavar="K", help="The Monte Carlo run (its random streams) to simulate.")
    ] = 0,
):
    """Simulate the truth and the sensors (of the first run of a batch file) as a recording
    (docs/recordings.md: recording.yaml, one CSV per stream with unit-named columns and shortest
    round-trip floats, reference.csv at every fusion tick; beidou.csv with each satellite's ECEF
    position and velocity at transmit time), truth.csv and the track figure."""
    from navbench import __version__, config, store
    from navbench.pipeline import batch_file
    from navbench.recordings import recording, tracks
    from navbench.report import figures
    from navbench.sensors import simulation

    check_out(out)
    try:
        exp = batch_file.load(cfg, set_ or [])[0].exp  # simulation.recording_tables checks its mask
    except config.ConfigError as exc:
        fail(str(exc))
    if not 0 < truth_rate_hz < float("inf"):  # refuses NaN too
        fail(f"--truth-rate-hz: must be a finite number > 0, got {truth_rate_hz}")
    if run_index < 0:
        fail(f"--run-index: must be >= 0, got {run_index}")
    try:
        tables = simulation.recording_tables(
            exp, truth_rate_hz, run_index=run_index, source=str(cfg), motion=tracks.motion(exp, source=str(cfg))
        )
    except config.ConfigError as exc:
        fail(str(exc))
    out.mkdir(parents=True, exist_ok=True)
    store.atomic_write_bytes(out / "config.yaml", config.dump(exp).encode())
    about = " ".join(["navbench simulate", str(cfg), *(f"--set {s}" for s in set_ or []), f"--run-index {run_index}"])
    for path in recording.write(
        out,
        exp,
        tables,
        f"{about} (navbench {__version__}, seed {exp.seed})",
        "navbench's own simulation: no third-party data",
    ):
        rows = len(tables[path.stem].data) if path.stem in tables else None
        typer.echo(f"wrote {path}" + (f" ({rows} rows)" if rows is not None else ""))
    truth = tables["truth"]
    fig = figures.track_figure(truth.data[:, 1], truth.data[:, 2])
    for path in figures.save_figure(fig, out / "track"):
        typer.echo(f"wrote {path}")


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000


def _experiments(runs_dir: Path) -> list[Path]:
    """The experiment folders under RUNS, or a one-line error (exit 2) when there are none."""
    from navbench.report import results

    if not runs_dir.is_dir():
        fail(f"{runs_dir}: no such folder")
    found = results.find_experiments(runs_dir)
    if not found:
        fail(f"{runs_dir}: no experiments (no */experiment.json; navbench run CONFIG --out {runs_dir})")
    return found


def ls(runs_dir: Annotated[Path, typer.Argument(metavar="RUNS", help="A runs folder.")] = Path("runs")):
    """List the experiments under RUNS: rows, sweep points, runs done / failed / missing of the
    latest batch, stale runs (of no current config: navbench prune), --set overrides and disk use."""
    from navbench.pipeline import runs
    from navbench.report import results

    found = _experiments(runs_dir)
    typer.echo("| Experiment | Rows | Points | Runs | Done | Failed | Missing | Stale | Disk | Overrides |")
    typer.echo("|---|---|---|---|---|---|---|---|---|---|")
    stale = 0
    for folder in found:
        st, n_stale = results.experiment_status(folder), len(runs.stale_runs(folder))
        stale += n_stale
        typer.echo(
            f"| {folder.relative_to(runs_dir) if folder != runs_dir else folder} | "
            f"{', '.join(st.rows) or '-'} | {st.points} | {st.runs} | {st.done} | {st.failed} | "
            f"{st.missing} | {n_stale} | {_size(st.disk_bytes)} | {' '.join(st.overrides) or '-'} |"
        )
    typer.echo(
        f"\n{len(found)} experiment(s), {_size(results.folder_bytes(runs_dir))} in {runs_dir}"
        + (
            f"; {stale} stale run(s) of configs no longer current (navbench prune {runs_dir} lists them)"
            if stale
            else ""
        )
    )


def prune(
    runs_dir: Annotated[Path, typer.Argument(metavar="RUNS", help="A runs folder.")] = Path("runs"),
    dry_run: Annotated[
        bool, typer.Option("--dry-run/--yes", help="List the stale runs (default), or remove them (--yes).")
    ] = True,
):
    """The stale runs under RUNS: complete runs whose config is no longer their line's in the
    latest batch of their experiment (an edited config's earlier runs, <run-id>@<config key>, and
    runs of rows or sweep points no longer in the file). Lists them; --yes removes them."""
    from navbench import store
    from navbench.pipeline import runs
    from navbench.report import results

    stale = [f for folder in _experiments(runs_dir) for f in runs.stale_runs(folder)]
    size = sum(map(results.folder_bytes, stale))
    for folder in stale:
        if not dry_run:
            try:
                store.remove_folder(folder)
            except OSError as exc:
                fail(f"cannot remove {folder}: {exc.strerror or exc}", 3)
        typer.echo(f"{'stale' if dry_run else 'removed'}: {folder}")
    if dry_run:
        typer.echo(
            f"{len(stale)} stale run(s), {_size(size)}"
            + (f": navbench prune {runs_dir} --yes removes them" if stale else "")
        )
    else:
        typer.echo(f"removed {len(stale)} stale run(s), {_size(size)}")


def compare(
    a: Annotated[
        str, typer.Argument(metavar="RUNDIR_A", help="An experiment folder, or DIR::ROW for one row (or line).")
    ],
    b: Annotated[str, typer.Argument(metavar="RUNDIR_B", help="The same for the other side.")],
    fmt: Annotated[str, typer.Option("--format", metavar="md|csv", help="md or csv (full precision).")] = "md",
    strata: Annotated[
        Optional[str],
        typer.Option(
            metavar="KEY=E1,E2",
            help="Split each line by |KEY| of each run's drawn config at these edges, "
            "e.g. initial_errors.phi_z_deg=10,30.",
        ),
    ] = None,
):
    """Metric differences B - A per table line (rows and sweep points both sides have, or the
    one line of each side): each side's Monte Carlo mean and spread, and over the runs paired by
    run index the mean difference with its 95 % interval, B's win rate, the paired t-test's and
    Wilcoxon's p-values and a verdict (or that N is too small to tell); --strata: per stratum."""
    from navbench.report import compare as cmp

    if fmt not in ("md", "csv"):
        fail(f"--format: must be md or csv, got {fmt!r}")
    try:
        split = cmp.parse_strata(strata) if strata else None
        lines = [cmp.select(a), cmp.select(b)]
        rows = cmp.differences(*(cmp.stratify(side, *split) for side in lines) if split else lines)
    except (FileNotFoundError, ValueError) as exc:  # config.ConfigError is a ValueError
        fail(str(exc))
    typer.echo(cmp.format_differences(rows, a, b, fmt), nl=False)


def _scored_runs(rundirs: list[Path]) -> dict:
    """The scored metrics (navbench.scoring.golden.scored) of the complete runs of the folders, by
    golden run key; a one-line error (exit 2) for a folder that is not one or has no complete run."""
    from navbench.report import results
    from navbench.scoring import golden as gold

    current = {}
    for rundir in rundirs:
        if not rundir.is_dir():
            fail(f"{rundir}: not a folder")
        try:
            found = results.load_results(rundir)
        except ValueError as exc:  # a damaged run (store.DamagedRun) or a damaged experiment.json
            fail(f"{rundir}: {exc}")
        if not found:
            fail(f"{rundir}: no complete runs (no */metrics.json)")
        current.update({gold.run_key(m): gold.scored(m["metrics"]) for m in found})
    return current


def golden(
    rundirs: Annotated[
        list[Path], typer.Argument(metavar="RUNDIR", help="Experiment runs folders, e.g. runs/paper/table2.")
    ],
    against: Annotated[Path, typer.Option("--against", metavar="FILE", help="The golden file (JSON).")],
    write: Annotated[
        bool, typer.Option("--write", help="Write the runs' scored metrics to FILE instead of comparing.")
    ] = False,
    tolerance_m: Annotated[
        float,
        typer.Option(
            metavar="M",
            help="Largest difference of a length (m) and relative "
            "difference of a NEES/NIS still within (docs/performance.md).",
        ),
    ] = 1e-6,
):
    """How far the complete runs of RUNDIRs are from their golden numbers (the numbers policy):
    the largest difference of a scored length and of a mean NEES/NIS, and the runs missing. Exit
    status 1 when outside the tolerance or a golden run is missing, 2 for bad input."""
    from navbench import store
    from navbench.scoring import golden as gold

    if not tolerance_m >= 0:
        fail(f"--tolerance-m: must be a number >= 0, got {tolerance_m}")
    if against.is_dir():
        fail(f"--against {against}: is a folder, not a golden file")
    current = _scored_runs(rundirs)
    if write:
        about = f"navbench golden --write of {', '.join(map(str, rundirs))}"
        try:
            store.atomic_write_bytes(against, gold.dumps(current, about).encode())
        except store.StoreError as exc:
            fail(str(exc))
        typer.echo(f"wrote {against} ({len(current)} runs)")
        return
    try:
        want = gold.loads(against.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        fail(f"--against {against}: {exc}")
    d = gold.distance(current, want)
    typer.echo(d.summary(tolerance_m))
    if not d.within(tolerance_m):
        raise typer.Exit(1)
