"""The columns of the paper-layout table (navbench.report.tables): their CSV names and labels, with
the --consistency and --columns ones, and one line's numbers by column.
"""

from __future__ import annotations

from navbench.report.records import AggregatedLine

SIGNED = (("north", "max_north_error_m"), ("east", "max_east_error_m"))


def consistency_columns(groups: list[AggregatedLine]) -> list[str]:
    """The NEES / NIS keys of the groups (results.consistency_keys): the --consistency columns."""
    return list(dict.fromkeys(k for g in groups for k in g.consistency))


def consistency_label(key: str) -> str:
    """mean_nees_17 -> 'NEES 17', mean_nis_bd -> 'NIS bd'."""
    return key.removeprefix("mean_").replace("_", " ", 1).replace("nees", "NEES").replace("nis", "NIS", 1)


def table_columns(groups: list[AggregatedLine], consistency: bool = False) -> list[tuple[str, str]]:
    """(csv name, label) of every numeric column of the table, in order; consistency: per NEES /
    NIS key its mean over the runs, the mean band and the runs outside their band."""
    cols = [("runs", "Runs")]
    with_paper = any(g.paper for g in groups)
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
        label = consistency_label(key)
        cols += [
            (key, f"{label} mean"),
            (f"{key}_band_lo", f"{label} band lo"),
            (f"{key}_band_hi", f"{label} band hi"),
            (f"{key}_outside_band_runs", f"{label} runs outside band"),
        ]
    for key in extra_keys(groups):
        cols += [(f"{key}_mean", f"{key} mean"), (f"{key}_std", f"{key} std")]
    return cols


def extra_keys(groups: list[AggregatedLine]) -> list[str]:
    """The metrics asked for by `navbench table --columns KEY,...` (AggregatedLine.extra)."""
    return list(dict.fromkeys(k for g in groups for k in g.extra))


def metric_columns(columns: str) -> tuple[str, list[str]]:
    """--columns as (LaTeX layout, metric keys): 'short' or 'all', or a comma-separated list of
    metrics.json keys, each added as its mean and std over the runs (the short layout)."""
    if columns in ("short", "all"):
        return columns, []
    keys = [k.strip() for k in columns.split(",")]
    if not all(keys):
        raise ValueError(f"--columns: must be short, all or metric keys separated by commas, got {columns!r}")
    return "short", keys


def table_values(g: AggregatedLine) -> dict:
    """The numbers of one table line by csv column name (None where there is none)."""
    printed = {"north": g.paper.north_m, "east": g.paper.east_m, "position": g.paper.position_m} if g.paper else {}
    v = {"runs": g.runs}
    for name, key in SIGNED:
        st = g.metrics[key]
        v.update(
            {
                f"{name}_mean_m": st.mean,
                f"{name}_std_m": st.std,
                f"{name}_mean_abs_m": st.mean_abs,
                f"{name}_worst_m": st.worst,
                f"paper_{name}_m": printed.get(name),
            }
        )
    st = g.metrics["max_position_error_m"]
    v.update(
        {
            "position_mean_m": st.mean,
            "position_std_m": st.std,
            "position_worst_m": st.worst,
            "paper_position_m": printed.get("position"),
            "rmse_mean_m": g.metrics["rmse_position_m"].mean,
        }
    )
    for key, c in g.consistency.items():
        v.update(
            {
                key: c.mean,
                f"{key}_band_lo": c.band_lo,
                f"{key}_band_hi": c.band_hi,
                f"{key}_outside_band_runs": c.runs_outside,
            }
        )
    for key, st in g.extra.items():
        v.update({f"{key}_mean": st.mean, f"{key}_std": st.std})
    return v
