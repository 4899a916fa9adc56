"""A run as a Rerun recording (.rrd) with a default blueprint.

One `rr.RecordingStream` per run, never the global one, so runs logged in parallel (threads or
processes) do not mix. Whole series go in with `send_columns` on the `sim_time` timeline
(duration since the start of the run). Entities (docs/logs.md):
  /map/truth, /map/estimate                GeoPoints at each log time
  /map/truth_track, /map/estimate_track    GeoLineStrings of the whole track (static)
  /errors/north, /errors/east              Scalars [error, +3 sigma, -3 sigma] (m)
  /errors/position                         Scalars [error, 3 sqrt(sigma_N^2 + sigma_E^2)] (m)
  /errors/nees                             Scalars [NEES]
  /error_states/NAME                       Scalars [estimate, truth, estimate + 3 sigma, estimate - 3 sigma]
                                           for every error state whose true value is known
  /__properties/navbench                   the resolved config YAML, seed, run index
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from navbench import config, store
from navbench.config import Experiment
from navbench.models.error_state import STATE_NAMES

APPLICATION_ID = "navbench"
TIMELINE = "sim_time"

TRUTH_COLOR = (30, 180, 60)
EST_COLOR = (230, 50, 30)
BOUND_COLOR = (140, 140, 140)
ERROR_SERIES = {
    "north": (("north error", "+3 sigma", "-3 sigma"), (EST_COLOR, BOUND_COLOR, BOUND_COLOR)),
    "east": (("east error", "+3 sigma", "-3 sigma"), (EST_COLOR, BOUND_COLOR, BOUND_COLOR)),
    "position": (("position error", "3 sqrt(sN^2+sE^2)"), (EST_COLOR, BOUND_COLOR)),
    "nees": (("NEES (7 nav states)",), (EST_COLOR,)),
}
STATE_SERIES = (("estimate", "truth", "+3 sigma", "-3 sigma"), (EST_COLOR, TRUTH_COLOR, BOUND_COLOR, BOUND_COLOR))


def recording_id(exp: Experiment, run_index: int | None) -> str:
    """A recording id that names the run: experiment, row, seed, run index."""
    parts = [
        store.slug(exp.name),
        store.slug(exp.row) if exp.row else "",
        f"seed{exp.seed}",
        "" if run_index is None else f"r{run_index:03d}",
    ]
    return "-".join(p for p in parts if p)


def sensor_states(ser: dict) -> list[str]:
    """The error states whose true value the series holds (the sensor errors)."""
    return [n for n in STATE_NAMES if f"true_{n}" in ser]


def error_columns(ser: dict) -> dict[str, np.ndarray]:
    """The (N, k) scalar blocks of /errors/* (the order of ERROR_SERIES' names)."""
    sn, se = ser["north_sigma_m"], ser["east_sigma_m"]
    n, e = ser["north_error_m"], ser["east_error_m"]
    return {
        "north": np.column_stack([n, 3 * sn, -3 * sn]),
        "east": np.column_stack([e, 3 * se, -3 * se]),
        "position": np.column_stack([ser["position_error_m"], 3 * np.hypot(sn, se)]),
        "nees": ser["nees"][:, None],
    }


def state_columns(ser: dict, name: str) -> np.ndarray:
    est, sig = ser[f"est_{name}"], ser[f"sigma_{name}"]
    return np.column_stack([est, ser[f"true_{name}"], est + 3 * sig, est - 3 * sig])


def _plot(origin: str, name: str) -> rrb.TimeSeriesView:
    """A time series over the whole run (not the viewer's default window around the cursor)."""
    whole = rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite())
    return rrb.TimeSeriesView(
        origin=origin,
        name=name,
        axis_x=rrb.TimeAxis(view_range=whole),
        time_ranges=rrb.VisibleTimeRange(TIMELINE, range=whole),
    )


def map_zoom(lat_deg: np.ndarray, lon_deg: np.ndarray, pixels: float = 300.0) -> float:
    """A map zoom level at which the track spans about `pixels` of 256-pixel tiles (the world is
    256 2^zoom of them around; 300 fits the default panel of the Rerun viewer, which shows
    larger tiles), since the viewer's default zoom is fixed."""
    ok = np.isfinite(lat_deg) & np.isfinite(lon_deg)
    if not ok.any():
        return 10.0
    lat, lon = lat_deg[ok], lon_deg[ok]
    span = max(np.ptp(lat), np.ptp(lon) * np.cos(np.deg2rad(np.mean(lat))), 1e-6)
    return float(np.clip(np.floor(np.log2(pixels * 360.0 / (256.0 * span))), 1.0, 18.0))


def blueprint(states: list[str], zoom: float = 10.0) -> rrb.Blueprint:
    """Map of both tracks beside the position errors with their bounds; the sensor-error
    estimates against truth in tabs below."""
    errors = rrb.Vertical(
        _plot("/errors/north", "North error (m) with 3 sigma"),
        _plot("/errors/east", "East error (m) with 3 sigma"),
        _plot("/errors/position", "Position error (m)"),
    )
    top = rrb.Horizontal(
        rrb.MapView(origin="/map", name="Track: truth (green), estimate (red)", zoom=zoom), errors, column_shares=[1, 1]
    )
    tabs = [_plot(f"/error_states/{n}", n) for n in states]
    tabs.append(_plot("/errors/nees", "NEES"))
    return rrb.Blueprint(
        rrb.Vertical(top, rrb.Tabs(*tabs), row_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
    )


def _series_style(rec: rr.RecordingStream, path: str, names, colors) -> None:
    rec.log(path, rr.SeriesLines(names=list(names), colors=list(colors)), static=True)


def write(path: Path, exp: Experiment, ser: dict, run_index: int | None = None) -> Path:
    """Write the .rrd of one run (ser: the series already decimated to log.rate_hz), atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    states = sensor_states(ser)
    rec = rr.RecordingStream(
        APPLICATION_ID, recording_id=recording_id(exp, run_index), make_default=False, make_thread_default=False
    )
    with store.atomic_path(path) as tmp:
        _write(rec, tmp, exp, ser, run_index, states)
    return path


def _write(rec: rr.RecordingStream, tmp: Path, exp: Experiment, ser: dict, run_index, states) -> None:
    try:
        rec.save(str(tmp), default_blueprint=blueprint(states, map_zoom(ser["truth_lat_deg"], ser["truth_lon_deg"])))
        rec.send_recording_name(f"{exp.name} {exp.row} run {run_index}".replace("  ", " ").strip())
        rec.send_property(
            "navbench",
            rr.AnyValues(
                config_yaml=config.dump(exp),
                experiment=exp.name,
                row=exp.row,
                seed=exp.seed,
                run_index=-1 if run_index is None else run_index,
            ),
        )
        times = [rr.TimeColumn(TIMELINE, duration=np.asarray(ser["t_s"], dtype=np.float64))]

        for who, color in (("truth", TRUTH_COLOR), ("estimate", EST_COLOR)):
            key = "truth" if who == "truth" else "est"
            ll = np.column_stack([ser[f"{key}_lat_deg"], ser[f"{key}_lon_deg"]])
            rec.send_columns(f"/map/{who}", indexes=times, columns=rr.GeoPoints.columns(positions=ll))
            rec.log(
                f"/map/{who}", rr.GeoPoints.from_fields(colors=[color], radii=[rr.Radius.ui_points(6.0)]), static=True
            )
            track = ll[np.isfinite(ll).all(axis=1)]
            if len(track) < 2:
                continue
            width = 1.5 if who == "truth" else 4.0  # the truth, drawn last, thin over the wider estimate
            rec.log(
                f"/map/{who}_track",
                rr.GeoLineStrings(lat_lon=[track], colors=[color], radii=[rr.Radius.ui_points(width)]),
                static=True,
            )

        for name, block in error_columns(ser).items():
            rec.send_columns(f"/errors/{name}", indexes=times, columns=rr.Scalars.columns(scalars=block))
            _series_style(rec, f"/errors/{name}", *ERROR_SERIES[name])
        for name in states:
            rec.send_columns(
                f"/error_states/{name}", indexes=times, columns=rr.Scalars.columns(scalars=state_columns(ser, name))
            )
            _series_style(rec, f"/error_states/{name}", *STATE_SERIES)
        rec.flush()
    finally:
        rec.disconnect()
