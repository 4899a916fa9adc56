"""The commands of a batch file, registered by navbench.cli.main: `validate` (the resolved run
config and the number of runs it expands to) and `run` (the batch planned, `--plan`, or run on
an executor with its progress bar, then its tables)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from navbench.cli.args import ConfigArg, GridOpt, SetOpt, check_out, checked_jobs, exit_now, fail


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
            "(default 1: one at a time; 4 is about a quarter faster per run for large Monte Carlo batches, "
            "to rounding, docs/performance.md)."
        ),
    ] = None,
):
    """Run every row x sweep point x Monte Carlo run not yet complete, then print the tables.
    Exit status: 0 all complete, 1 some run failed, 2 bad input (config, option, scheduler),
    3 batch stopped (scheduler lost, no workers, store not writable), 130 SIGINT, 143 SIGTERM."""
    from navbench import config
    from navbench.pipeline import runs
    from navbench.pipeline.batch_file import command_line
    from navbench.pipeline.reuse import plan_status

    _check_run_options(executor, workers, batch, no_worker_timeout_s, scheduler)
    check_out(out)
    jobs = [job for file_jobs in checked_jobs(cfgs, set_, grid) for job in file_jobs]
    overrides = command_line(set_ or [], grid or [])
    try:
        tasks = runs.plan(jobs, out, overrides)
    except config.ConfigError as exc:
        fail(str(exc))
    if plan:
        _print_plan(tasks, plan_status(tasks, reuse))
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
