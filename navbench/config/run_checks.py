"""The checks of one run's config across its sections (navbench.config.experiment.Experiment
runs them in this order; the first that fails is the error): a trajectory or a recording, the
draws a replay allows, sizes and the fusion schedule (section 3.2), the fusion rule against the
sensors, latencies, the SINS's start, the alignment, the swings, the segments and the streams
inside the run. Each raises KeyedError naming the key."""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING

from navbench.config import fusion_rules, schedule
from navbench.config.base import MAX_ABS_LAT_DEG, KeyedError

if TYPE_CHECKING:
    from navbench.config.experiment import Experiment

MAX_SAMPLES = 10**9  # IMU samples (duration_s x imu.rate_hz) and sensor samples a run may have
REPLAY_DRAWS = ("initial_errors", "outage_start")  # the draws that leave a recording's streams as recorded


def _trajectory_or_recording(exp: Experiment) -> None:
    if exp.trajectory is None and exp.recording is None:
        raise KeyedError("trajectory", "required key is missing (or name a recording: folder to replay)")
    drawn = [d for d in exp.monte_carlo_draws if d not in REPLAY_DRAWS]
    if exp.recording is not None and drawn:
        raise KeyedError(
            "monte_carlo_draws",
            f"{', '.join(drawn)} would change the sensors' streams, which "
            f"the recording fixes: only {' and '.join(REPLAY_DRAWS)} can be drawn "
            "in a replay",
        )


def _drawn_outages(exp: Experiment) -> None:
    """A drawn outage needs the outage_start draw (else it would be silently left out) and ends inside the run."""
    drawn = {s: o for s, stream in exp.all_streams().items() if (o := getattr(stream, "drawn_outage", None))}
    for section, o in drawn.items():
        if "outage_start" not in exp.monte_carlo_draws:
            raise KeyedError(f"{section}.drawn_outage", "is set, but monte_carlo_draws does not list outage_start")
        if o.start_to_s + o.duration_s > exp.duration_s:
            raise KeyedError(
                f"{section}.drawn_outage",
                f"can end at {o.start_to_s + o.duration_s:g} s "
                f"(start_to_s + duration_s), after duration_s ({exp.duration_s:g} s)",
            )


def _bounded_size(exp: Experiment) -> None:
    """A finite but absurd rate, interval or duration (1e308, 1e-300) is refused before the
    schedule is made or anything allocates (runs before _schedule_exists)."""
    least = 1.0 / schedule.MAX_DENOMINATOR
    intervals = {
        "imu.rate_hz": 1.0 / exp.imu.rate_hz,
        "fusion.sins_interval_s": exp.fusion.sins_interval_s,
        **({"fusion.tick_s": exp.fusion.tick_s} if exp.fusion.tick_s else {}),
        "metrics.record_interval_s": exp.metrics.record_interval_s,
        **{f"{name}.interval_s": stream.interval_s for name, stream in exp.all_streams().items()},
    }
    for key, value in intervals.items():
        if value < least:
            raise KeyedError(key, f"gives an interval of {value:g} s, below the schedule's {least:g} s")
        if value > exp.duration_s:
            raise KeyedError(key, f"gives an interval of {value:g} s, longer than duration_s ({exp.duration_s} s)")
    if exp.duration_s / min(intervals.values()) > MAX_SAMPLES:
        raise KeyedError(
            "duration_s",
            f"{exp.duration_s} s at an interval of {min(intervals.values()):g} s exceeds {MAX_SAMPLES:.0e} samples",
        )
    if getattr(exp.fusion, "latency_buffer_s", 0.0) / exp.fusion.sins_interval_s > MAX_SAMPLES:
        raise KeyedError(
            "fusion.latency_buffer_s",
            f"keeps more than {MAX_SAMPLES:.0e} states, got {exp.fusion.latency_buffer_s} s",
        )


def _schedule_exists(exp: Experiment) -> None:
    try:
        tick = exp.fusion_tick()
    except schedule.ScheduleError as exc:
        raise KeyedError(exc.key, exc.detail) from None
    record = schedule.exact(exp.metrics.record_interval_s, "metrics.record_interval_s") / tick
    if record.denominator != 1:
        raise KeyedError(
            "metrics.record_interval_s",
            f"{exp.metrics.record_interval_s} s is not a multiple of the fusion tick {float(tick):g} s",
        )
    n_ticks = Fraction(exp.duration_s).limit_denominator(schedule.MAX_DENOMINATOR) / tick
    if n_ticks.denominator != 1 or n_ticks.numerator % record.numerator != 0:
        raise KeyedError(
            "duration_s",
            f"{exp.duration_s} s is not a whole number of record intervals ({exp.metrics.record_interval_s} s)",
        )


def _fusion_fits_sensors(exp: Experiment) -> None:
    if len(set(exp.sensors)) != len(exp.sensors):
        raise KeyedError("sensors", f"lists a sensor twice: {exp.sensors}")
    if len(set(exp.monte_carlo_draws)) != len(exp.monte_carlo_draws):
        raise KeyedError("monte_carlo_draws", f"lists a draw twice: {exp.monte_carlo_draws}")
    if len(exp.sensors) < 2 and exp.fusion.rule in fusion_rules.FUSING:
        raise KeyedError("fusion.rule", f"{exp.fusion.rule!r} fuses two local filters but sensors is {exp.sensors}")
    # checked whatever the rule (wrong if unused too), but not the default a config navbench wrote holds
    configured = (
        "federated_betas" in exp.fusion.model_fields_set
        and exp.fusion.federated_betas != type(exp.fusion).model_fields["federated_betas"].default
    )
    if (configured or exp.fusion.rule == "federated") and len(exp.fusion.federated_betas) != len(exp.sensors):
        raise KeyedError(
            "fusion.federated_betas",
            f"needs one share per sensor ({len(exp.sensors)}), got {exp.fusion.federated_betas}",
        )
    if exp.metrics.eval_start_s >= exp.duration_s:
        raise KeyedError("metrics.eval_start_s", f"must be before the end of the run ({exp.duration_s} s)")


