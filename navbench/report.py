"""Tables (markdown, CSV, LaTeX) and figures (matplotlib, no display needed) of run folders.

Tables follow the paper's Tables 2 and 3: one line per row (and sweep point), the maximal
north, east and position errors over the Monte Carlo runs, with the paper's figures beside.
Figures: the track (paper Figure 4), the errors over time per row with Monte Carlo bands
(Figures 5 and 6), and for a sweep the maximal position error against the swept value.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import csv  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import yaml  # noqa: E402

from navbench import earth  # noqa: E402


def track_figure(lat_deg, lon_deg):
    """The sailing track (the paper's Figure 4): East and North displacement from the start, km."""
    lat0 = np.deg2rad(lat_deg[0])
    r_m, r_n = (float(r) for r in earth.radii(lat0))
    north = np.deg2rad(lat_deg - lat_deg[0]) * r_m / 1e3
    east = np.deg2rad(lon_deg - lon_deg[0]) * r_n * np.cos(lat0) / 1e3
    fig, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
    ax.plot(east, north, lw=1.5)
    ax.plot(east[0], north[0], "go", label="start")
    ax.plot(east[-1], north[-1], "rs", label="end")
    ax.set_xlabel("East (km)")
    ax.set_ylabel("North (km)")
    ax.set_title("Sailing track of the vehicle (paper Figure 4)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right")
    return fig


def save_figure(fig, stem) -> list[str]:
    """Save a figure as PNG and SVG next to each other; returns the paths."""
    paths = [f"{stem}.png", f"{stem}.svg"]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths


# The paper's maximal errors (m): north, east, position (Tables 2 and 3; MODEL.md).
PAPER = {
    "SINS/BD": (275.1, -183.4, 219.8),
    "SINS/DVL": (-314.5, -185.9, 202.3),
    "SINS/BD/DVL": (-118.6, -98.7, 109.1),
    "EKF": (-384.4, -255.0, 284.5),
    "CKF": (-118.6, -98.7, 109.1),
}
PAPER_FIGURES = {frozenset({"SINS/BD", "SINS/DVL", "SINS/BD/DVL"}): ("Table 2", "Figure 5"),
                 frozenset({"EKF", "CKF"}): ("Table 3", "Figure 6")}
SIGNED = (("north", "max_north_error_m"), ("east", "max_east_error_m"))


# ----------------------------------------------------------------------------- reading runs

def load_results(rundir) -> list[dict]:
    """metrics.json of the complete runs of an experiment folder (runs/<experiment>), each with
    '_folder'. With experiment.json (written by each batch) only that batch's runs, in its order."""
    rundir = Path(rundir)
    manifest = rundir / "experiment.json"
    if manifest.is_file():
        folders = [rundir / r for r in json.loads(manifest.read_text())["runs"]]
    else:
        folders = sorted(p.parent for p in rundir.glob("*/metrics.json"))
    out = []
    for folder in folders:
        try:
            m = json.loads((folder / "metrics.json").read_text())
        except (OSError, ValueError):
            continue
        m["_folder"] = str(folder)
        out.append(m)
    return out


def _label(point: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items())


def _stats(values) -> dict:
    v = np.asarray(values, dtype=float)
    return {"mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
            "mean_abs": float(np.mean(np.abs(v))), "worst": float(v[np.argmax(np.abs(v))])}


def aggregate(results: list[dict]) -> list[dict]:
    """One group per (row, sweep point) in order of first appearance: the number of runs, how
    many diverged, and per metric mean, sample std, mean magnitude and worst run (sign kept);
    the paper's (north, east, position) where the row name matches and there is no sweep point."""
    groups: dict = {}
    for r in results:
        groups.setdefault((r["row"] or r["experiment"], _label(r.get("point") or {})), []).append(r)
    out = []
    for (row, _), rs in groups.items():
        point = rs[0].get("point") or {}
        cfg = {}
        if rs[0].get("_folder") and (Path(rs[0]["_folder"]) / "config.yaml").is_file():
            cfg = yaml.load((Path(rs[0]["_folder"]) / "config.yaml").read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        g = {"experiment": rs[0]["experiment"], "row": row, "point": point, "runs": len(rs),
             "diverged": sum(bool(r.get("diverged")) for r in rs), "config": cfg,
             "run_indices": sorted(r["run_index"] for r in rs)}
        for key in ("max_north_error_m", "max_east_error_m", "max_position_error_m", "rmse_position_m",
                    "final_position_error_m"):
            g[key] = _stats([r["metrics"][key] for r in rs])
        g["paper"] = PAPER.get(row) if not point else None
        out.append(g)
    return out


# ----------------------------------------------------------------------------- tables

def table_columns(groups: list[dict]) -> list[tuple[str, str]]:
    """(csv name, label) of every numeric column of the table, in order."""
    cols = [("runs", "Runs")]
    with_paper = any(g["paper"] for g in groups)
    for name, _ in SIGNED:
        cols += [(f"{name}_mean_m", f"{name.title()} mean"), (f"{name}_std_m", f"{name.title()} std"),
                 (f"{name}_mean_abs_m", f"{name.title()} mean |.|"), (f"{name}_worst_m", f"{name.title()} worst")]
        if with_paper:
            cols.append((f"paper_{name}_m", f"{name.title()} paper"))
    cols += [("position_mean_m", "Position mean"), ("position_std_m", "Position std"), ("position_worst_m", "Position worst")]
    if with_paper:
        cols.append(("paper_position_m", "Position paper"))
    cols += [("rmse_mean_m", "RMSE mean")]
    return cols


def table_values(g: dict) -> dict:
    """The numbers of one table line by csv column name (None where there is none)."""
    v = {"runs": g["runs"]}
    for i, (name, key) in enumerate(SIGNED):
        st = g[key]
        v.update({f"{name}_mean_m": st["mean"], f"{name}_std_m": st["std"], f"{name}_mean_abs_m": st["mean_abs"],
                  f"{name}_worst_m": st["worst"], f"paper_{name}_m": g["paper"][i] if g["paper"] else None})
    st = g["max_position_error_m"]
    v.update({"position_mean_m": st["mean"], "position_std_m": st["std"], "position_worst_m": st["worst"],
              "paper_position_m": g["paper"][2] if g["paper"] else None, "rmse_mean_m": g["rmse_position_m"]["mean"]})
    return v


def table_notes(groups: list[dict]) -> list[str]:
    """What a reader of the table needs to know (MODEL.md, section Metrics)."""
    if not groups:
        return []
    runs = sorted({g["runs"] for g in groups})
    eval_start = {g["config"].get("metrics", {}).get("eval_start_s") for g in groups} - {None}
    start = f"t >= {min(eval_start):g} s" if eval_start else "the evaluation window"
    notes = [f"Maximal errors (m) over {start}, {'/'.join(map(str, runs))} Monte Carlo run(s) per line. North and east: "
             "each run's signed maximum (the value of largest magnitude); 'mean' and 'std' are the mean and sample "
             "standard deviation of these signed values, 'mean abs' the mean of their magnitudes, 'worst' the run of "
             "largest magnitude with its sign. Position: each run's maximum of sqrt(north^2 + east^2)."]
    for g in groups:
        cfg = g["config"]
        ie = cfg.get("initial_errors", {})
        if cfg.get("sensors") == ["dvl"] and ie.get("lat_deg") == 0 and ie.get("lon_deg") == 0:
            notes.append(f"{g['row']} starts from a position fix (initial lat/lon errors 0, MODEL.md): the DVL cannot "
                         "observe position, so from the paper's 0.5 deg (about 55 km) initial error it could never "
                         "come down to the paper's 202 m.")
            break
    bad = [row for row, (n, e, pos) in PAPER.items() if pos < abs(n) and any(g["paper"] and g["row"] == row for g in groups)]
    if bad:
        notes.append("The paper's tables are not self-consistent: position = sqrt(north^2 + east^2) >= |north|, yet its "
                     "position error is below its north error in " + ", ".join(
                         f"{r} ({PAPER[r][2]} < |{PAPER[r][0]}|)" for r in bad)
                     + ". Its figures are shown for comparison, not as targets.")
    rows = {g["row"] for g in groups}
    if "CKF" in rows and any(g["paper"] for g in groups):
        notes.append("The CKF row is the configuration of Table 2's SINS/BD/DVL row (so are the paper's figures).")
    div = [f"{g['row']}{' ' + _label(g['point']) if g['point'] else ''}: {g['diverged']} of {g['runs']}"
           for g in groups if g["diverged"]]
    if div:
        notes.append("Diverged runs (a filter's covariance lost positive definiteness; its estimate froze), "
                     "included in the statistics: " + "; ".join(div) + ".")
    return notes


def _fmt(x, digits=1) -> str:
    return "" if x is None else (str(x) if isinstance(x, int) else f"{x:.{digits}f}")


def format_table(groups: list[dict], fmt: str = "md", title: str = "") -> str:
    """The paper-layout table of aggregated groups as markdown ('md'), 'csv' (full precision,
    one column per number, no notes) or 'latex' (booktabs)."""
    point_keys = list(dict.fromkeys(k for g in groups for k in g["point"]))
    cols = table_columns(groups)
    with_paper = any(g["paper"] for g in groups)
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["row", *point_keys, *(c for c, _ in cols), "diverged"])
        for g in groups:
            v = table_values(g)
            w.writerow([g["row"], *(g["point"].get(k, "") for k in point_keys),
                        *("" if v[c] is None else repr(v[c]) for c, _ in cols), g["diverged"]])
        return buf.getvalue()
    heads = ["Row", *(k.split(".")[-1] for k in point_keys), "Runs"]
    for name, _ in SIGNED:
        heads += [f"{name.title()} mean ± std", f"{name.title()} mean abs", f"{name.title()} worst"]
        heads += [f"{name.title()} paper"] if with_paper else []
    heads += ["Position mean ± std", "Position worst"] + (["Position paper"] if with_paper else []) + ["RMSE mean"]
    lines = []
    for g in groups:
        v = table_values(g)
        pm = "±" if fmt == "md" else r"\pm"
        cells = [g["row"] + (" †" if g["diverged"] and fmt == "md" else ""),
                 *(str(g["point"].get(k, "")) for k in point_keys), str(g["runs"])]
        for name, _ in SIGNED:
            cells += [f"{_fmt(v[f'{name}_mean_m'])} {pm} {_fmt(v[f'{name}_std_m'])}", _fmt(v[f"{name}_mean_abs_m"]),
                      _fmt(v[f"{name}_worst_m"])]
            cells += [_fmt(v[f"paper_{name}_m"])] if with_paper else []
        cells += [f"{_fmt(v['position_mean_m'])} {pm} {_fmt(v['position_std_m'])}", _fmt(v["position_worst_m"])]
        cells += [_fmt(v["paper_position_m"])] if with_paper else []
        cells += [_fmt(v["rmse_mean_m"])]
        lines.append(cells)
    notes = table_notes(groups)
    if fmt == "md":
        out = [f"**{title}**", ""] if title else []
        out += ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
        out += ["| " + " | ".join(c) + " |" for c in lines]
        if any(g["diverged"] for g in groups):
            notes.append("† some runs diverged (see above).")
        out += [""] + [f"- {n}" for n in notes]
        return "\n".join(out) + "\n"
    if fmt == "latex":
        esc = lambda t: t.replace("_", r"\_").replace("%", r"\%").replace("&", r"\&")  # noqa: E731
        math = lambda c: f"${c}$" if c and c[0] in "-0123456789" else esc(c)  # noqa: E731
        out = [r"\begin{table}[ht]", r"\centering"]
        if title:
            out.append(rf"\caption{{{esc(title)}}}")
        out += [r"\begin{tabular}{l" + "r" * (len(heads) - 1) + "}", r"\toprule",
                " & ".join(esc(h.replace("±", "$\\pm$")) for h in heads) + r" \\", r"\midrule"]
        out += [" & ".join([esc(c[0])] + [math(x) for x in c[1:]]) + r" \\" for c in lines]
        out += [r"\bottomrule", r"\end{tabular}"]
        if notes:
            out += [r"\par\smallskip\footnotesize"] + [esc(n).replace("^2", r"\textsuperscript{2}") + r"\par" for n in notes]
        out.append(r"\end{table}")
        return "\n".join(out) + "\n"
    raise ValueError(f"unknown table format {fmt!r} (md, csv or latex)")


def table_title(groups: list[dict]) -> str:
    if not groups:
        return ""
    rows = frozenset(g["row"] for g in groups)
    paper = PAPER_FIGURES.get(rows)
    name = groups[0]["experiment"]
    return f"{name}: maximal errors (m)" + (f", the layout of the paper's {paper[0]}" if paper else "")


def experiment_table(rundir, fmt: str = "md") -> str:
    """The table of an experiment folder (runs/<experiment>)."""
    groups = aggregate(load_results(rundir))
    if not groups:
        raise FileNotFoundError(f"{rundir}: no complete runs (no */metrics.json)")
    return format_table(groups, fmt, table_title(groups))


# ----------------------------------------------------------------------------- figures

ERROR_KEYS = (("north_error_m", "North error (m)"), ("east_error_m", "East error (m)"),
              ("position_error_m", "Position error (m)"))


def _series(folder, keys) -> dict:
    with np.load(Path(folder) / "series.npz") as data:
        return {k: data[k] for k in keys}


def error_figure(groups: list[tuple[str, list[dict]]], t_from_s: float = 0.0, title: str = ""):
    """North, east and position error against time, one colour per group (label, series of its
    Monte Carlo runs): the median over the runs and the 5-95 % band (a single run: its line)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True, constrained_layout=True)
    scale = []  # per group: the 95th percentile of the position error
    for i, (label, runs) in enumerate(groups):
        colour, style = f"C{i}", ("-", "--", ":", "-.")[i % 4]
        t = runs[0]["t_s"]
        keep = t >= t_from_s
        for ax, (key, ylabel) in zip(axes, ERROR_KEYS):
            y = np.stack([r[key][: len(t)] for r in runs])[:, keep]
            med = np.median(y, axis=0)
            ax.plot(t[keep] / 3600.0, med, color=colour, ls=style, lw=1.2,
                    label=f"{label} (median of {len(runs)})" if len(runs) > 1 else label)
            if len(runs) > 1:
                lo, hi = np.percentile(y, [5, 95], axis=0)
                ax.fill_between(t[keep] / 3600.0, lo, hi, color=colour, alpha=0.15, lw=0)
            ax.set_ylabel(ylabel)
        scale.append(float(np.percentile(np.stack([r["position_error_m"][: len(t)] for r in runs])[:, keep], 95)))
    if len(scale) > 1 and min(scale) > 0 and max(scale) / min(scale) > 20:  # one row would flatten the others
        for ax in axes[:2]:
            ax.set_yscale("symlog", linthresh=min(scale))
        axes[2].set_yscale("log")
        axes[-1].set_title("(logarithmic: the rows differ by more than 20 times)", fontsize=8)
    for ax, tag in zip(axes, ("(a) north", "(a) east", "(b) position")):
        ax.grid(True, alpha=0.3)
        ax.text(0.005, 0.97, tag, transform=ax.transAxes, va="top", fontsize=9)
        ax.axhline(0.0, color="k", lw=0.5)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(f"Time (h), from t = {t_from_s:g} s; shaded: 5-95 % of the Monte Carlo runs")
    if title:
        fig.suptitle(title)
    return fig


def sweep_figure(groups: list[dict], title: str = ""):
    """Maximal position error (mean ± std over the runs, and the worst run) against the first
    swept key, one line per row and combination of the other swept keys."""
    keys = list(dict.fromkeys(k for g in groups for k in g["point"]))
    xkey = keys[0]
    lines: dict = {}
    for g in groups:
        rest = ", ".join(f"{k.split('.')[-1]}={g['point'].get(k)}" for k in keys[1:])
        lines.setdefault(g["row"] + (f" ({rest})" if rest else ""), []).append(g)
    xs = [g["point"][xkey] for g in groups]
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs)
    cats = list(dict.fromkeys(map(str, xs)))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    for i, (label, gs) in enumerate(lines.items()):
        if numeric:
            gs = sorted(gs, key=lambda g: g["point"][xkey])
        x = np.array([g["point"][xkey] if numeric else cats.index(str(g["point"][xkey])) for g in gs], dtype=float)
        x = x + (0 if numeric else 0.08 * (i - (len(lines) - 1) / 2))
        for ax, key in zip(axes, ("max_position_error_m", "rmse_position_m")):
            mean = np.array([g[key]["mean"] for g in gs])
            std = np.array([g[key]["std"] for g in gs])
            worst = np.array([g[key]["worst"] for g in gs])
            ax.errorbar(x, mean, yerr=std, color=f"C{i}", marker="o", ms=4, capsize=3, lw=1.2,
                        ls="-" if numeric else "none", label=f"{label}: mean ± std")
            ax.plot(x, worst, color=f"C{i}", marker="v", ms=4, ls=":" if numeric else "none", lw=1, label=f"{label}: worst run")
    for ax, ylabel in zip(axes, ("Maximal position error (m)", "Position RMSE (m)")):
        ax.set_xlabel(xkey)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if not numeric:
            ax.set_xticks(range(len(cats)), cats)
        vals = [g["max_position_error_m" if "Maximal" in ylabel else "rmse_position_m"]["worst"] for g in groups]
        if min(vals) > 0 and max(vals) / min(vals) > 30:
            ax.set_yscale("log")
    axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return fig


def plot_experiment(rundir, out_dir=None, max_groups: int = 8) -> list[str]:
    """The figures of an experiment folder into out_dir (default rundir/figures): track.png/svg
    (Figure 4), errors.png/svg (errors over time per row; Figures 5 and 6) when it has at most
    max_groups rows x points, sweep.png/svg for a sweep. Returns the written paths."""
    rundir = Path(rundir)
    out_dir = Path(out_dir) if out_dir else rundir / "figures"
    out_dir.mkdir(parents=True, exist_ok=True)
    results = load_results(rundir)
    if not results:
        raise FileNotFoundError(f"{rundir}: no complete runs (no */metrics.json)")
    groups = aggregate(results)
    paper = PAPER_FIGURES.get(frozenset(g["row"] for g in groups))
    name = groups[0]["experiment"]
    paths = []
    first = _series(results[0]["_folder"], ("truth_lat_deg", "truth_lon_deg"))
    fig = track_figure(first["truth_lat_deg"], first["truth_lon_deg"])
    paths += save_figure(fig, out_dir / "track")
    if len(groups) <= max_groups:
        by_group = {}
        for r in results:
            by_group.setdefault((r["row"] or r["experiment"], _label(r.get("point") or {})), []).append(r)
        keys = ("t_s",) + tuple(k for k, _ in ERROR_KEYS)
        series_groups = [(row + (f" {pt}" if pt else ""), [_series(r["_folder"], keys) for r in rs])
                         for (row, pt), rs in by_group.items()]
        t_from = min(g["config"].get("metrics", {}).get("eval_start_s", 0.0) for g in groups)
        title = f"{name}: position errors" + (f" (paper {paper[1]})" if paper else "")
        paths += save_figure(error_figure(series_groups, t_from, title), out_dir / "errors")
    if any(g["point"] for g in groups):
        xkey = next(k for g in groups for k in g["point"])
        paths += save_figure(sweep_figure(groups, f"{name}: maximal position error and RMSE against {xkey}"), out_dir / "sweep")
    return paths
