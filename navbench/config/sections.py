"""Config sections of the vehicle, the IMU, the filters and the scoring (paper section 4).

Keys carry their units; the SI-valued properties are the one place they are converted, for
the simulator and the filters alike.
"""

from __future__ import annotations

from typing import Annotated, Literal, NamedTuple, Optional

import numpy as np
from pydantic import Field, field_validator, model_validator

from navbench.config import filter_kinds, fusion_rules
from navbench.config.base import (
    DEG,
    MAX_ABS_LAT_DEG,
    MAX_ACCEL_MPS2,
    MAX_SPEED_MPS,
    MAX_TRAJECTORY_S,
    Angle,
    KeyedError,
    NonNegFloat,
    NonNegVec3,
    PositiveFloat,
    Section,
    Vec3,
)
from navbench.config.filter_kinds import UkfParams
from navbench.physics.earth import G0_MPS2


class Swing(Section):
    """One attitude swing, angle = mean + amplitude sin(2 pi t / period + phase) (section 4)."""

    amplitude_deg: Annotated[float, Field(ge=-180.0, le=180.0)]
    period_s: PositiveFloat
    mean_deg: Angle = 0.0
    phase_deg: Angle = 0.0


class Segment(Section):
    """A Table 1 motion state: constant horizontal acceleration in n over [start_s, end_s]."""

    start_s: Annotated[float, Field(ge=0)]
    end_s: Annotated[float, Field(le=MAX_TRAJECTORY_S)]
    accel_east_mps2: Annotated[float, Field(ge=-MAX_ACCEL_MPS2, le=MAX_ACCEL_MPS2)] = 0.0
    accel_north_mps2: Annotated[float, Field(ge=-MAX_ACCEL_MPS2, le=MAX_ACCEL_MPS2)] = 0.0

    @model_validator(mode="after")
    def _ordered(self):
        if self.end_s <= self.start_s:
            raise KeyedError("end_s", f"must be greater than start_s ({self.start_s}), got {self.end_s}")
        return self


class Trajectory(Section):
    """Truth trajectory: the paper's section 4 (start point, swings, Table 1 segments), or a
    recorded track, `recording`: a recording folder whose reference.csv the truth follows
    (navbench.recordings.tracks; docs/recordings.md), when the other keys are not used."""

    start_lat_deg: Optional[Annotated[float, Field(gt=-MAX_ABS_LAT_DEG, lt=MAX_ABS_LAT_DEG)]] = None
    start_lon_deg: Optional[Annotated[float, Field(ge=-180.0, le=360.0)]] = None
    height_m: float = 0.0
    pitch: Optional[Swing] = None
    roll: Optional[Swing] = None
    heading: Optional[Swing] = None
    segments: Optional[Annotated[list[Segment], Field(min_length=1)]] = None
    recording: Optional[str] = None

    def _unused(self, key: str, value) -> bool:
        """A key at None is left out of a dump (a recorded track's Table 1 keys, or no recording)."""
        return value is None

    @model_validator(mode="after")
    def _table_1_or_recorded(self):
        table_1 = ("start_lat_deg", "start_lon_deg", "pitch", "roll", "heading", "segments")
        for key in table_1 if self.recording is None else ():
            if getattr(self, key) is None:
                raise KeyedError(
                    key, "required key is missing (or name a recording: folder whose reference.csv is the track)"
                )
        return self

    @model_validator(mode="after")
    def _a_surface_vehicle(self):
        if self.recording is not None:  # the track's speed and attitude are checked with its reference (tracks)
            return self
        if abs(self.pitch.mean_deg) + abs(self.pitch.amplitude_deg) >= 90.0:
            raise KeyedError(
                "pitch.amplitude_deg",
                "|mean_deg| + |amplitude_deg| must be below 90 deg (the Euler angles "
                f"are singular at +-90 deg of pitch), got {self.pitch.mean_deg} and "
                f"{self.pitch.amplitude_deg}",
            )
        v = np.zeros(2)
        for i, s in enumerate(self.segments):  # the speed is largest at a segment's end (velocity is linear in it)
            v = v + (s.end_s - s.start_s) * np.array([s.accel_east_mps2, s.accel_north_mps2])
            if np.hypot(*v) > MAX_SPEED_MPS:
                raise KeyedError(
                    f"segments.{i}",
                    f"the speed reaches {np.hypot(*v):.4g} m/s at end_s ({s.end_s} s), "
                    f"above {MAX_SPEED_MPS:g} m/s (a surface vehicle)",
                )
        return self


