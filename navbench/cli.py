"""The navbench command line: thin wrappers that parse, call the library and print."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from navbench import config

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Reproduce and extend SINS/Beidou/DVL integrated navigation experiments.")

ConfigArg = Annotated[Path, typer.Argument(help="Experiment YAML file.")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="Override a key: a.b.c=value (repeatable).")]


def _fail(msg: str, code: int = 2):
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


def _jobs(cfgs: list[Path], overrides) -> list[list]:
    """The jobs of each file (navbench.batch.load), with the checks that need the trajectory
    (Beidou elevation mask) done once per distinct (trajectory, beidou, duration), before any
    run starts. A bad config is a one-line error naming the file, exit status 2."""
    from navbench import batch, simulation

    try:
        per_file = [batch.load(cfg, overrides or []) for cfg in cfgs]
        checked = set()
        for cfg, jobs in zip(cfgs, per_file):
            for e in [job.exp for job in jobs]:
                key = (e.trajectory.model_dump_json(), e.beidou.model_dump_json(), e.duration_s)
                if key not in checked:
                    checked.add(key)
                    simulation.check(e, source=str(cfg))
    except config.ConfigError as exc:
        _fail(str(exc))
    return per_file


@app.command()
def validate(cfg: ConfigArg, set_: SetOpt = None):
    """Print the resolved run config (of the first run of a batch) and how many runs the file
    expands to, or a one-line error (exit code 2)."""
    from navbench import batch

    [jobs] = _jobs([cfg], set_)
    first = jobs[0]
    if len(jobs) > 1:
        where = [f"row {first.exp.row}"] if first.exp.row else []
        where += [f"sweep point {batch.point_label(first.point)}"] if first.point else []
        typer.echo(f"# run config of {', '.join(where)} (first of {len(jobs)})")
    rows = len({job.exp.row for job in jobs})
    points = len(jobs) // rows
    seeds = sorted({job.runs for job in jobs})
    total = sum(job.runs for job in jobs)
    typer.echo(config.dump(first.exp), nl=False)
    typer.echo(f"# {total} runs = {rows} row(s) x {points} sweep point(s) x "
               f"{'/'.join(map(str, seeds))} Monte Carlo run(s)")


@app.command()
def run(
    cfgs: Annotated[list[Path], typer.Argument(help="Experiment YAML file(s); one batch runs them all.")],
    set_: SetOpt = None,
    out: Annotated[Path, typer.Option("--out", help="Runs folder: runs go to OUT/<experiment>/<run-id>/.")] = Path("runs"),
    executor: Annotated[str, typer.Option(help="local: a dask LocalCluster on 127.0.0.1; serial: in this process.")] = "local",
    workers: Annotated[Optional[int], typer.Option(help="Worker processes of the local cluster (default: the cores).")] = None,
    scheduler: Annotated[Optional[str], typer.Option(help="Use the dask cluster at tcp://HOST:PORT.")] = None,
    reuse: Annotated[bool, typer.Option(help="Copy a run done under another experiment with the same config.")] = True,
):
    """Run every row x sweep point x Monte Carlo run not yet complete, then print the tables.
    Exit status: 0 all complete, 1 some run failed, 2 bad config, 130 interrupted."""
    from navbench import executors, runs, tables
    from navbench.progress import RichProgress

    if executor not in ("local", "serial"):
        _fail(f"--executor: must be local or serial, got {executor!r}")
    if workers is not None and workers < 1:
        _fail(f"--workers: must be >= 1, got {workers}")
    jobs = [job for file_jobs in _jobs(cfgs, set_) for job in file_jobs]
    try:
        tasks = runs.plan(jobs, out)
    except config.ConfigError as exc:
        _fail(str(exc))
    result = executors.run_batch(tasks, "dask" if scheduler else executor, workers, scheduler, RichProgress(), reuse)
    for folder in dict.fromkeys(t.folder.parent for t in tasks):
        try:
            typer.echo(tables.experiment_table(folder, "md"))
        except FileNotFoundError:
            pass
    typer.echo(result.summary(), err=True)
    for label, err in list(result.failed.items())[:20]:
        typer.echo(f"failed: {label}: {err} (traceback in {out / label / 'error.txt'})", err=True)
    if len(result.failed) > 20:
        typer.echo(f"... and {len(result.failed) - 20} more failed runs", err=True)
    if result.interrupted:
        raise typer.Exit(130)
    if result.failed:
        raise typer.Exit(1)


@app.command()
def table(
    rundir: Annotated[Path, typer.Argument(help="An experiment's runs folder, e.g. runs/table2.")],
    fmt: Annotated[str, typer.Option("--format", help="md, csv or latex.")] = "md",
):
    """The paper-layout table (maximal north/east/position errors, Monte Carlo statistics)."""
    from navbench import tables

    if fmt not in ("md", "csv", "latex"):
        _fail(f"--format: must be md, csv or latex, got {fmt!r}")
    try:
        typer.echo(tables.experiment_table(rundir, fmt), nl=False)
    except FileNotFoundError as exc:
        _fail(str(exc))


@app.command()
def plot(
    rundir: Annotated[Path, typer.Argument(help="An experiment's runs folder, e.g. runs/table2.")],
    out: Annotated[Optional[Path], typer.Option("--out", help="Figures folder (default RUNDIR/figures).")] = None,
):
    """Track (Figure 4), errors over time with Monte Carlo bands (Figures 5, 6), sweep figure; PNG and SVG."""
    from navbench import figures

    try:
        paths = figures.plot_experiment(rundir, out)
    except FileNotFoundError as exc:
        _fail(str(exc))
    for path in paths:
        typer.echo(f"wrote {path}")


@app.command()
def simulate(
    cfg: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Output folder.")],
    set_: SetOpt = None,
    truth_rate_hz: Annotated[float, typer.Option(help="Truth sampling rate of truth.csv.")] = 10.0,
):
    """Simulate the truth and the sensors (of the first run of a batch file); write one CSV per
    stream and the track figure."""
    from navbench import batch, figures, simulation, store

    try:
        exp = batch.load(cfg, set_ or [])[0].exp  # simulation.simulate checks its mask
    except config.ConfigError as exc:
        _fail(str(exc))
    if truth_rate_hz <= 0:
        _fail(f"--truth-rate-hz: must be > 0, got {truth_rate_hz}")
    try:
        tables = simulation.simulate(exp, truth_rate_hz, source=str(cfg))
    except config.ConfigError as exc:
        _fail(str(exc))
    out.mkdir(parents=True, exist_ok=True)
    store.atomic_write_bytes(out / "config.yaml", config.dump(exp).encode())
    for name, table in tables.items():
        store.write_csv(out / f"{name}.csv", table.columns, table.data)
        typer.echo(f"wrote {out / f'{name}.csv'} ({len(table.data)} rows)")
    truth = tables["truth"]
    fig = figures.track_figure(truth.data[:, 1], truth.data[:, 2])
    for path in figures.save_figure(fig, out / "track"):
        typer.echo(f"wrote {path}")


def rerun_command(rrd: Path, web: bool = False, port: int = 9090) -> list[str]:
    """The Rerun CLI (shipped with rerun-sdk) command that views a recording; --web serves
    the web viewer (and its gRPC proxy) on 127.0.0.1 only."""
    from navbench.logs import rerun_executable

    cmd = [rerun_executable()]
    if web:
        cmd += ["--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(port)]
    return cmd + [str(rrd)]


@app.command()
def view(
    run_dir: Annotated[Path, typer.Argument(help="Run folder (holding log.rrd) or an .rrd file.")],
    web: Annotated[bool, typer.Option("--web", help="Serve the web viewer on 127.0.0.1 instead of opening a window.")] = False,
    port: Annotated[int, typer.Option(help="HTTP port of the web viewer (with --web).")] = 9090,
):
    """Open a run's Rerun recording (RUN/log.rrd) in the Rerun viewer."""
    import subprocess

    rrd = run_dir / "log.rrd" if run_dir.is_dir() else run_dir
    if not rrd.is_file():
        _fail(f"{rrd}: no Rerun recording (was the run made with log.rerun: false?)")
    if web:
        typer.echo(f"serving {rrd} at http://127.0.0.1:{port} (Ctrl-C to stop)", err=True)
    raise typer.Exit(subprocess.call(rerun_command(rrd, web, port)))
