"""The lines of an experiment's tables (navbench.report.tables, navbench.report.ensemble_tables): each line's
label, and the lines the batch planned whose runs are not all done (issue 23 item 4: nothing
silently missing): their Runs cell, their note, and a line without figures for each line
without a done run.
"""

from __future__ import annotations

from dataclasses import replace

from navbench.pipeline import sweep_points
from navbench.report.records import AggregatedLine, IncompleteLine


def line_label(line: AggregatedLine | IncompleteLine) -> str:
    """'SINS/BD', or with its sweep point 'CKF initial_errors.phi_z_deg=30.0'."""
    return line.row + (" " + sweep_points.label(line.point) if line.point else "")


def with_missing(groups: list[AggregatedLine], incomplete: tuple[IncompleteLine, ...] = ()) -> list[AggregatedLine]:
    """The table's lines: the groups, each of a line with runs not done carrying its planned
    count, then a line without figures for each line of the batch without a done run (runs 0)
    (incomplete: results.incomplete_lines)."""
    planned = {(ln.row, sweep_points.label(ln.point)): ln.planned for ln in incomplete}
    out = [replace(g, planned=planned.pop(key)) if (key := _key(g)) in planned else g for g in groups]
    experiment, overrides = (groups[0].experiment, groups[0].overrides) if groups else ("", ())
    return out + [
        AggregatedLine(experiment, ln.row, ln.point, runs=0, diverged=0, overrides=overrides, planned=ln.planned)
        for ln in incomplete
        if _key(ln) in planned
    ]


def _key(line: AggregatedLine | IncompleteLine) -> tuple[str, str]:
    return line.row, sweep_points.label(line.point)


def runs_cell(line: AggregatedLine) -> str:
    """'10', or '1 of 2' / '0 of 2' for a line with runs not done."""
    return str(line.runs) if line.planned is None else f"{line.runs} of {line.planned}"


def incomplete_note(incomplete: tuple[IncompleteLine, ...]) -> list[str]:
    """The note naming the lines with runs not done, 'SINS/BD: 1 of 2 done; SINS/DVL: 0 of 2 done'."""
    if not incomplete:
        return []
    return [
        "Lines with runs not done (navbench ls; navbench run does them): "
        + "; ".join(f"{line_label(ln)}: {ln.done} of {ln.planned} done" for ln in incomplete)
        + "."
    ]