class Imu(Section):
    """Inertial measurement unit: sampling and error model (section 4, items 5-8; docs/model.md).

    Per body axis (x, y, z = right, forward, up). Defaults are the paper's values; the paper
    gives accelerometer values for x and y only (its model is horizontal), so z is 0.
    Applied to the increments: dtheta += sf dtheta + (bias + GM) dt + ARW sqrt(dt) N(0, 1),
    likewise dv with the accelerometer terms (navbench.sensors.imu.corrupt_increments).
    """

    rate_hz: PositiveFloat = 100.0
    gyro_bias_deg_per_h: Vec3 = [0.01, 0.01, 0.01]  # constant drift, item 5
    arw_deg_per_sqrt_h: NonNegVec3 = [0.005, 0.005, 0.005]  # angle random walk, item 6 (docs/model.md reading)
    accel_bias_g0: Vec3 = [1e-4, 1e-4, 0.0]  # item 7
    vrw_g0_per_sqrt_hz: NonNegVec3 = [1e-5, 1e-5, 0.0]  # velocity random walk, item 8 (docs/model.md reading)
    gyro_scale_factor_ppm: Vec3 = [0.0, 0.0, 0.0]
    accel_scale_factor_ppm: Vec3 = [0.0, 0.0, 0.0]
    gyro_bias_instability_deg_per_h: NonNegVec3 = [0.0, 0.0, 0.0]  # first-order Gauss-Markov sigma
    gyro_bias_instability_tau_s: PositiveFloat = 3600.0
    accel_bias_instability_g0: NonNegVec3 = [0.0, 0.0, 0.0]
    accel_bias_instability_tau_s: PositiveFloat = 3600.0

    def si(self, g0_mps2: float) -> ImuSI:
        """The error model in SI units, accelerometer values in units of g0_mps2."""
        return ImuSI(
            dt_s=1.0 / self.rate_hz,
            gyro_bias_radps=np.asarray(self.gyro_bias_deg_per_h) * DEG / 3600.0,
            accel_bias_mps2=np.asarray(self.accel_bias_g0) * g0_mps2,
            arw_rad_per_sqrt_s=np.asarray(self.arw_deg_per_sqrt_h) * DEG / 60.0,
            vrw_mps_per_sqrt_s=np.asarray(self.vrw_g0_per_sqrt_hz) * g0_mps2,
            gyro_scale_factor=1e-6 * np.asarray(self.gyro_scale_factor_ppm),
            accel_scale_factor=1e-6 * np.asarray(self.accel_scale_factor_ppm),
            gyro_instability_radps=np.asarray(self.gyro_bias_instability_deg_per_h) * DEG / 3600.0,
            gyro_instability_tau_s=self.gyro_bias_instability_tau_s,
            accel_instability_mps2=np.asarray(self.accel_bias_instability_g0) * g0_mps2,
            accel_instability_tau_s=self.accel_bias_instability_tau_s,
        )


class ImuSI(NamedTuple):
    """Imu in SI units (per body axis, (3,) arrays): the one conversion, for the simulator and
    the filters."""

    dt_s: float
    gyro_bias_radps: np.ndarray
    accel_bias_mps2: np.ndarray
    arw_rad_per_sqrt_s: np.ndarray
    vrw_mps_per_sqrt_s: np.ndarray
    gyro_scale_factor: np.ndarray
    accel_scale_factor: np.ndarray
    gyro_instability_radps: np.ndarray
    gyro_instability_tau_s: float
    accel_instability_mps2: np.ndarray
    accel_instability_tau_s: float


