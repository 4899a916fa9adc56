"""The commands that read what runs wrote, registered by navbench.cli.main: `table` and `plot`
(an experiment's tables and figures), `view` (a run's Rerun recording) and `verify` (the runs'
files against their checksums)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from navbench.cli.args import RundirArg, check_out, fail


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
            f"{rrd}: no Rerun recording (only run 0 of each row and point is logged unless log.runs: all; "
            "or the run had log.rerun: false)"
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
