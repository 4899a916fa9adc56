"""The navbench command line: the typer app and its commands, each registered with its example
(batch_commands: validate, run; results_commands: table, plot, view, verify; data_commands:
simulate, ls, prune, compare, golden; import_commands: import, export)."""

from __future__ import annotations

from typing import Annotated

import typer

from navbench.cli import batch_commands, data_commands, import_commands, results_commands
from navbench.cli.args import print_version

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


app.command(epilog="Example: navbench validate configs/sweeps/azimuth.yaml --set monte_carlo=5")(
    batch_commands.validate
)
app.command(
    epilog="Example: navbench run configs/paper/table2.yaml --set duration_s=1200 --set monte_carlo=2 "
    "(runs go to runs/table2+duration-s-1200-<hash>/); navbench run configs/paper/base.yaml "
    "--grid beidou.interval_s=0.5,2 --grid dvl.interval_s=0.1,1 --plan"
)(batch_commands.run)
app.command(epilog="Example: navbench table runs/paper/table2 --format latex --columns all")(results_commands.table)
app.command(epilog="Example: navbench plot runs/paper/table3; navbench plot runs/a --compare runs/b --out cmp")(
    results_commands.plot
)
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
app.command(epilog="Example: navbench view runs/paper/table3/ekf_r000 --web")(results_commands.view)
app.command(epilog="Example: navbench verify runs (every run below runs/)")(results_commands.verify)
