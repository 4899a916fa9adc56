"""The navbench command line: thin wrappers that parse, call the library and print."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from navbench.cli import data_commands, import_commands
from navbench.cli.args import (
    ConfigArg,
    GridOpt,
    RundirArg,
    SetOpt,
    check_out,
    checked_jobs,
    exit_now,
    fail,
    print_version,
)

app = typer.Typer(
    add_completion=True,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=print_version, is_eager=True, help="Print the version and exit.")
    ] = False,
):
    """Reproduce and extend SINS/Beidou/DVL integrated navigation experiments (Gao, Zhang and
    Wang, Sensors 2014). Runs go to runs/<experiment>/ (make paper: runs/paper/<experiment>/).

    Example: navbench run configs/paper/table2.yaml --set duration_s=1200 --set monte_carlo=2
    """


@app.command(epilog="Example: navbench validate configs/sweeps/azimuth.yaml --set monte_carlo=5")
def validate(cfg: ConfigArg, set_: SetOpt = None, grid: GridOpt = None):
    """Print the resolved run config (of the first run of a batch) and how many runs the file
    expands to, or a one-line error (exit code 2)."""
    from navbench import config
    from navbench.pipeline import batch_file, sweep_points

    [jobs] = checked_jobs([cfg], set_, grid)
    first = jobs[0]
    if len(jobs) > 1:
        where = [f"row {first.exp.row}"] if first.exp.row else []
        where += [f"sweep point {sweep_points.label(first.point)}"] if first.point else []
        typer.echo(f"# run config of {', '.join(where)} (first of {len(jobs)})")
    rows = len({job.exp.row for job in jobs})
    points = len(jobs) // rows
    seeds = sorted({job.runs for job in jobs})
    total = sum(job.runs for job in jobs)
    typer.echo(config.dump(first.exp), nl=False)
    from navbench.config import fusion_rules

    rule, _ = fusion_rules.resolve(first.exp.fusion.rule, first.exp.sensors)
    typer.echo(
        f"# resolved: fusion.rule: {first.exp.fusion.rule or 'paper_exact'}"
        + (f" (runs as one filter: {rule})" if rule == "single" else "")
        + f"; fusion.tick_s: {float(first.exp.fusion_tick()):g}"
        + (" (the GCD tick of section 3.2)" if first.exp.fusion.tick_s is None else "")
    )
    over = batch_file.overridden(config.load_raw(cfg), str(cfg), set_ or [])
    if over:
        typer.echo(f"# the command line wins (docs/pipeline.md, Precedence): {'; '.join(over)}")
    unused = batch_file.unused(jobs)
    if unused:
        typer.echo(
            f"# unused (validated, but no run uses them): {'; '.join(f'{k} ({why})' for k, why in unused.items())}"
        )
    typer.echo(
        f"# {total} runs = {rows} row(s) x {points} sweep point(s) x {'/'.join(map(str, seeds))} Monte Carlo run(s)"
    )


@app.command(
    epilog="Example: navbench run configs/paper/table2.yaml --set duration_s=1200 --set monte_carlo=2 "
    "(runs go to runs/table2+duration-s-1200-<hash>/); navbench run configs/paper/base.yaml "
    "--grid beidou.interval_s=0.5,2 --grid dvl.interval_s=0.1,1 --plan"
)
def run(
    cfgs: Annotated[
        list[Path], typer.Argument(metavar="CONFIG", help="Experiment YAML file(s); one batch runs them all.")
    ],
    set_: SetOpt = None,
    grid: GridOpt = None,
    plan: Annotated[
        bool, typer.Option("--plan", help="Print each run, its folder and whether it is done; run nothing.")
    ] = False,
    out: Annotated[
        Path,
        typer.Option("--out", metavar="DIR", help="Runs folder: runs go to OUT/<experiment>[+<overrides>]/<run-id>/."),
    ] = Path("runs"),
    executor: Annotated[
        str, typer.Option(help="local: a dask LocalCluster on 127.0.0.1; serial: in this process.")
    ] = "local",
    workers: Annotated[
        Optional[int], typer.Option(help="Worker processes of the local cluster (default: the cores).")
    ] = None,
    scheduler: Annotated[Optional[str], typer.Option(help="Use the dask cluster at tcp://HOST:PORT.")] = None,
    reuse: Annotated[bool, typer.Option(help="Copy a run done under another experiment with the same config.")] = True,
    no_worker_timeout_s: Annotated[
        float, typer.Option(help="Stop when no dask worker lives for this long (s).")
    ] = 60.0,
    batch: Annotated[
        Optional[int],
        typer.Option(
            help="Runs of one compile structure fused per vmapped call "
            "(default 1: one at a time; 4 is about a quarter faster per run for large Monte Carlo batches, to rounding, docs/performance.md)."
        ),
    ] = None,
):
    """Run every row x sweep point x Monte Carlo run not yet complete, then print the tables.
    Exit status: 0 all complete, 1 some run failed, 2 bad input (config, option, scheduler),
    3 batch stopped (scheduler lost, no workers, store not writable), 130 SIGINT, 143 SIGTERM."""
    from navbench import config
    from navbench.pipeline import runs
    from navbench.pipeline.batch_file import command_line

    _check_run_options(executor, workers, batch, no_worker_timeout_s, scheduler)
    check_out(out)
    jobs = [job for file_jobs in checked_jobs(cfgs, set_, grid) for job in file_jobs]
    overrides = command_line(set_ or [], grid or [])
    try:
        tasks = runs.plan(jobs, out, overrides)
    except config.ConfigError as exc:
        fail(str(exc))
    if plan:
        _print_plan(tasks, runs.plan_status(tasks, reuse))
        return
    result = _run_batch(
        tasks, out, "dask" if scheduler else executor, workers, scheduler, reuse, no_worker_timeout_s, batch
    )
    if result.failed:
        raise typer.Exit(1)


def _check_run_options(executor: str, workers, batch, no_worker_timeout_s: float, scheduler) -> None:
    """A one-line error (exit 2) for an option of `run` out of its range."""
    import math
    import re

    if executor not in ("local", "serial"):
        fail(f"--executor: must be local or serial, got {executor!r}")
    if workers is not None and workers < 1:
        fail(f"--workers: must be >= 1, got {workers}")
    if batch is not None and not 1 <= batch <= 100_000:
        fail(f"--batch: must be an integer from 1 to 100000, got {batch}")
    if not math.isfinite(no_worker_timeout_s) or no_worker_timeout_s <= 0:
        fail(f"--no-worker-timeout-s: must be a finite number > 0, got {no_worker_timeout_s}")
    if scheduler is not None and not re.fullmatch(
        r"(tcp|tls)://[A-Za-z0-9.\-]+:\d{1,5}|(tcp|tls)://\[[0-9a-fA-F:]+\]:\d{1,5}", scheduler
    ):
        fail(f"--scheduler: expected tcp://HOST:PORT, got {scheduler!r}")


def _run_batch(tasks, out: Path, executor: str, workers, scheduler, reuse: bool, no_worker_timeout_s: float, batch):
    """The batch run with its progress bar and the interrupt rules of pipeline.interrupts, then its
    report; the exit for a batch stopped (3) or interrupted (130, 143). Returns the BatchResult."""
    from navbench import store
    from navbench.cli.progress import RichProgress
    from navbench.pipeline import dask_batch, executors, interrupts

    with interrupts.handled():  # the first SIGINT / SIGTERM stops the batch; later ones wait for its line
        try:
            result = executors.run_batch(
                tasks,
                executor,
                workers,
                scheduler,
                RichProgress(),
                reuse,
                no_worker_timeout_s=no_worker_timeout_s,
                batch=batch,
            )
        except dask_batch.SchedulerUnreachable as exc:
            fail(str(exc))
        except store.StoreError as exc:
            fail(str(exc), 3)
        except KeyboardInterrupt:  # between batch steps: nothing is half written
            fail("interrupted before the batch started; nothing was run", interrupts.exit_code(), now=True)
        try:
            _report(result, tasks, out)
        except KeyboardInterrupt:  # while printing: every run is on disk already
            pass
        result.interrupted = result.interrupted or interrupts.received()
        if result.stopped:
            fail(f"{result.stopped}; {result.summary()}", 3)
        typer.echo(result.summary(), err=True)
        if result.interrupted:
            exit_now(interrupts.exit_code())
    return result


def _report(result, tasks, out: Path) -> None:
    """A finished batch's tables (none if it was stopped), then its damaged and failed runs."""
    from navbench.pipeline import interrupts
    from navbench.report import tables

    if not (result.interrupted or result.stopped or interrupts.received()):
        for folder in dict.fromkeys(t.folder.parent for t in tasks):
            try:
                typer.echo(tables.experiment_table(folder, "md"))
            except (FileNotFoundError, ValueError):
                pass
    for label, problem in list(result.damaged.items())[:20]:
        typer.echo(f"damaged: {label}: {problem} (redone)", err=True)
    for label, err in list(result.failed.items())[:20]:
        typer.echo(f"failed: {label}: {err} (traceback in {out / label / 'error.txt'})", err=True)
    if len(result.failed) > 20:
        typer.echo(f"... and {len(result.failed) - 20} more failed runs", err=True)


