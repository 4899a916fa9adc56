"""The layout of the paper's Tables 2 and 3 as markdown, CSV or LaTeX (booktabs).

One line per row (and sweep point): the maximal north, east and position errors over the
Monte Carlo runs, with the paper's printed values beside where the manifest carries them.
"""

from __future__ import annotations

import csv
import io

from navbench.pipeline import sweep_points
from navbench.report import results
from navbench.report.numbers import fixed, significant
from navbench.report.records import AggregatedLine, IncompleteLine
from navbench.report.table_columns import (
    SIGNED,
    consistency_columns,
    consistency_label,
    extra_keys,
    metric_columns,
    table_columns,
    table_values,
)
from navbench.report.table_lines import runs_cell, with_missing
from navbench.report.table_notes import table_notes


def table_title(groups: list[AggregatedLine], paper: dict | None = None) -> str:
    """'<experiment>: maximal errors (m)', with ', the layout of the paper's Table N' from the paper block."""
    if not groups:
        return ""
    table = (paper or {}).get("table")
    return f"{groups[0].experiment}: maximal errors (m)" + (f", the layout of the paper's {table}" if table else "")


def _pm(mean, std, pm: str) -> str:
    """'mean ± std'; a single run has no spread: 'mean ± -'."""
    return f"{fixed(mean)} {pm} {fixed(std, none='-')}"


def _heads(groups: list[AggregatedLine], consistency: bool = False) -> list[str]:
    paper = any(g.paper for g in groups)
    heads = ["Row", *sweep_points.keys(g.point for g in groups), "Runs"]  # full key paths: beidou.interval_s
    for name, _ in SIGNED:
        heads += [f"{name.title()} mean ± std", f"{name.title()} mean abs", f"{name.title()} worst"]
        heads += [f"{name.title()} paper"] if paper else []
    heads += ["Position mean ± std", "Position worst"] + (["Position paper"] if paper else []) + ["RMSE mean"]
    heads += [f"{consistency_label(k)} [95 % band]" for k in (consistency_columns(groups) if consistency else ())]
    return heads + [f"{k} mean ± std" for k in extra_keys(groups)]


def _cells(groups: list[AggregatedLine], pm: str, dagger: bool, consistency: bool = False) -> list[list[str]]:
    """The text cells of every line, one decimal; pm joins mean and std; consistency: each NEES /
    NIS mean with its band to 3 significant digits, 'mean [lo, hi]'."""
    paper, keys, lines = any(g.paper for g in groups), sweep_points.keys(g.point for g in groups), []
    width = len(_heads(groups, consistency))
    for g in groups:
        cells = [
            g.row + (" †" if g.diverged and dagger else ""),
            *(str(g.point.get(k, "")) for k in keys),
            runs_cell(g),
        ]
        if not g.runs:  # a line without a done run: no figures
            lines.append(cells + [""] * (width - len(cells)))
            continue
        v = table_values(g)
        for name, _ in SIGNED:
            cells += [
                _pm(v[f"{name}_mean_m"], v[f"{name}_std_m"], pm),
                fixed(v[f"{name}_mean_abs_m"]),
                fixed(v[f"{name}_worst_m"]),
            ]
            cells += [fixed(v[f"paper_{name}_m"])] if paper else []
        cells += [_pm(v["position_mean_m"], v["position_std_m"], pm), fixed(v["position_worst_m"])]
        cells += [fixed(v["paper_position_m"])] if paper else []
        cells.append(fixed(v["rmse_mean_m"]))
        for key in consistency_columns(groups) if consistency else ():
            c = g.consistency.get(key)
            cells.append(f"{significant(c.mean)} [{significant(c.band_lo)}, {significant(c.band_hi)}]" if c else "")
        for key in extra_keys(groups):
            st = g.extra.get(key)
            cells.append(f"{significant(st.mean)} {pm} {'-' if st.std is None else significant(st.std)}" if st else "")
        lines.append(cells)
    return lines


def to_csv(groups: list[AggregatedLine], consistency: bool = False) -> str:
    """CSV: one column per number at full precision (repr; empty where there is none, e.g. the
    std of one run), the --set overrides as a last column where there are any, no notes;
    consistency: the NEES / NIS columns with the runs outside their band (table_columns)."""
    keys, cols = sweep_points.keys(g.point for g in groups), table_columns(groups, consistency)
    over = any(g.overrides for g in groups)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["row", *keys, *(c for c, _ in cols), "diverged"] + (["overrides"] if over else []))
    for g in groups:
        v = table_values(g) if g.runs else {"runs": 0}
        v = {c: v.get(c) for c, _ in cols}
        w.writerow(
            [
                g.row,
                *(g.point.get(k, "") for k in keys),
                *("" if v[c] is None else repr(v[c]) for c, _ in cols),
                g.diverged,
            ]
            + ([" ".join(g.overrides)] if over else [])
        )
    return buf.getvalue()


