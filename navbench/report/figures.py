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

from navbench.physics import earth
from navbench.pipeline import sweep_points
from navbench.report import results  # noqa: E402
from navbench.report.ensembles import ensemble_consistency
from navbench.report.records import AggregatedLine, EnsembleConsistency


def track_figure(
    lat_deg, lon_deg, estimates: dict | None = None, title: str = "Sailing track of the vehicle (paper Figure 4)"
):
    """The track (the paper's Figure 4): East and North displacement from the start, km; with
    estimates ({label: (lat_deg, lon_deg)}), each drawn dashed over it."""
    lat0 = np.deg2rad(lat_deg[0])
    r_m, r_n = (float(r) for r in earth.radii(lat0, np))

    def km(lat, lon):
        return np.deg2rad(lon - lon_deg[0]) * r_n * np.cos(lat0) / 1e3, np.deg2rad(lat - lat_deg[0]) * r_m / 1e3

    east, north = km(lat_deg, lon_deg)
    fig, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
    ax.plot(east, north, lw=1.5, label="reference" if estimates else None)
    for label, (lat, lon) in (estimates or {}).items():
        ax.plot(*km(lat, lon), "--", lw=1.0, label=label)
    ax.plot(east[0], north[0], "go", label="start")
    ax.plot(east[-1], north[-1], "rs", label="end")
    ax.set_xlabel("East (km)")
    ax.set_ylabel("North (km)")
    ax.set_title(title)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best" if estimates else "lower right", fontsize="x-small" if estimates else None)
    return fig


def save_figure(fig, stem) -> list[str]:
    """Save a figure as PNG and SVG next to each other; returns the paths."""
    paths = [f"{stem}.png", f"{stem}.svg"]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths


SWEPT = ("max_position_error_m", "rmse_position_m")  # the metrics of the sweep figure's two panels
ERROR_KEYS = (
    ("north_error_m", "North error (m)"),
    ("east_error_m", "East error (m)"),
    ("position_error_m", "Position error (m)"),
)


def _plain_ticks(ax) -> None:
    """Tick labels as plain numbers (1, 10, -100) on a log or symlog axis, not -10^0."""
    from matplotlib.ticker import FuncFormatter

    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))


WIDE = 30.0  # positive values spanning more than this factor get a logarithmic axis; fewer, a linear one


def _log_if_wide(ax, values) -> None:
    """A logarithmic y axis with plain tick labels where the finite positive `values` span more
    than WIDE times (one line would flatten the others), ticked at 1, 2, 5 x 10^k within three
    decades (else one decade's tick may be the only label); else the linear one stays."""
    from matplotlib.ticker import LogLocator

    v = np.concatenate([np.ravel(np.asarray(x, float)) for x in values])
    v = v[np.isfinite(v) & (v > 0)]
    if v.size and v.max() > WIDE * v.min():
        ax.set_yscale("log")
        if v.max() < 1000.0 * v.min():
            ax.yaxis.set_major_locator(LogLocator(10.0, subs=(1.0, 2.0, 5.0)))
        _plain_ticks(ax)


FEW_RUNS = 5  # up to this many Monte Carlo runs a figure draws each run; more: their median and 5-95 % band


def time_unit(span_s: float) -> tuple[str, float]:
    """The time axis's unit for a window of span_s: s up to 20 min, min up to 5 h, else h."""
    return ("s", 1.0) if span_s <= 1200.0 else ("min", 60.0) if span_s <= 18000.0 else ("h", 3600.0)


def _band(ax, t, y, colour, style, label) -> bool:
    """Each run's line (at most FEW_RUNS runs), or the median with the 5-95 % band of more;
    True where a band was shaded. The band, and a line of more than 2000 points, rasterised in
    the SVG (as vectors they are megabytes; the text and axes stay vectors)."""
    many = len(y) > FEW_RUNS
    lines = [np.median(y, axis=0)] if many else list(y)
    name = f"{label} (median of {len(y)})" if many else label if len(y) == 1 else f"{label} ({len(y)} runs)"
    for k, line in enumerate(lines):
        width = 1.2 if many or len(y) == 1 else 0.9
        ax.plot(t, line, color=colour, ls=style, lw=width, rasterized=len(t) > 2000, label=name if k == 0 else None)
    if many:
        lo, hi = np.percentile(y, [5, 95], axis=0)
        ax.fill_between(t, lo, hi, color=colour, alpha=0.15, lw=0, rasterized=True)
    return many


