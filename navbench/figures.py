"""Figures of run folders (matplotlib, Agg: no display needed).

The sailing track (paper Figure 4), the errors over time per row with Monte Carlo bands
(Figures 5 and 6, titled from the manifest's paper block), and for a sweep the maximal
position error against the swept value.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from navbench import earth, results  # noqa: E402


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


ERROR_KEYS = (("north_error_m", "North error (m)"), ("east_error_m", "East error (m)"),
              ("position_error_m", "Position error (m)"))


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
    exp = results.load_experiment(rundir)
    groups, figure = exp.groups, (exp.paper or {}).get("figure")
    paths = []
    first = results.read_series(exp.results[0]["_folder"], ("truth_lat_deg", "truth_lon_deg"))
    fig = track_figure(first["truth_lat_deg"], first["truth_lon_deg"])
    paths += save_figure(fig, out_dir / "track")
    if len(groups) <= max_groups:
        keys = ("t_s",) + tuple(k for k, _ in ERROR_KEYS)
        series_groups = [(row + (f" {pt}" if pt else ""), [results.read_series(r["_folder"], keys) for r in rs])
                         for (row, pt), rs in results.group_runs(exp.results).items()]
        t_from = min(g["config"].get("metrics", {}).get("eval_start_s", 0.0) for g in groups)
        title = f"{exp.name}: position errors" + (f" (paper {figure})" if figure else "")
        paths += save_figure(error_figure(series_groups, t_from, title), out_dir / "errors")
    if any(g["point"] for g in groups):
        xkey = next(k for g in groups for k in g["point"])
        paths += save_figure(sweep_figure(groups, f"{exp.name}: maximal position error and RMSE against {xkey}"),
                             out_dir / "sweep")
    return paths
