"""The layout of the paper's Tables 2 and 3 as markdown, CSV or LaTeX (booktabs).

One line per row (and sweep point): the maximal north, east and position errors over the
Monte Carlo runs, with the paper's printed values beside where the manifest carries them.
"""

from __future__ import annotations

import csv
import io
import math

from navbench.config.experiment import DRAWS
from navbench.pipeline import sweep_points
from navbench.report import results
from navbench.report.table_lines import incomplete_note, line_label, runs_cell, with_missing

SIGNED = (("north", "max_north_error_m"), ("east", "max_east_error_m"))
LARGE, LARGE_TEXT = 1e6, "1e6"  # a figure beyond +-LARGE is printed '> 1e6' / '< -1e6' in tables and notes (fixed)


def consistency_columns(groups: list[dict]) -> list[str]:
    """The NEES / NIS keys of the groups (results.consistency_keys): the --consistency columns."""
    return list(dict.fromkeys(k for g in groups for k in g.get("consistency") or {}))


def _consistency_label(key: str) -> str:
    """mean_nees_17 -> 'NEES 17', mean_nis_bd -> 'NIS bd'."""
    return key.removeprefix("mean_").replace("_", " ", 1).replace("nees", "NEES").replace("nis", "NIS", 1)


def table_columns(groups: list[dict], consistency: bool = False) -> list[tuple[str, str]]:
    """(csv name, label) of every numeric column of the table, in order; consistency: per NEES /
    NIS key its mean over the runs, the mean band and the runs outside their band."""
    cols = [("runs", "Runs")]
    with_paper = any(g["paper"] for g in groups)
    for name, _ in SIGNED:
        cols += [
            (f"{name}_mean_m", f"{name.title()} mean"),
            (f"{name}_std_m", f"{name.title()} std"),
            (f"{name}_mean_abs_m", f"{name.title()} mean |.|"),
            (f"{name}_worst_m", f"{name.title()} worst"),
        ]
        if with_paper:
            cols.append((f"paper_{name}_m", f"{name.title()} paper"))
    cols += [
        ("position_mean_m", "Position mean"),
        ("position_std_m", "Position std"),
        ("position_worst_m", "Position worst"),
    ]
    if with_paper:
        cols.append(("paper_position_m", "Position paper"))
    cols += [("rmse_mean_m", "RMSE mean")]
    for key in consistency_columns(groups) if consistency else ():
        label = _consistency_label(key)
        cols += [
            (key, f"{label} mean"),
            (f"{key}_band_lo", f"{label} band lo"),
            (f"{key}_band_hi", f"{label} band hi"),
            (f"{key}_outside_band_runs", f"{label} runs outside band"),
        ]
    for key in extra_keys(groups):
        cols += [(f"{key}_mean", f"{key} mean"), (f"{key}_std", f"{key} std")]
    return cols


def extra_keys(groups: list[dict]) -> list[str]:
    """The metrics asked for by `navbench table --columns KEY,...` (results.aggregate's "extra")."""
    return list(dict.fromkeys(k for g in groups for k in g.get("extra") or {}))


def metric_columns(columns: str) -> tuple[str, list[str]]:
    """--columns as (LaTeX layout, metric keys): 'short' or 'all', or a comma-separated list of
    metrics.json keys, each added as its mean and std over the runs (the short layout)."""
    if columns in ("short", "all"):
        return columns, []
    keys = [k.strip() for k in columns.split(",")]
    if not all(keys):
        raise ValueError(f"--columns: must be short, all or metric keys separated by commas, got {columns!r}")
    return "short", keys


