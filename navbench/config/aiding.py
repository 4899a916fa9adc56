"""Config sections of the aiding sensors: sampling streams, Beidou, the DVL (paper sections 2.2, 2.3)."""

from __future__ import annotations

from typing import Annotated, Literal, Optional

import numpy as np
from pydantic import Field, model_validator

from navbench.config.base import DEG, Angle, KeyedError, NonNegFloat, PositiveFloat, Section, Vec3, Window
from navbench.physics.earth import A_M


class DrawnOutage(Section):
    """An outage of duration_s whose start each Monte Carlo run draws uniformly from
    [start_from_s, start_to_s] (monte_carlo_draws: outage_start; navbench.sensors.draws)."""

    duration_s: PositiveFloat
    start_from_s: NonNegFloat = 0.0
    start_to_s: NonNegFloat

    @model_validator(mode="after")
    def _ordered(self):
        if self.start_to_s < self.start_from_s:
            raise KeyedError(
                "start_to_s", f"must be at least start_from_s ({self.start_from_s}), got {self.start_to_s}"
            )
        return self


class Stream(Section):
    """Sampling of an aiding sensor: samples at phase_s + k interval_s, arriving latency_s after
    they are taken; none inside an outage window [start_s, end_s] (closed), nor inside the run's
    drawn outage (drawn_outage). clock_offset_s: the run takes each sample's t_s and arrival_s
    less it (a recording's stream on another clock; in a simulated run, a timing error)."""

    interval_s: PositiveFloat
    phase_s: NonNegFloat = 0.0
    latency_s: NonNegFloat = 0.0
    outages_s: list[Window] = []
    drawn_outage: Optional[DrawnOutage] = None
    clock_offset_s: float = 0.0  # the stream's time stamps minus the IMU's clock: each sample taken at t_s - offset

    def _unused(self, key: str, value) -> bool:
        """No drawn_outage, a zero lever_arm_m or clock_offset_s (config.base.Section._unused)."""
        return (key == "drawn_outage" and value is None) or (
            key in ("lever_arm_m", "clock_offset_s") and not np.any(value)
        )

    @model_validator(mode="after")
    def _sampling(self):
        if self.phase_s >= self.interval_s:
            raise KeyedError("phase_s", f"must be smaller than interval_s ({self.interval_s}), got {self.phase_s}")
        for i, (start, end) in enumerate(self.outages_s):
            if end <= start:
                raise KeyedError(f"outages_s.{i}", f"end ({end}) must be greater than start ({start})")
        return self


class Satellite(Section):
    """A Beidou satellite: geostationary at geo_lon_deg, or a circular orbit of radius_m,
    inclination_deg, raan_deg (longitude of the ascending node at t = 0, i.e. in the inertial
    frame that coincides with ECEF at t = 0) and arg_lat_deg (argument of latitude at t = 0)."""

    name: str
    geo_lon_deg: Angle | None = None
    radius_m: Annotated[float, Field(gt=A_M, le=1.0e9)] | None = None  # above the Earth, below 1e9 m
    inclination_deg: Annotated[float, Field(ge=0.0, le=180.0)] | None = None
    raan_deg: Angle | None = None
    arg_lat_deg: Angle | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        orbit = ("radius_m", "inclination_deg", "raan_deg", "arg_lat_deg")
        if self.geo_lon_deg is not None:
            for key in orbit:
                if getattr(self, key) is not None:
                    raise KeyedError(key, "not allowed with geo_lon_deg (a GEO has a fixed orbit)")
        else:
            for key in orbit:
                if getattr(self, key) is None:
                    raise KeyedError(key, "required for a circular orbit (or give geo_lon_deg)")
        return self


class Clock(Section):
    """Receiver clock, docs/model.md's reading of eq. (8): bias' = drift, drift' = -drift/tau + w,
    w scaled so that the drift's stationary std is drift_sigma_mps (items 9-11)."""

    bias_m: float = 30.0
    drift_mps: float = 0.01
    drift_sigma_mps: NonNegFloat = 0.01
    drift_tau_s: PositiveFloat = 1800.0


def _default_satellites():
    return [
        Satellite(name="C03", geo_lon_deg=110.5),
        Satellite(name="C04", geo_lon_deg=160.0),
        Satellite(name="IGSO-1", radius_m=42164172.0, inclination_deg=55.0, raan_deg=58.0, arg_lat_deg=60.0),
        Satellite(name="IGSO-2", radius_m=42164172.0, inclination_deg=55.0, raan_deg=-2.0, arg_lat_deg=120.0),
    ]