def _print_plan(tasks, status: list[str]) -> None:
    """navbench run --plan: a line per run (experiment, row, sweep point, filter, run index,
    what run would do, its folder), the overrides each experiment folder records, the counts."""
    from navbench.pipeline import sweep_points

    typer.echo("| Experiment | Row | Point | Filter | Run | Status | Folder |\n|---|---|---|---|---|---|---|")
    for t, s in zip(tasks, status):
        typer.echo(
            f"| {t.exp.name} | {t.exp.row or '-'} | {sweep_points.label(t.point) or '-'} | {t.exp.filter.kind} | "
            f"{t.run_index} | {s} | {t.folder} |"
        )
    typer.echo()
    for folder, t in {t.folder.parent: t for t in tasks}.items():
        typer.echo(f"{folder}: overrides {' '.join(t.overrides) or 'none'}")
    counts = {s: status.count(s) for s in ("done", "kept", "copy", "run")}
    typer.echo(
        f"\n{len(tasks)} runs: {counts['done']} done, {counts['kept']} kept aside (renamed back, not run), "
        f"{counts['copy']} copied from identical runs, {counts['run']} to run (nothing was run: --plan)"
    )


def _check_rundir(rundir: Path) -> None:
    """A one-line error (exit 2) for a runs folder that is missing, holds a damaged
    experiment.json or a damaged run (store.verify_run, sizes only)."""
    import json

    from navbench import store

    if not rundir.is_dir():
        fail(f"{rundir}: not a folder")
    manifest = rundir / "experiment.json"
    if manifest.exists():
        try:
            m = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            fail(f"{manifest}: empty, truncated or not JSON")
        if not (isinstance(m, dict) and isinstance(m.get("runs"), list) and all(isinstance(r, str) for r in m["runs"])):
            fail(f"{manifest}: not a navbench experiment.json (no list of runs)")
        from navbench.pipeline import results_table

        # a results.parquet consistent with the manifest has checked every run's sizes (its stamps)
        folders = [] if results_table.read_table(rundir, m) is not None else [rundir / r for r in m["runs"]]
    else:
        folders = store.run_folders(rundir)
    damaged = [p for p in (store.verify_run(f, unlisted_ok=True) for f in folders) if p]
    if damaged:
        more = f" (and {len(damaged) - 1} more damaged runs)" if len(damaged) > 1 else ""
        fail(f"{damaged[0]}{more}; `navbench run` redoes damaged runs")