def _difference_panel(ax, groups, t_from_s) -> bool:
    """Position error of the second group minus the first's, run by run (the same run indices:
    the same random streams), over the whole run: where two filters differ, in the transient
    before t_from_s too (a dotted line marks where scoring starts). True where a band was shaded."""
    (la, ra), (lb, rb) = groups
    t = ra[0]["t_s"]
    unit, per = time_unit(t[-1] - t[0])
    y = np.stack([b["position_error_m"][: len(t)] - a["position_error_m"][: len(t)] for a, b in zip(ra, rb)])
    shaded = _band(ax, t / per, y, "C3", "-", f"{lb} - {la}, paired runs")
    ax.axvline(t_from_s / per, color="k", ls=":", lw=0.8)
    scored = np.abs(y[:, t >= t_from_s])
    lin = max(float(np.percentile(scored, 99)) if scored.size else 0.0, 0.01)
    if np.abs(y).max() > 20 * lin:  # the first minutes dwarf the scored window: linear near 0, logarithmic beyond
        ax.set_yscale("symlog", linthresh=lin)
        _plain_ticks(ax)
    ax.set_ylabel("Position error\ndifference (m)")
    ax.set_xlabel(f"Time ({unit}), the whole run; dotted: scoring starts")
    ax.legend(loc="upper right", fontsize=8)
    return shaded


def error_figure(groups: list[tuple[str, list[dict]]], t_from_s: float = 0.0, title: str = ""):
    """North, east and position error against time from t_from_s, one colour per group (label,
    series of its Monte Carlo runs): each run's line, or for more than FEW_RUNS runs the median and
    the 5-95 % band; panels (a), (b), (c), on a time axis in s, min or h by the window's length.
    Two groups with the same number of runs get panel (d) on its own time axis: their run-by-run
    position-error difference over the whole run (Figure 6: CKF - EKF)."""
    two = len(groups) == 2 and len(groups[0][1]) == len(groups[1][1])
    fig = plt.figure(figsize=(8, 10.5 if two else 8.5), constrained_layout=True)
    grid = fig.add_gridspec(4 if two else 3, 1)
    axes = [fig.add_subplot(grid[0])]
    axes += [fig.add_subplot(grid[k], sharex=axes[0]) for k in (1, 2)] + ([fig.add_subplot(grid[3])] if two else [])
    t0 = groups[0][1][0]["t_s"]
    unit, per = time_unit(t0[-1] - max(t_from_s, t0[0]))
    scale, shaded = [], False  # per group: the 95th percentile of the position error
    for i, (label, runs) in enumerate(groups):
        colour, style = f"C{i}", ("-", "--", ":", "-.")[i % 4]
        t = runs[0]["t_s"]
        keep = t >= t_from_s
        for ax, (key, ylabel) in zip(axes, ERROR_KEYS):
            y = np.stack([r[key][: len(t)] for r in runs])[:, keep]
            shaded |= _band(ax, t[keep] / per, y, colour, style, label)
            ax.set_ylabel(ylabel)
        scale.append(float(np.percentile(np.stack([r["position_error_m"][: len(t)] for r in runs])[:, keep], 95)))
    if len(scale) > 1 and min(scale) > 0 and max(scale) > WIDE * min(scale):  # one row would flatten the others
        for ax in axes[:2]:
            ax.set_yscale("symlog", linthresh=min(scale))
            _plain_ticks(ax)
        axes[2].set_yscale("log")
        _plain_ticks(axes[2])
        axes[0].set_title(
            f"(rows differ by more than {WIDE:g} times: linear within ±{min(scale):.3g} m, "
            "logarithmic beyond; position logarithmic)",
            fontsize=8,
        )
    if two:
        shaded |= _difference_panel(axes[3], groups, t_from_s)
    for ax, tag in zip(axes, ("(a) north", "(b) east", "(c) position", "(d) difference")):
        ax.grid(True, alpha=0.3)
        ax.text(0.005, 0.97, tag, transform=ax.transAxes, va="top", fontsize=9)
        ax.axhline(0.0, color="k", lw=0.5)
    for ax in axes[:2]:
        ax.tick_params(labelbottom=False)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[2].set_xlabel(
        f"Time ({unit}), from t = {t_from_s:g} s" + ("; shaded: 5-95 % of the Monte Carlo runs" if shaded else "")
    )
    if title:
        fig.suptitle(title)
    return fig


