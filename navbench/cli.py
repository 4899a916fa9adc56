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


def _load(path: Path, overrides) -> config.Experiment:
    try:
        return config.load(path, overrides or [])
    except config.ConfigError as exc:
        _fail(str(exc))


@app.command()
def validate(cfg: ConfigArg, set_: SetOpt = None):
    """Print the resolved experiment, or a one-line error (exit code 2)."""
    typer.echo(config.dump(_load(cfg, set_)), nl=False)


@app.command()
def run(
    cfg: ConfigArg,
    set_: SetOpt = None,
    out: Annotated[Path, typer.Option("--out", help="Runs folder.")] = Path("runs"),
):
    """Run every table row of an experiment and print the paper's table of maximal errors."""
    from navbench import report, runner

    try:
        rows = config.load_rows(cfg, set_ or [])
    except config.ConfigError as exc:
        _fail(str(exc))
    results = []
    for exp in rows:
        folder = out / exp.name / runner.run_id(exp, 0)
        try:
            results.append(runner.execute(exp, 0, folder))
        except config.ConfigError as exc:
            _fail(str(exc))
        typer.echo(f"{exp.row or exp.name}: done in {results[-1]['wall_s']:.1f} s -> {folder}", err=True)
    typer.echo(report.markdown_table(results))


@app.command()
def simulate(
    cfg: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Output folder.")],
    set_: SetOpt = None,
    truth_rate_hz: Annotated[float, typer.Option(help="Truth sampling rate of truth.csv.")] = 10.0,
):
    """Simulate the truth and the sensors; write one CSV per stream and the track figure."""
    from navbench import report, simulation, store

    exp = _load(cfg, set_)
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
    fig = report.track_figure(truth.data[:, 1], truth.data[:, 2])
    for path in report.save_figure(fig, out / "track"):
        typer.echo(f"wrote {path}")