@app.command(epilog="Example: navbench table runs/paper/table2 --format latex --columns all")
def table(
    rundir: RundirArg,
    fmt: Annotated[str, typer.Option("--format", metavar="md|csv|latex", help="md, csv or latex.")] = "md",
    columns: Annotated[
        str,
        typer.Option(
            metavar="short|all|KEY,...",
            help="LaTeX: 'short' (default, fits a page) "
            "leaves out mean abs and RMSE; 'all' keeps them; metrics.json keys "
            "(cep95_m,max_heading_error_deg): add each one's mean and std.",
        ),
    ] = "short",
    consistency: Annotated[
        bool,
        typer.Option(
            "--consistency",
            help="Add the mean NEES of the 7 and 17 states and "
            "the mean NIS of each sensor, with their 95 % chi-square bands; md: "
            "and the ensemble NEES / NIS and normalised errors across the runs.",
        ),
    ] = False,
):
    """The paper-layout table (maximal north/east/position errors, Monte Carlo statistics); the
    notes flag the lines whose runs' NEES leaves its 95 % band."""
    from navbench.report import tables

    if fmt not in ("md", "csv", "latex"):
        fail(f"--format: must be md, csv or latex, got {fmt!r}")
    _check_rundir(rundir)
    try:
        typer.echo(tables.experiment_table(rundir, fmt, columns, consistency), nl=False)
        if consistency and fmt == "md":
            from navbench.report import ensemble_tables, results

            typer.echo("\n" + ensemble_tables.ensemble_md(results.load_experiment(rundir)), nl=False)
    except (FileNotFoundError, ValueError) as exc:
        fail(str(exc))