def _sweep_lines(groups: list[AggregatedLine], keys: list[str]) -> dict[str, list[AggregatedLine]]:
    """The groups by line of the sweep figure: the row and the values of the swept keys after the first."""
    lines: dict = {}
    for g in groups:
        rest = ", ".join(f"{k.split('.')[-1]}={g.point.get(k)}" for k in keys[1:])
        lines.setdefault(g.row + (f" ({rest})" if rest else ""), []).append(g)
    return lines


def sweep_figure(groups: list[AggregatedLine], title: str = ""):
    """Maximal position error (mean ± std over the runs, and the worst run) against the first
    swept key, one line per row and combination of the other swept keys."""
    keys = sweep_points.keys(g.point for g in groups)
    xkey, lines = keys[0], _sweep_lines(groups, keys)
    xs = [g.point[xkey] for g in groups]
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs)
    cats = list(dict.fromkeys(map(str, xs)))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    for i, (label, gs) in enumerate(lines.items()):
        if numeric:
            gs = sorted(gs, key=lambda g: g.point[xkey])
        x = np.array([g.point[xkey] if numeric else cats.index(str(g.point[xkey])) for g in gs], dtype=float)
        x = x + (0 if numeric else 0.08 * (i - (len(lines) - 1) / 2))
        for ax, key in zip(axes, SWEPT):
            mean = np.array([g.metrics[key].mean for g in gs])
            std = np.array([g.metrics[key].std or 0.0 for g in gs])  # None: one run
            worst = np.array([g.metrics[key].worst for g in gs])
            style = {"color": f"C{i}", "ms": 4}
            line_style = "-" if numeric else "none"
            ax.errorbar(
                x, mean, yerr=std, marker="o", capsize=3, lw=1.2, ls=line_style, label=f"{label}: mean ± std", **style
            )
            ax.plot(x, worst, marker="v", ls=":" if numeric else "none", lw=1, label=f"{label}: worst run", **style)
    for ax, key, ylabel in zip(axes, SWEPT, ("Maximal position error (m)", "Position RMSE (m)")):
        ax.set_xlabel(xkey)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if not numeric:  # a recording by its folder's name (the run config holds its whole path)
            names = [Path(c).name for c in cats] if xkey.endswith("recording") else cats
            ax.set_xticks(range(len(cats)), names, rotation=45 if sum(map(len, names)) > 60 else 0)
        _log_if_wide(ax, [[st.worst, st.mean - (st.std or 0.0)] for st in (g.metrics[key] for g in groups)])
    axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return fig


def consistency_figure(lines: list[tuple[str, EnsembleConsistency, np.ndarray]], title: str = ""):
    """The ensemble NEES of 7 and 17 states and the ensemble NIS of each sensor against time (in
    s, min or h by the window: time_unit), one colour per table line (label,
    ensembles.ensemble_consistency, record times in s), each with its 95 % band for the line's runs
    (dashed; the NIS band follows the updates pooled in each interval); a panel logarithmic only
    where its values span more than WIDE times."""
    stats = list(dict.fromkeys(k for _, c, _ in lines for k in c.ensembles))
    unit, per = time_unit(max(float(t[-1] - t[0]) for _, _, t in lines))
    fig, axes = plt.subplots(
        len(stats), 1, figsize=(8, 2.4 * len(stats) + 0.8), sharex=True, constrained_layout=True, squeeze=False
    )
    for ax, key in zip(axes[:, 0], stats):
        drawn = [c.ensembles[key] for _, c, _ in lines if key in c.ensembles]
        for i, (label, c, t_s) in enumerate(lines):
            e = c.ensembles.get(key)
            if e is None:
                continue
            t = t_s / per
            ax.plot(t, e.value, color=f"C{i}", lw=0.8, label=f"{label} ({e.runs} runs)", rasterized=len(t) > 2000)
            ax.plot(t, e.lo, color=f"C{i}", lw=0.8, ls="--")
            ax.plot(t, e.hi, color=f"C{i}", lw=0.8, ls="--")
            ax.axhline(e.dim, color="k", lw=0.5)
        _log_if_wide(ax, [a for e in drawn for a in (e.value, e.lo, e.hi)])
        ax.set_ylabel(key.replace("nees_", "NEES ").replace("nis_", "NIS "))
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel(
        f"Time ({unit}); dashed: the 95 % chi-square band of the ensemble mean, thin black: the dimension"
    )
    if title:
        fig.suptitle(title)
    return fig


