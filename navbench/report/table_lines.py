"""The lines of an experiment's tables (navbench.report.tables, navbench.report.ensemble_tables): each line's
label, and the lines the batch planned whose runs are not all done (issue 23 item 4: nothing
silently missing): their Runs cell, their note, and a line without figures for each line
without a done run.
"""

from __future__ import annotations

from navbench.pipeline import sweep_points


def line_label(g: dict) -> str:
    """'SINS/BD', or with its sweep point 'CKF initial_errors.phi_z_deg=30.0'."""
    return g["row"] + (" " + sweep_points.label(g["point"]) if g["point"] else "")


def with_missing(groups: list[dict], incomplete=()) -> list[dict]:
    """The table's lines: the groups, each of a line with runs not done carrying its "planned"
    count, then a line without figures for each line of the batch without a done run (runs 0)
    (incomplete: results.incomplete_lines)."""
    planned = {(ln["row"], sweep_points.label(ln["point"])): ln["planned"] for ln in incomplete}
    out = [{**g, "planned": planned.pop((g["row"], sweep_points.label(g["point"])), g["runs"])} for g in groups]
    overrides = groups[0].get("overrides", ()) if groups else ()
    return out + [
        {
            "row": ln["row"],
            "point": ln["point"],
            "runs": 0,
            "planned": ln["planned"],
            "diverged": 0,
            "paper": None,
            "overrides": overrides,
        }
        for ln in incomplete
        if (ln["row"], sweep_points.label(ln["point"])) in planned
    ]


def runs_cell(g: dict) -> str:
    """'10', or '1 of 2' / '0 of 2' for a line with runs not done."""
    return str(g["runs"]) if g.get("planned", g["runs"]) == g["runs"] else f"{g['runs']} of {g['planned']}"


def incomplete_note(incomplete) -> list[str]:
    """The note naming the lines with runs not done, 'SINS/BD: 1 of 2 done; SINS/DVL: 0 of 2 done'."""
    if not incomplete:
        return []
    return [
        "Lines with runs not done (navbench ls; navbench run does them): "
        + "; ".join(f"{line_label(ln)}: {ln['done']} of {ln['planned']} done" for ln in incomplete)
        + "."
    ]