def to_md(groups: list[AggregatedLine], title: str = "", notes: list[str] = (), consistency: bool = False) -> str:
    """Markdown: a bold title, the table (diverged lines marked †), the notes as a list."""
    heads = _heads(groups, consistency)
    out = [f"**{title}**", ""] if title else []
    out += ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    out += ["| " + " | ".join(c) + " |" for c in _cells(groups, "±", dagger=True, consistency=consistency)]
    notes = list(notes) + (["† some runs diverged (see above)."] if any(g.diverged for g in groups) else [])
    out += [""] + [f"- {n}" for n in notes]
    return "\n".join(out) + "\n"


def _tex(text: str) -> str:
    return (
        text.replace("_", r"\_")
        .replace("%", r"\%")
        .replace("&", r"\&")
        .replace("<", r"\textless{}")
        .replace(">", r"\textgreater{}")
    )


def _tex_cell(cell: str) -> str:
    """A number cell in math mode ('-1.5 \\pm 0.2', '> 1e6'), text ('1 of 2') escaped."""
    return f"${cell}$" if cell and cell[0] in "-0123456789<>" and " of " not in cell else _tex(cell)


LATEX_SHORT = ("mean abs", "RMSE")  # heads left out of the default (page-wide) LaTeX table


def to_latex(
    groups: list[AggregatedLine],
    title: str = "",
    notes: list[str] = (),
    columns: str = "all",
    consistency: bool = False,
) -> str:
    """LaTeX: a booktabs table in small type scaled to at most the text width, the title as
    caption, the notes in footnote size under it. columns="short" leaves out the 'mean abs'
    and 'RMSE' columns (what `navbench table --format latex` prints unless --columns all)."""
    heads, lines = _heads(groups, consistency), _cells(groups, r"\pm", dagger=False, consistency=consistency)
    keep = [i for i, h in enumerate(heads) if columns == "all" or not any(w in h for w in LATEX_SHORT)]
    heads, lines = [heads[i] for i in keep], [[c[i] for i in keep] for c in lines]
    out = [r"\begin{table}[ht]", r"\centering", r"\small"] + ([rf"\caption{{{_tex(title)}}}"] if title else [])
    out += [
        r"\setlength{\tabcolsep}{3pt}",
        r"\resizebox{\ifdim\width>\linewidth\linewidth\else\width\fi}{!}{%",
        r"\begin{tabular}{l" + "r" * (len(heads) - 1) + "}",
        r"\toprule",
        " & ".join(_tex(h.replace("±", "$\\pm$")) for h in heads) + r" \\",
        r"\midrule",
    ]
    out += [" & ".join([_tex(c[0])] + [_tex_cell(x) for x in c[1:]]) + r" \\" for c in lines]
    out += [r"\bottomrule", r"\end{tabular}}"]
    if notes:
        out += [r"\par\smallskip\footnotesize"] + [
            _tex(n).replace("^2", r"\textsuperscript{2}") + r"\par" for n in notes
        ]
    out.append(r"\end{table}")
    return "\n".join(out) + "\n"


def format_table(
    groups: list[AggregatedLine],
    fmt: str = "md",
    title: str = "",
    paper: dict | None = None,
    columns: str = "all",
    consistency: bool = False,
    incomplete: tuple[IncompleteLine, ...] = (),
) -> str:
    """The table of aggregated groups as 'md', 'csv' (no notes) or 'latex' (columns: 'all' or
    'short', to_latex); paper: the manifest's block; consistency: add the NEES / NIS columns;
    incomplete: the lines with runs not done (their done and planned counts, a line without
    figures for each without a done run: with_missing, and a note)."""
    lines = with_missing(groups, incomplete)
    if fmt == "csv":
        return to_csv(lines, consistency)
    notes = table_notes(groups, paper, consistency, incomplete)
    if fmt == "md":
        return to_md(lines, title, notes, consistency)
    if fmt == "latex":
        return to_latex(lines, title, notes, columns, consistency)
    raise ValueError(f"unknown table format {fmt!r} (md, csv or latex)")


def experiment_table(rundir, fmt: str = "md", columns: str = "all", consistency: bool = False) -> str:
    """The table of an experiment folder (runs/<experiment>), titled after the paper's table;
    columns: metric_columns. ValueError for a --columns that is none of them."""
    layout, keys = metric_columns(columns)
    exp = results.load_experiment(rundir, keys)
    return format_table(
        exp.groups, fmt, table_title(exp.groups, exp.paper), exp.paper, layout, consistency, exp.incomplete
    )