def _track(exp: results.ExperimentRuns, max_groups: int):
    """The paper's Figure 4 (its track alone), or for any other experiment (a replay) the track with
    the estimate of each line's first run over it."""
    first = results.read_series(exp.results[0]["_folder"], ("truth_lat_deg", "truth_lon_deg"))
    if exp.paper:
        return track_figure(first["truth_lat_deg"], first["truth_lon_deg"])
    estimates = {}
    for (row, pt), rs in list(results.group_runs(exp.results).items())[:max_groups]:
        est = results.read_series(rs[0]["_folder"], ("est_lat_deg", "est_lon_deg"))
        label = " ".join(filter(None, (row, pt))) + f" (run {rs[0]['run_index']})"
        estimates[label] = (est["est_lat_deg"], est["est_lon_deg"])
    title = f"{exp.name}: the track and each line's estimate"
    return track_figure(first["truth_lat_deg"], first["truth_lon_deg"], estimates, title)


def _consistency_lines(exp: results.ExperimentRuns) -> list[tuple[str, EnsembleConsistency, np.ndarray]]:
    """(label, ensemble consistency over the whole run, record times in s) of each line with the series."""
    lines = []
    for (row, pt), rs in results.group_runs(exp.results).items():
        c = ensemble_consistency(rs, 0.0)
        if c is not None:
            t_s = results.read_series(rs[0]["_folder"], ("t_s",))["t_s"][: len(c.ensembles["nees_7"].value)]
            lines.append((row + (f" {pt}" if pt else ""), c, t_s))
    return lines


def _scored_from_s(groups: list[AggregatedLine]) -> float:
    """The earliest start of the groups' scoring windows (0 where a config sets none)."""
    return min(g.config.get("metrics", {}).get("eval_start_s", 0.0) for g in groups)


def plot_experiment(rundir, out_dir=None, max_groups: int = 8, consistency: bool = False) -> list[str]:
    """The figures of an experiment folder into out_dir (default rundir/figures): track.png/svg
    (Figure 4), errors.png/svg (errors over time per row; Figures 5 and 6) when it has at most
    max_groups rows x points, sweep.png/svg for a sweep; consistency: consistency.png/svg (the
    ensemble NEES and NIS, consistency_figure). Returns the written paths. Every series is read
    before out_dir is made: a run that cannot be read leaves nothing written."""
    rundir = Path(rundir)
    exp = results.load_experiment(rundir)
    groups, figure = exp.groups, (exp.paper or {}).get("figure")
    figs = {"track": _track(exp, max_groups)}
    if len(groups) <= max_groups:
        title = f"{exp.name}: position errors" + (f" (paper {figure})" if figure else "")
        figs["errors"] = error_figure(_series_groups(exp), _scored_from_s(groups), title)
    lines = _consistency_lines(exp) if consistency and len(groups) <= max_groups else []
    if lines:
        figs["consistency"] = consistency_figure(lines, f"{exp.name}: ensemble NEES and NIS")
    if any(g.point for g in groups):
        xkey = next(k for g in groups for k in g.point)
        figs["sweep"] = sweep_figure(groups, f"{exp.name}: maximal position error and RMSE against {xkey}")
    return _save_all(figs, Path(out_dir) if out_dir else rundir / "figures")


def _save_all(figs: dict, out_dir: Path) -> list[str]:
    """Each figure as out_dir/<name>.png and .svg (out_dir made first); the written paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    return [path for name, fig in figs.items() for path in save_figure(fig, out_dir / name)]


def _series_groups(exp, prefix: str = "") -> list[tuple[str, list[dict]]]:
    """(label, series of its runs) per table line of a loaded experiment (results.ExperimentRuns)."""
    keys = ("t_s",) + tuple(k for k, _ in ERROR_KEYS)
    return [
        (prefix + row + (f" {pt}" if pt else ""), [results.read_series(r["_folder"], keys) for r in rs])
        for (row, pt), rs in results.group_runs(exp.results).items()
    ]


def plot_compare(rundir_a, rundir_b, out_dir=None) -> list[str]:
    """compare.png/svg in out_dir (default rundir_a/figures): the errors of both experiments'
    lines overlaid (labelled A: and B:), with the difference panel when each has one line."""
    a, b = results.load_experiment(rundir_a), results.load_experiment(rundir_b)
    groups = _series_groups(a, "A: ") + _series_groups(b, "B: ")
    title = f"A = {Path(rundir_a).name} against B = {Path(rundir_b).name}"
    return _save_all(
        {"compare": error_figure(groups, _scored_from_s(a.groups + b.groups), title)},
        Path(out_dir) if out_dir else Path(rundir_a) / "figures",
    )