class Beidou(Stream):
    """Beidou pseudo-ranges and pseudo-range rates (paper section 2.2; docs/model.md)."""

    interval_s: PositiveFloat = 0.5
    elevation_mask_deg: Annotated[float, Field(ge=-90.0, lt=90.0)] = 10.0
    pseudorange_noise_m: NonNegFloat = 5.0
    pseudorange_rate_noise_mps: NonNegFloat = 0.05
    # per-satellite first-order Gauss-Markov pseudo-range error (ionosphere, troposphere,
    # multipath residuals): stationary std and correlation time; 0 = off (the paper's base)
    pseudorange_gm_sigma_m: NonNegFloat = 0.0
    pseudorange_gm_tau_s: PositiveFloat = 600.0
    # per-satellite constant satellite position (ephemeris) error, N(0, sigma^2) per ECEF axis; 0 = off
    ephemeris_error_sigma_m: NonNegFloat = 0.0
    light_time: bool = True
    clock: Clock = Clock()
    satellites: Annotated[list[Satellite], Field(min_length=1)] = Field(default_factory=_default_satellites)

    @model_validator(mode="after")
    def _unique_names(self):
        seen = set()
        for i, sat in enumerate(self.satellites):
            if sat.name in seen:
                raise KeyedError(f"satellites.{i}.name", f"duplicate satellite name {sat.name!r}")
            seen.add(sat.name)
        return self


class Dvl(Stream):
    """Doppler velocity log: speed over ground and drift angle (paper section 2.3, eqs. 9-13)."""

    interval_s: PositiveFloat = 0.1
    velocity_drift_sigma_mps: NonNegFloat = 0.05  # dVd, item 12
    velocity_drift_tau_s: PositiveFloat = 300.0  # 1/beta_d, item 15
    drift_angle_sigma_arcmin: NonNegFloat = 1.0  # dDelta, item 14
    drift_angle_tau_s: PositiveFloat = 900.0  # 1/beta_Delta, item 15
    scale_factor_ppm: float = 100.0  # dC = 1e-4, item 13
    speed_noise_mps: NonNegFloat = 0.01  # not in the paper
    drift_angle_noise_deg: NonNegFloat = 0.0  # not in the paper
    across_track_noise_mps: NonNegFloat = 0.003  # white velocity noise across the measured direction; not in the paper
    min_speed_mps: PositiveFloat = 1e-6  # below it the drift angle is defined as 0
    # the least across-track white-noise std the filters' R assumes (R's across-track variance is
    # across_track_noise^2 + (speed x drift_angle_noise)^2, at least this squared)
    across_track_sigma_floor_mps: PositiveFloat = 0.003
    # the velocity the filters turn by the heading error in the DVL model (docs/model.md,
    # "SINS/DVL consistency"): measurement, at rest the DVL's own velocity (the mean of the
    # earlier samples of reference_window_s), which carries no heading information there, or
    # estimate, the corrected SINS velocity (eq. 10 as printed)
    heading_linearisation: Literal["measurement", "estimate"] = "measurement"
    # the window of earlier samples whose mean direction the filters take for the DVL's velocity
    # drift at low speed, and whose mean velocity the measurement form turns at rest: not the
    # sample's own, whose noise would bias the drift and read as heading (docs/model.md)
    reference_window_s: PositiveFloat = 1.0
    lever_arm_m: Vec3 = [0.0, 0.0, 0.0]  # the DVL from the IMU, RFU body axes (m): compensated with the gyro's rate

    @property
    def drift_angle_sigma_rad(self) -> float:
        return self.drift_angle_sigma_arcmin / 60.0 * DEG

    @property
    def drift_angle_noise_rad(self) -> float:
        return self.drift_angle_noise_deg * DEG

    @property
    def scale_factor(self) -> float:
        """dC (dimensionless)."""
        return self.scale_factor_ppm * 1e-6


class BeidouFix(Stream):
    """A Beidou position fix (an RDSS-like active fix, loosely coupled): latitude and longitude
    with white North and East errors of noise_m (1-sigma each), plus, with gm_sigma_m, a
    Gauss-Markov error per axis (stationary sigma gm_sigma_m, correlation time gm_tau_s)."""

    interval_s: PositiveFloat = 1.0
    noise_m: NonNegFloat = 10.0
    lever_arm_m: Vec3 = [0.0, 0.0, 0.0]  # the antenna from the IMU, RFU body axes (m)
    gm_sigma_m: NonNegFloat = 0.0  # a first-order Gauss-Markov error per axis (slow RDSS-like errors), off
    gm_tau_s: PositiveFloat = 600.0

    def _unused(self, key: str, value) -> bool:
        return super()._unused(key, value) or (key in ("gm_sigma_m", "gm_tau_s") and not self.gm_sigma_m)