def table_values(g: dict) -> dict:
    """The numbers of one table line by csv column name (None where there is none)."""
    paper = g["paper"] or {}
    v = {"runs": g["runs"]}
    for name, key in SIGNED:
        st = g[key]
        v.update(
            {
                f"{name}_mean_m": st["mean"],
                f"{name}_std_m": st["std"],
                f"{name}_mean_abs_m": st["mean_abs"],
                f"{name}_worst_m": st["worst"],
                f"paper_{name}_m": paper.get(name),
            }
        )
    st = g["max_position_error_m"]
    v.update(
        {
            "position_mean_m": st["mean"],
            "position_std_m": st["std"],
            "position_worst_m": st["worst"],
            "paper_position_m": paper.get("position"),
            "rmse_mean_m": g["rmse_position_m"]["mean"],
        }
    )
    for key, c in (g.get("consistency") or {}).items():
        v.update(
            {
                key: c["mean"],
                f"{key}_band_lo": c["band"][0],
                f"{key}_band_hi": c["band"][1],
                f"{key}_outside_band_runs": c["outside"],
            }
        )
    for key, st in (g.get("extra") or {}).items():
        v.update({f"{key}_mean": st["mean"], f"{key}_std": st["std"]})
    return v


def _window(groups: list[dict]) -> str:
    eval_start = {g["config"].get("metrics", {}).get("eval_start_s") for g in groups} - {None}
    return f"t >= {min(eval_start):g} s" if eval_start else "the evaluation window"


def _definitions(groups: list[dict]) -> str:
    runs, start = sorted({g["runs"] for g in groups}), _window(groups)
    return (
        f"Maximal errors (m) over {start}, {'/'.join(map(str, runs))} Monte Carlo run(s) per line. North and east: "
        "each run's signed maximum (the value of largest magnitude); 'mean' and 'std' are the mean and sample "
        "standard deviation of these signed values, 'mean abs' the mean of their magnitudes, 'worst' the run of "
        "largest magnitude with its sign. Position: each run's maximum of sqrt(north^2 + east^2)."
    )


def _position_fix_note(groups: list[dict]) -> list[str]:
    for g in groups:
        cfg = g["config"]
        ie = cfg.get("initial_errors", {})
        if cfg.get("sensors") == ["dvl"] and ie.get("lat_deg") == 0 and ie.get("lon_deg") == 0:
            aligned = (cfg.get("alignment") or {}).get("kind") == "coarse"
            return [
                f"{g['row']} starts from a position fix (initial lat/lon errors 0, docs/model.md): the DVL cannot "
                "observe position, so from the paper's 0.5 deg (about 55 km) initial error it could never "
                "come down to the paper's 202 m."
                + (
                    " It is aligned on the mooring first (alignment.kind coarse; "
                    "its attitude and zero velocity instead of the initial errors)."
                    if aligned
                    else ""
                )
            ]
    return []


def _consistency_note(groups: list[dict]) -> list[str]:
    shown = {g["row"]: g["paper"] for g in groups if g["paper"]}
    bad = [f"{row} ({p['position']} < |{p['north']}|)" for row, p in shown.items() if p["position"] < abs(p["north"])]
    if not bad:
        return []
    return [
        "The paper's tables are not self-consistent: position = sqrt(north^2 + east^2) >= |north|, yet its "
        "position error is below its north error in "
        + ", ".join(bad)
        + ". Its figures are shown for comparison, not as targets."
    ]


def _sig(x: float, digits: int = 3) -> str:
    """x to `digits` significant digits without an exponent: 361.09 -> '361', 1.00107 -> '1.00';
    beyond +-LARGE as fixed() prints it."""
    if x is None or not math.isfinite(x) or x == 0 or abs(x) > LARGE:
        return fixed(x, 0)
    return f"{x:.{max(0, digits - 1 - math.floor(math.log10(abs(x))))}f}"


def _nees_flags(groups: list[dict]) -> list[str]:
    """The lines whose runs' mean NEES (7 or 17 states) lies outside its 95 % band: 'k of n runs'."""
    flags = []
    for g in groups:
        for key in results.NEES_KEYS:
            c = (g.get("consistency") or {}).get(key)
            if c and c["outside"]:
                flags.append(
                    f"{line_label(g)}: {c['outside']} of {c['runs']} runs: {key} outside its 95 % band "
                    f"[{_sig(c['band'][0])}, {_sig(c['band'][1])}] (mean {_sig(c['mean'])})"
                )
    if not flags:
        return []
    return [
        f"NEES outside its chi-square band after the transient (each run's mean over {_window(groups)} against "
        "the 95 % band for its length; the band shown is the mean of the line's bands): " + "; ".join(flags) + "."
    ]


