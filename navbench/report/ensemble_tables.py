"""The ensemble consistency of an experiment's table lines as markdown (navbench.scoring.consistency):
per line the ensemble NEES of 7 and 17 states and NIS of each sensor (ANEES / ANIS, the share of
scored records inside the 95 % band for N runs), and each state's normalised squared error.
"""

from __future__ import annotations

from navbench.pipeline import sweep_points
from navbench.report import results
from navbench.report.ensembles import ensemble_consistency
from navbench.report.numbers import fixed
from navbench.report.records import AggregatedLine, EnsembleConsistency
from navbench.report.table_lines import line_label
from navbench.scoring import consistency

Scored = tuple[AggregatedLine, EnsembleConsistency, float]  # a line, its consistency, its scoring start (s)


def _cell(e: consistency.Ensemble | None) -> str:
    if e is None:
        return ""
    lo, hi = e.average_ci
    share = f"{fixed(100 * e.inside_share, 0)} %, chance >= {fixed(100 * e.chance_share, 0)} %"
    return f"{fixed(e.average, 2)} [{fixed(lo, 2)}, {fixed(hi, 2)}] ({share}){' !' if e.flagged else ''}"


def _normalised_cell(n: consistency.Normalised | None) -> str:
    return "" if n is None else f"{fixed(n.mean, 2)} [{fixed(n.lo, 2)}, {fixed(n.hi, 2)}]"


def _ensemble_table(lines: list[Scored]) -> list[str]:
    """The ANEES / ANIS of every line, with what they are and the lines outside their band."""
    stats = list(dict.fromkeys(k for _, c, _ in lines for k in c.ensembles))
    heads = ["Line", "Runs", *(k.replace("nees_", "NEES ").replace("nis_", "NIS ") for k in stats)]
    out = [
        "**Ensemble consistency: ANEES / ANIS [95 % interval over resampled runs] "
        "(share of records inside the 95 % band)**",
        "",
        "| " + " | ".join(heads) + " |",
        "|" + "---|" * len(heads),
    ]
    for g, c, _ in lines:
        out.append("| " + " | ".join([line_label(g), str(g.runs), *(_cell(c.ensembles.get(k)) for k in stats)]) + " |")
    flagged = [
        f"{line_label(g)} {k}" for g, c, _ in lines for k in stats if k in c.ensembles and c.ensembles[k].flagged
    ]
    starts = sorted({s for _, _, s in lines})
    out += [
        "",
        f"- At every record time t >= {'/'.join(f'{s:g}' for s in starts)} s the ensemble NEES (NIS) is the mean "
        "over the line's N runs of each run's NEES (the NIS summed over all runs' updates in the record interval, "
        "divided by their number), tested against the two-sided 95 % chi-square band of N runs (of that many "
        "updates): Bar-Shalom, Li and Kirubarajan, section 5.4. ANEES / ANIS: its average over the records "
        "divided by the dimension, 1 for a consistent filter, with its 95 % interval from the runs resampled "
        "(the runs are independent, a run's records are not); in brackets the share of records inside the band, "
        "95 % on average for a consistent filter, and 'chance': the share a consistent filter whose runs drift "
        "over time as these do stays above in 95 % of its ensembles (each record scaled to the band's centre, "
        "the runs resampled). '!': the interval excludes 1 or the share is below chance.",
    ]
    return out + (["- Flagged (!): " + "; ".join(flagged) + "."] if flagged else [])


def _normalised_table(lines: list[Scored]) -> list[str]:
    """The normalised squared error of every state by line."""
    states = list(dict.fromkeys(s for _, c, _ in lines for s in c.normalised))
    out = [
        "",
        "**Normalised squared errors (e / sigma)^2, mean over runs and records [95 % interval over resampled "
        "runs] (1: the filter's variance is right; below 1: pessimistic, above: optimistic)**",
        "",
        "| State | " + " | ".join(line_label(g) for g, _, _ in lines) + " |",
        "|" + "---|" * (len(lines) + 1),
    ]
    for s in states:
        out.append(f"| {s} | " + " | ".join(_normalised_cell(c.normalised.get(s)) for _, c, _ in lines) + " |")
    return out


def ensemble_md(exp: results.ExperimentRuns) -> str:
    """Two markdown tables with their notes: the ensemble NEES / NIS of every line, and the
    normalised squared errors of every state by line."""
    lines, without = [], []
    by_line = results.group_runs(exp.results)  # keyed as the groups are: a run without a row is its experiment's line
    for g in exp.groups:
        start = float(g.config.get("metrics", {}).get("eval_start_s", 0.0))
        c = ensemble_consistency(by_line[(g.row, sweep_points.label(g.point))], start)
        if c is None:
            without.append(line_label(g))
        else:
            lines.append((g, c, start))
    gap = [f"- Left out (a run without the NEES series of series.npz): {', '.join(without)}."] if without else []
    if not lines:
        return "\n".join(["**Ensemble consistency**", "", *gap]) + "\n"
    return "\n".join(_ensemble_table(lines) + gap + _normalised_table(lines)) + "\n"
