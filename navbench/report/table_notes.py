"""The notes under the paper-layout table (navbench.report.tables): what its numbers are (docs/model.md,
section Metrics), the lines with runs not done, the paper's note and where its figures are left
out, the --set overrides, diverged runs, NEES outside its band, the Monte Carlo draws, and with
--consistency what the NEES / NIS columns hold.
"""

from __future__ import annotations

from navbench.config.experiment import DRAWS
from navbench.report import results
from navbench.report.numbers import significant
from navbench.report.records import AggregatedLine, IncompleteLine
from navbench.report.table_columns import consistency_columns, consistency_label
from navbench.report.table_lines import incomplete_note, line_label


def _window(groups: list[AggregatedLine]) -> str:
    eval_start = {g.config.get("metrics", {}).get("eval_start_s") for g in groups} - {None}
    return f"t >= {min(eval_start):g} s" if eval_start else "the evaluation window"


def _definitions(groups: list[AggregatedLine]) -> str:
    runs, start = sorted({g.runs for g in groups}), _window(groups)
    return (
        f"Maximal errors (m) over {start}, {'/'.join(map(str, runs))} Monte Carlo run(s) per line. North and east: "
        "each run's signed maximum (the value of largest magnitude); 'mean' and 'std' are the mean and sample "
        "standard deviation of these signed values, 'mean abs' the mean of their magnitudes, 'worst' the run of "
        "largest magnitude with its sign. Position: each run's maximum of sqrt(north^2 + east^2)."
    )


def _position_fix_note(groups: list[AggregatedLine]) -> list[str]:
    for g in groups:
        cfg = g.config
        ie = cfg.get("initial_errors", {})
        if cfg.get("sensors") == ["dvl"] and ie.get("lat_deg") == 0 and ie.get("lon_deg") == 0:
            aligned = (cfg.get("alignment") or {}).get("kind") == "coarse"
            return [
                f"{g.row} starts from a position fix (initial lat/lon errors 0, docs/model.md): the DVL cannot "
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


def _consistency_note(groups: list[AggregatedLine]) -> list[str]:
    shown = {g.row: g.paper for g in groups if g.paper}
    bad = [f"{row} ({p.position_m} < |{p.north_m}|)" for row, p in shown.items() if p.position_m < abs(p.north_m)]
    if not bad:
        return []
    return [
        "The paper's tables are not self-consistent: position = sqrt(north^2 + east^2) >= |north|, yet its "
        "position error is below its north error in "
        + ", ".join(bad)
        + ". Its figures are shown for comparison, not as targets."
    ]


def _nees_flags(groups: list[AggregatedLine]) -> list[str]:
    """The lines whose runs' mean NEES (7 or 17 states) lies outside its 95 % band: 'k of n runs'."""
    flags = []
    for g in groups:
        for key in results.NEES_KEYS:
            c = g.consistency.get(key)
            if c and c.runs_outside:
                flags.append(
                    f"{line_label(g)}: {c.runs_outside} of {c.runs} runs: {key} outside its 95 % band "
                    f"[{significant(c.band_lo)}, {significant(c.band_hi)}] (mean {significant(c.mean)})"
                )
    if not flags:
        return []
    return [
        f"NEES outside its chi-square band after the transient (each run's mean over {_window(groups)} against "
        "the 95 % band for its length; the band shown is the mean of the line's bands): " + "; ".join(flags) + "."
    ]


def _consistency_definition(groups: list[AggregatedLine]) -> list[str]:
    labels = " / ".join(consistency_label(k) for k in consistency_columns(groups))
    if not labels:
        return []
    return [
        f"{labels}: the mean over the line's runs of each run's mean NEES of the 7 navigation states and of all 17 "
        f"states over {_window(groups)}, and of the NIS of each sensor's updates; [lo, hi]: the mean of the runs' "
        "95 % chi-square bands for their lengths (docs/series.md). A consistent filter gives 7, 17 and each "
        "sensor's measurement dimension."
    ]


def _drawn_note(groups: list[AggregatedLine]) -> list[str]:
    """What the Monte Carlo runs draw (monte_carlo_draws) and what every run keeps at its configured value."""
    drawn = dict.fromkeys(d for g in groups for d in g.config.get("monte_carlo_draws") or ())
    if not drawn:
        return []
    kept = [d for d in DRAWS if d not in drawn and d != "outage_start"]  # no outage start without a drawn outage
    normal = [d for d in drawn if d != "outage_start"]
    return [
        "Drawn per Monte Carlo run from N(0, configured value^2) (monte_carlo_draws, docs/sensors.md): "
        + ", ".join(normal or ["none"])
        + ("; uniform in [start_from_s, start_to_s]: the start of each drawn_outage" if "outage_start" in drawn else "")
        + (f"; at their configured value in every run: {', '.join(kept)}" if kept else "")
        + "; the filters' initial sigma is the configured value."
    ]


def table_notes(
    groups: list[AggregatedLine],
    paper: dict | None = None,
    consistency: bool = False,
    incomplete: tuple[IncompleteLine, ...] = (),
) -> list[str]:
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
    if (paper or {}).get("note") and any(g.paper for g in groups):
        notes.append(paper["note"])
    left_out = dict.fromkeys(g.paper_left_out for g in groups if g.paper_left_out)
    if left_out:
        notes.append(
            "The paper's figures are left out: its runs last 10800 s and are scored from t = 900 s; "
            "these have " + "; ".join(left_out) + "."
        )
    overrides = dict.fromkeys(o for g in groups for o in g.overrides)
    if overrides:
        notes.append("Overrides of every line (--set): " + ", ".join(overrides) + ".")
    div = [f"{line_label(g)}: {g.diverged} of {g.runs}" for g in groups if g.diverged]
    if div:
        notes.append(
            "Diverged runs (a filter's covariance lost positive definiteness, or the error or NEES passed "
            "the metrics.divergence_* bounds; metrics.json says why and when), included in the statistics: "
            + "; ".join(div)
            + "."
        )
    return notes + _nees_flags(groups) + _drawn_note(groups)