class InitialErrors(Section):
    """The SINS's initial errors, computed minus true (section 4, items 1, 2 and 4)."""

    lat_deg: Annotated[float, Field(ge=-90.0, le=90.0)] = 0.5  # the SINS's start: inside MAX_ABS_LAT_DEG (Experiment)
    lon_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = 0.5
    vE_mps: Annotated[float, Field(ge=-MAX_SPEED_MPS, le=MAX_SPEED_MPS)] = 0.8
    vN_mps: Annotated[float, Field(ge=-MAX_SPEED_MPS, le=MAX_SPEED_MPS)] = 0.8
    phi_x_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = 1.0
    phi_y_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = 1.0
    phi_z_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = 5.0

    @property
    def position_rad(self) -> np.ndarray:
        """The latitude and longitude errors (rad)."""
        return np.array([self.lat_deg, self.lon_deg]) * DEG

    @property
    def phi_rad(self) -> np.ndarray:
        """The attitude errors phi_x, phi_y, phi_z (rad, eq. 1)."""
        return np.array([self.phi_x_deg, self.phi_y_deg, self.phi_z_deg]) * DEG


class Alignment(Section):
    """Alignment on the mooring (docs/model.md, "Alignment"). none: the SINS starts from the truth
    plus initial_errors. coarse: its attitude from the inertial-frame analytic alignment of the
    IMU's first duration_s (navbench.models.alignment; the ship at rest, swinging), its velocity zero
    (moored, known), the filters' initial attitude sigma the alignment's expected error; the
    filter's fine alignment follows. The position keeps initial_errors."""

    kind: Literal["none", "coarse"] = "none"
    duration_s: PositiveFloat = 300.0


class InitialSigma(Section):
    """The filters' initial standard deviations. Navigation states take |initial error| with
    these floors; the sensor states take these values (the paper's error magnitudes)."""

    position_floor_m: PositiveFloat = 10.0
    velocity_floor_mps: PositiveFloat = 0.05
    attitude_floor_deg: PositiveFloat = 0.05
    accel_bias_g0: PositiveFloat = 1e-4
    gyro_drift_deg_per_h: PositiveFloat = 0.01
    clock_bias_m: PositiveFloat = 30.0
    clock_drift_mps: PositiveFloat = 0.01
    dvl_velocity_drift_mps: PositiveFloat = 0.05
    dvl_drift_angle_arcmin: PositiveFloat = 1.0
    dvl_scale_factor_ppm: PositiveFloat = 100.0

    def accel_bias_mps2(self, g0_mps2: float) -> float:
        return self.accel_bias_g0 * g0_mps2

    @property
    def attitude_floor_rad(self) -> float:
        return self.attitude_floor_deg * DEG

    @property
    def gyro_drift_radps(self) -> float:
        return self.gyro_drift_deg_per_h * DEG / 3600.0

    @property
    def dvl_drift_angle_rad(self) -> float:
        return self.dvl_drift_angle_arcmin / 60.0 * DEG

    @property
    def dvl_scale_factor(self) -> float:
        return self.dvl_scale_factor_ppm * 1e-6


class Filter(Section):
    """The local filters: kind (paper: ckf; its baseline: ekf), UKF parameters, feedback."""

    kind: str = "ckf"  # one of config.filter_kinds.names(); ekf_linear: the traditional EKF (docs/filters.md)
    backend: Literal["jax", "filterpy"] = "jax"  # filterpy: the reference oracle, eager and slow
    ukf_alpha: PositiveFloat = UkfParams.alpha
    ukf_beta: float = UkfParams.beta
    ukf_kappa: float = UkfParams.kappa
    feedback: Literal["closed", "open"] = "closed"
    initial_sigma: InitialSigma = InitialSigma()

    @field_validator("kind")
    @classmethod
    def _known_kind(cls, kind: str) -> str:
        if kind not in filter_kinds.names():
            raise ValueError(f"unknown filter kind {kind!r}; expected one of {', '.join(filter_kinds.names())}")
        return kind

    @property
    def params(self) -> UkfParams | None:
        """The parameter record of the kind (the UKF's), None for a kind without parameters."""
        return UkfParams(self.ukf_alpha, self.ukf_beta, self.ukf_kappa) if self.kind == "ukf" else None