def _consistency_definition(groups: list[dict]) -> list[str]:
    labels = " / ".join(_consistency_label(k) for k in consistency_columns(groups))
    return (
        [
            f"{labels}: the mean over the line's runs of each run's mean NEES of the 7 navigation states and of all 17 "
            f"states over {_window(groups)}, and of the NIS of each sensor's updates; [lo, hi]: the mean of the runs' "
            "95 % chi-square bands for their lengths (docs/series.md). A consistent filter gives 7, 17 and each "
            "sensor's measurement dimension."
        ]
        if labels
        else []
    )


def table_notes(groups: list[dict], paper: dict | None = None, consistency: bool = False, incomplete=()) -> list[str]:
    """What a reader of the table needs to know (docs/model.md, section Metrics); the lines of
    the batch with runs not done (incomplete: results.incomplete_lines), those without any
    named; the paper block's note where paper values are shown; the lines whose runs' NEES
    leaves its band (always); consistency: what the NEES / NIS columns hold."""
    if not groups:
        return []
    notes = [
        _definitions(groups),
        *incomplete_note(incomplete),
        *_position_fix_note(groups),
        *_consistency_note(groups),
    ]
    notes += _consistency_definition(groups) if consistency else []
    if (paper or {}).get("note") and any(g["paper"] for g in groups):
        notes.append(paper["note"])
    left_out = dict.fromkeys(g["paper_left_out"] for g in groups if g.get("paper_left_out"))
    if left_out:
        notes.append(
            "The paper's figures are left out: its runs last 10800 s and are scored from t = 900 s; "
            "these have " + "; ".join(left_out) + "."
        )
    overrides = dict.fromkeys(o for g in groups for o in g.get("overrides") or ())
    if overrides:
        notes.append("Overrides of every line (--set): " + ", ".join(overrides) + ".")
    div = [f"{line_label(g)}: {g['diverged']} of {g['runs']}" for g in groups if g["diverged"]]
    if div:
        notes.append(
            "Diverged runs (a filter's covariance lost positive definiteness, or the error or NEES passed "
            "the metrics.divergence_* bounds; metrics.json says why and when), included in the statistics: "
            + "; ".join(div)
            + "."
        )
    notes += _nees_flags(groups)
    drawn = dict.fromkeys(d for g in groups for d in g["config"].get("monte_carlo_draws") or ())
    if drawn:
        fixed = [d for d in DRAWS if d not in drawn and d != "outage_start"]  # no outage start without a drawn outage
        normal = [d for d in drawn if d != "outage_start"]
        notes.append(
            "Drawn per Monte Carlo run from N(0, configured value^2) (monte_carlo_draws, docs/sensors.md): "
            + ", ".join(normal or ["none"])
            + (
                "; uniform in [start_from_s, start_to_s]: the start of each drawn_outage"
                if "outage_start" in drawn
                else ""
            )
            + (f"; at their configured value in every run: {', '.join(fixed)}" if fixed else "")
            + "; the filters' initial sigma is the configured value."
        )
    return notes


def table_title(groups: list[dict], paper: dict | None = None) -> str:
    """'<experiment>: maximal errors (m)', with ', the layout of the paper's Table N' from the paper block."""
    if not groups:
        return ""
    table = (paper or {}).get("table")
    return f"{groups[0]['experiment']}: maximal errors (m)" + (f", the layout of the paper's {table}" if table else "")


def fixed(x, digits: int = 1, none: str = "") -> str:
    """A figure of a table or note with `digits` decimals: `none` for None, an int as is, and
    beyond +-LARGE (a diverged run's, up to 300 digits, or an infinity) '> 1e6' or '< -1e6'."""
    if x is None:
        return none
    if isinstance(x, int):
        return str(x)
    if abs(x) > LARGE:
        return f"> {LARGE_TEXT}" if x > 0 else f"< -{LARGE_TEXT}"
    return f"{x:.{digits}f}"