def _latency_compensable(exp: Experiment) -> None:
    """A latency must be shorter than the run, and compensated only within the loop's buffer
    and by the jitted backend (every sensor's, in use or not)."""
    for name, stream in exp.all_streams().items():
        latency = stream.latency_s
        if latency >= exp.duration_s:
            raise KeyedError(
                f"{name}.latency_s", f"must be shorter than the run (duration_s {exp.duration_s} s), got {latency}"
            )
        if exp.fusion.latency == "compensate" and latency > exp.fusion.latency_buffer_s:
            raise KeyedError(
                f"{name}.latency_s",
                f"{latency} s exceeds fusion.latency_buffer_s "
                f"({exp.fusion.latency_buffer_s} s), the longest latency compensated",
            )
        if exp.fusion.latency == "compensate" and latency > 0 and exp.filter.backend == "filterpy":
            raise KeyedError(
                "fusion.latency",
                f"compensate (for {name}.latency_s = {latency}) runs in the jitted "
                "loop only: use filter.backend jax or fusion.latency ignore",
            )


def _sins_starts_off_the_poles(exp: Experiment) -> None:
    if not exp.table_1_track:  # a recorded track: its reference is checked with the recording
        return
    lat = exp.trajectory.start_lat_deg + exp.initial_errors.lat_deg
    if abs(lat) >= MAX_ABS_LAT_DEG:
        raise KeyedError(
            "initial_errors.lat_deg",
            f"puts the SINS's start at latitude {lat:g} deg (trajectory."
            f"start_lat_deg + lat_deg must be inside +-{MAX_ABS_LAT_DEG:g} deg)",
        )


def _aligned_at_rest(exp: Experiment) -> None:
    a = exp.alignment
    if a.kind == "none":
        return
    if a.duration_s > exp.duration_s:
        raise KeyedError(
            "alignment.duration_s",
            f"must be within the run (duration_s {exp.duration_s} s), got "
            f"{a.duration_s} (--set alignment.duration_s=... for a shorter run)",
        )
    for i, s in enumerate(exp.trajectory.segments if exp.table_1_track else ()):  # else the track's (tracks)
        if s.start_s < a.duration_s and (s.accel_east_mps2 or s.accel_north_mps2):
            raise KeyedError(
                "alignment.duration_s",
                f"the ship must be at rest over it, but trajectory.segments.{i} "
                f"accelerates from {s.start_s} s (got {a.duration_s} s)",
            )


def _swings_sampled(exp: Experiment) -> None:
    for axis in ("pitch", "roll", "heading") if exp.table_1_track else ():
        period = getattr(exp.trajectory, axis).period_s
        if period < 2.0 / exp.imu.rate_hz:
            raise KeyedError(
                f"trajectory.{axis}.period_s",
                f"must be at least two IMU intervals (2 / imu.rate_hz = {2.0 / exp.imu.rate_hz:g} s), got {period}",
            )


def _segments_cover_run(exp: Experiment) -> None:
    if not exp.table_1_track:  # a recorded track covers the run: checked with its recording
        return
    segs = exp.trajectory.segments
    if segs[0].start_s != 0.0:
        raise KeyedError("trajectory.segments.0.start_s", f"the first segment must start at 0 (got {segs[0].start_s})")
    for i in range(1, len(segs)):
        if segs[i].start_s != segs[i - 1].end_s:
            raise KeyedError(
                f"trajectory.segments.{i}.start_s",
                f"must equal the previous segment's end_s ({segs[i - 1].end_s}), got {segs[i].start_s}",
            )
    if segs[-1].end_s < exp.duration_s:
        raise KeyedError(
            f"trajectory.segments.{len(segs) - 1}.end_s",
            f"segments end at {segs[-1].end_s} s but duration_s is {exp.duration_s} s",
        )


def _streams_inside_run(exp: Experiment) -> None:
    for name, stream in exp.all_streams().items():
        if stream.interval_s > exp.duration_s:
            raise KeyedError(
                f"{name}.interval_s", f"must not exceed duration_s ({exp.duration_s}), got {stream.interval_s}"
            )
        for i, (start, end) in enumerate(stream.outages_s):
            if start < 0.0 or end > exp.duration_s:
                raise KeyedError(f"{name}.outages_s.{i}", f"[{start}, {end}] is outside the run [0, {exp.duration_s}]")


CHECKS = (
    _trajectory_or_recording,
    _drawn_outages,
    _bounded_size,
    _schedule_exists,
    _fusion_fits_sensors,
    _latency_compensable,
    _sins_starts_off_the_poles,
    _aligned_at_rest,
    _swings_sampled,
    _segments_cover_run,
    _streams_inside_run,
)


def check(exp: Experiment) -> None:
    """Run every check of CHECKS on exp, in order."""
    for one in CHECKS:
        one(exp)