class Fusion(Section):
    """Asynchronous fusion (section 3.2): the SINS solution interval T1, the fusion rule, and
    optionally a fusion tick coarser than the GCD (the conventional subdivision).

    Rules (navbench.fusion.rules): paper (the printed information sum), paper_exact (the same cases,
    the shared prior counted once; the default with two sensors), federated, centralized.
    With one sensor the run is a single filter."""

    rule: Optional[str] = None  # one of config.fusion_rules.RULES; None: paper_exact with two sensors
    sins_interval_s: PositiveFloat = 0.05
    tick_s: Optional[PositiveFloat] = None
    federated_betas: Annotated[list[PositiveFloat], Field(min_length=1)] = [0.5, 0.5]  # one per sensor
    # a late sample (latency_s > 0): compensate applies it at its sample time (navbench.fusion.latency),
    # ignore at its arrival tick as if taken then; the loop keeps at most latency_buffer_s of states
    latency: Literal["compensate", "ignore"] = "compensate"
    latency_buffer_s: PositiveFloat = 10.0
    # an outlier gate: a sample whose NIS exceeds the chi-square quantile of nis_gate_probability (its
    # dimension) is not applied, unless the sensor's last nis_gate_max_rejections samples were not
    # (a filter that has lost track would never take a sample again); None: every sample applied
    nis_gate_probability: Optional[Annotated[float, Field(gt=0.0, lt=1.0)]] = None
    nis_gate_max_rejections: Annotated[int, Field(ge=1)] = 5

    @field_validator("rule")
    @classmethod
    def _known_rule(cls, rule: str | None) -> str | None:
        if rule is not None and rule not in fusion_rules.RULES:
            raise ValueError(f"unknown fusion rule {rule!r}; expected one of {', '.join(fusion_rules.RULES)}")
        return rule

    def _unused(self, key: str, value) -> bool:
        """An unset gate (config.base.Section._unused)."""
        return key in ("nis_gate_probability", "nis_gate_max_rejections") and self.nis_gate_probability is None


class Metrics(Section):
    """Scoring (Tables 2 and 3): errors from eval_start_s (the paper's 15 min alignment), the
    interval of the stored series, and when a run counts as diverged."""

    eval_start_s: NonNegFloat = 900.0
    record_interval_s: PositiveFloat = 1.0
    # divergence (navbench.scoring.metrics.divergence), from eval_start_s: an error above divergence_error_m,
    # or the navigation NEES above divergence_nees for divergence_window_s, the NEES counted only
    # from divergence_nees_from_s (a filter converging from the paper's 55 km initial error has a
    # NEES in the thousands for minutes: inconsistent, not diverged)
    divergence_error_m: PositiveFloat = 10000.0
    divergence_nees: PositiveFloat = 1000.0
    divergence_window_s: NonNegFloat = 60.0
    divergence_nees_from_s: NonNegFloat = 900.0


class Earth(Section):
    g0_mps2: Annotated[float, Field(ge=9.7, le=9.9)] = G0_MPS2  # the Earth's normal gravity is 9.780-9.832


class Log(Section):
    """Per-run logs for playback (navbench.logs, docs/logs.md): log.mcap (Foxglove) and
    log.rrd (Rerun), with the series decimated to rate_hz (at most the record rate) and the
    raw Beidou and DVL samples in the MCAP to raw_rate_hz (None: every sample); runs: which
    Monte Carlo runs get them (first: run index 0 of each row and sweep point)."""

    mcap: bool = True
    rerun: bool = True
    rate_hz: PositiveFloat = 0.2
    raw_rate_hz: Optional[Annotated[PositiveFloat, Field(le=1e6)]] = 1.0  # 1e6: the schedule's 1e-6 s, every sample
    runs: Literal["first", "all", "none"] = "first"