def _pm(mean, std, pm: str) -> str:
    """'mean ± std'; a single run has no spread: 'mean ± -'."""
    return f"{fixed(mean)} {pm} {fixed(std, none='-')}"


def _heads(groups: list[dict], consistency: bool = False) -> list[str]:
    paper = any(g["paper"] for g in groups)
    heads = [
        "Row",
        *sweep_points.keys(g["point"] for g in groups),
        "Runs",
    ]  # full key paths: beidou.interval_s, dvl.interval_s
    for name, _ in SIGNED:
        heads += [f"{name.title()} mean ± std", f"{name.title()} mean abs", f"{name.title()} worst"]
        heads += [f"{name.title()} paper"] if paper else []
    heads += ["Position mean ± std", "Position worst"] + (["Position paper"] if paper else []) + ["RMSE mean"]
    heads += [f"{_consistency_label(k)} [95 % band]" for k in (consistency_columns(groups) if consistency else ())]
    return heads + [f"{k} mean ± std" for k in extra_keys(groups)]


def _cells(groups: list[dict], pm: str, dagger: bool, consistency: bool = False) -> list[list[str]]:
    """The text cells of every line, one decimal; pm joins mean and std; consistency: each NEES /
    NIS mean with its band to 3 significant digits, 'mean [lo, hi]'."""
    paper, keys, lines = any(g["paper"] for g in groups), sweep_points.keys(g["point"] for g in groups), []
    width = len(_heads(groups, consistency))
    for g in groups:
        cells = [
            g["row"] + (" †" if g["diverged"] and dagger else ""),
            *(str(g["point"].get(k, "")) for k in keys),
            runs_cell(g),
        ]
        if not g["runs"]:  # a line without a done run: no figures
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
            c = (g.get("consistency") or {}).get(key)
            cells.append(f"{_sig(c['mean'])} [{_sig(c['band'][0])}, {_sig(c['band'][1])}]" if c else "")
        for key in extra_keys(groups):
            st = (g.get("extra") or {}).get(key)
            cells.append(f"{_sig(st['mean'])} {pm} {'-' if st['std'] is None else _sig(st['std'])}" if st else "")
        lines.append(cells)
    return lines


def to_csv(groups: list[dict], consistency: bool = False) -> str:
    """CSV: one column per number at full precision (repr; empty where there is none, e.g. the
    std of one run), the --set overrides as a last column where there are any, no notes;
    consistency: the NEES / NIS columns with the runs outside their band (table_columns)."""
    keys, cols = sweep_points.keys(g["point"] for g in groups), table_columns(groups, consistency)
    over = any(g.get("overrides") for g in groups)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["row", *keys, *(c for c, _ in cols), "diverged"] + (["overrides"] if over else []))
    for g in groups:
        v = table_values(g) if g["runs"] else {"runs": 0}
        v = {c: v.get(c) for c, _ in cols}
        w.writerow(
            [
                g["row"],
                *(g["point"].get(k, "") for k in keys),
                *("" if v[c] is None else repr(v[c]) for c, _ in cols),
                g["diverged"],
            ]
            + ([" ".join(g.get("overrides") or ())] if over else [])
        )
    return buf.getvalue()


def to_md(groups: list[dict], title: str = "", notes: list[str] = (), consistency: bool = False) -> str:
    """Markdown: a bold title, the table (diverged lines marked †), the notes as a list."""
    heads = _heads(groups, consistency)
    out = [f"**{title}**", ""] if title else []
    out += ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    out += ["| " + " | ".join(c) + " |" for c in _cells(groups, "±", dagger=True, consistency=consistency)]
    notes = list(notes) + (["† some runs diverged (see above)."] if any(g["diverged"] for g in groups) else [])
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
    groups: list[dict], title: str = "", notes: list[str] = (), columns: str = "all", consistency: bool = False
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
    groups: list[dict],
    fmt: str = "md",
    title: str = "",
    paper: dict | None = None,
    columns: str = "all",
    consistency: bool = False,
    incomplete=(),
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