@app.command(epilog="Example: navbench plot runs/paper/table3; navbench plot runs/a --compare runs/b --out cmp")
def plot(
    rundir: RundirArg,
    out: Annotated[
        Optional[Path], typer.Option("--out", metavar="DIR", help="Figures folder (default RUNDIR/figures).")
    ] = None,
    compare_with: Annotated[
        Optional[Path],
        typer.Option(
            "--compare", metavar="RUNDIR_B", help="Overlay the errors of RUNDIR_B on RUNDIR's (compare.png/svg)."
        ),
    ] = None,
    consistency: Annotated[
        bool,
        typer.Option(
            "--consistency",
            help="Also consistency.png/svg: the ensemble NEES and NIS of each line against time with their 95 % bands.",
        ),
    ] = False,
):
    """Track (Figure 4), errors over time with Monte Carlo bands (Figures 5, 6), sweep figure; PNG and SVG."""
    from navbench.report import figures

    _check_rundir(rundir)
    check_out(out if out is not None else rundir / "figures")
    if compare_with is not None:
        _check_rundir(compare_with)
    try:  # every series is read before the figures' folder is made
        paths = (
            figures.plot_experiment(rundir, out, consistency=consistency)
            if compare_with is None
            else figures.plot_compare(rundir, compare_with, out)
        )
    except (FileNotFoundError, ValueError) as exc:
        fail(str(exc))
    for path in paths:
        typer.echo(f"wrote {path}")


app.command(epilog="Example: navbench simulate configs/paper/base.yaml --out sim --set duration_s=1200 --run-index 3")(
    data_commands.simulate
)
app.command("ls", epilog="Example: navbench ls runs/paper")(data_commands.ls)
app.command(epilog="Example: navbench prune runs (then navbench prune runs --yes)")(data_commands.prune)
app.command(epilog="Example: navbench compare runs/paper/table3::EKF runs/paper/table3::CKF")(data_commands.compare)
app.add_typer(import_commands.import_app, name="import")
app.add_typer(import_commands.export_app, name="export")
app.command(epilog="Example: navbench golden runs/paper/table2 runs/paper/table3 --against tests/golden/paper.json")(
    data_commands.golden
)


@app.command(epilog="Example: navbench view runs/paper/table3/ekf_r000 --web")
def view(
    run_dir: Annotated[Path, typer.Argument(metavar="RUN", help="Run folder (holding log.rrd) or an .rrd file.")],
    web: Annotated[
        bool, typer.Option("--web", help="Serve the web viewer on 127.0.0.1 instead of opening a window.")
    ] = False,
    port: Annotated[
        Optional[int], typer.Option(help="HTTP port of the web viewer (with --web; default: a free port).")
    ] = None,
    grpc_port: Annotated[
        Optional[int],
        typer.Option(
            help="Port of the viewer's gRPC server, which serves --web's page the recording (default: a free port)."
        ),
    ] = None,
):
    """Open a run's Rerun recording (RUN/log.rrd) in the Rerun viewer, its servers on 127.0.0.1
    and Rerun's analytics off; --web prints its address once it is up. SIGTERM and Ctrl-C stop it."""
    from navbench.cli import viewer
    from navbench.pipeline import interrupts

    rrd = run_dir / "log.rrd" if run_dir.is_dir() else run_dir
    if not rrd.is_file():
        fail(
            f"{rrd}: no Rerun recording (only run 0 of each row and point is logged unless log.runs: all; or the run had log.rerun: false)"
        )
    try:
        port, grpc_port = viewer.ports(web, port, grpc_port)
    except ValueError as exc:
        fail(str(exc))
    with interrupts.handled():
        try:
            with viewer.running(rrd, web, port, grpc_port) as proc:
                if web:
                    typer.echo(f"serving {rrd} at {viewer.url(port, grpc_port)} (Ctrl-C to stop)", err=True)
                    typer.echo(
                        f"ports: web viewer {port}, gRPC {grpc_port}; from another machine forward both "
                        f"(ssh -L {port}:127.0.0.1:{port} -L {grpc_port}:127.0.0.1:{grpc_port} HOST) "
                        "and open the same address",
                        err=True,
                    )
                code = proc.wait()
        except viewer.ViewerError as exc:
            fail(str(exc), 1)
        except KeyboardInterrupt:
            code = interrupts.exit_code()
    raise typer.Exit(code)


@app.command(epilog="Example: navbench verify runs (every run below runs/)")
def verify(
    rundirs: Annotated[list[Path], typer.Argument(help="Runs folders, experiment folders or run folders to check.")],
):
    """Check every run's files (the runs at any depth below each folder) against the sizes and
    BLAKE2b checksums in its metrics.json. Prints one line per damaged run; exit status 1 if any
    is damaged, 2 for a bad argument or a folder without any run."""
    from navbench import store

    folders = []
    for d in rundirs:
        if not d.is_dir():
            fail(f"{d}: not a folder")
        found = store.find_runs(d)
        if not found:
            fail(f"{d}: no runs to verify (no {store.MARKER} in it or in any folder below it)")
        folders += found
    damaged = [p for p in (store.verify_run(f, checksums=True) for f in folders) if p]
    for problem in damaged:
        typer.echo(f"damaged: {problem}", err=True)
    typer.echo(f"{len(folders)} run(s) checked, {len(damaged)} damaged", err=True)
    if damaged:
        raise typer.Exit(1)
