"""Monte Carlo over what a run does not know: per-run draws of the configured errors.

`monte_carlo_draws` lists which configured values are read as 1-sigma values and replaced, in
run k, by a draw from N(0, value^2), independently per component:

    imu_biases         imu.gyro_bias_deg_per_h and imu.accel_bias_g0 (per axis)
    dvl_scale_factor   dvl.scale_factor_ppm
    clock_bias         beidou.clock.bias_m (the receiver clock bias at t = 0)
    clock_drift        beidou.clock.drift_mps (the receiver clock drift at t = 0)
    initial_errors     every key of initial_errors (lat, lon, vE, vN, phi_x, phi_y, phi_z)
    outage_start       each aiding stream's drawn_outage: its start uniform in [start_from_s,
                       start_to_s], the outage added to the stream's outages_s

Each has its own stream (navbench.sensors.noise.DRAWS, component = its index in
config.experiment.DRAWS), from (seed, run index) only: run k's draws are the same whatever
the batch size and executor, and choosing one draw does not change another. The filters'
initial sigma stays the configured value (navbench.fusion.runner.initial_sigma), which is then
the true 1-sigma of the error the run starts from.
"""

from __future__ import annotations

import numpy as np

from navbench.config import SENSOR_SECTIONS, Experiment
from navbench.config.experiment import DRAWS
from navbench.sensors import noise

# The error states of navbench.models.error_state that each kind of draw starts off their
# estimate in run k; the DVL's Gauss-Markov errors (velocity drift, drift angle) start from their
# stationary law in every run (navbench.sensors.dvl), drawn or not.
DRAWN_STATES = {
    "initial_errors": ("dlat_rad", "dlon_rad", "dvE_mps", "dvN_mps", "phi_x_rad", "phi_y_rad", "phi_z_rad"),
    "imu_biases": (
        "accel_bias_x_mps2",
        "accel_bias_y_mps2",
        "gyro_drift_x_radps",
        "gyro_drift_y_radps",
        "gyro_drift_z_radps",
    ),
    "clock_bias": ("clock_bias_m",),
    "clock_drift": ("clock_drift_mps",),
    "dvl_scale_factor": ("dvl_scale_factor",),
    "outage_start": (),  # an outage: no error state
}
ALWAYS_RANDOM_STATES = ("dvl_velocity_drift_mps", "dvl_drift_angle_rad")

INITIAL_ERROR_KEYS = ("lat_deg", "lon_deg", "vE_mps", "vN_mps", "phi_x_deg", "phi_y_deg", "phi_z_deg")


def _draw(exp: Experiment, run_index: int, what: str, sigma) -> np.ndarray:
    gen = noise.rng(exp.seed, run_index, noise.DRAWS, DRAWS.index(what))
    sigma = np.asarray(sigma, dtype=float)
    return gen.standard_normal(sigma.shape) * sigma


def _floats(a) -> list[float]:
    return [float(v) for v in np.atleast_1d(a)]


def _drawn_outages(exp: Experiment, run_index: int, update: dict) -> dict:
    """Each stream with a drawn_outage (as update has it so far), the run's outage added: one
    uniform per sensor section (in SENSOR_SECTIONS' order), so that a section's start does not
    depend on the others'."""
    gen = noise.rng(exp.seed, run_index, noise.DRAWS, DRAWS.index("outage_start"))
    u = gen.uniform(size=len(SENSOR_SECTIONS))
    out = {}
    for i, section in enumerate(SENSOR_SECTIONS.values()):
        stream = update.get(section, getattr(exp, section, None))
        o = getattr(stream, "drawn_outage", None)
        if o is not None:
            start = o.start_from_s + float(u[i]) * (o.start_to_s - o.start_from_s)
            out[section] = stream.model_copy(update={"outages_s": stream.outages_s + [[start, start + o.duration_s]]})
    return out


def apply(exp: Experiment, run_index: int) -> Experiment:
    """The run's config with its drawn values in place of the configured ones.

    Parameters
    ----------
    exp : navbench.config.Experiment
    run_index : int

    Returns
    -------
    navbench.config.Experiment
        exp itself when nothing is drawn.
    """
    if not exp.monte_carlo_draws:
        return exp
    update = {}
    if "imu_biases" in exp.monte_carlo_draws:
        biases = _draw(exp, run_index, "imu_biases", exp.imu.gyro_bias_deg_per_h + exp.imu.accel_bias_g0)
        update["imu"] = exp.imu.model_copy(
            update={"gyro_bias_deg_per_h": _floats(biases[:3]), "accel_bias_g0": _floats(biases[3:])}
        )
    if "dvl_scale_factor" in exp.monte_carlo_draws:
        ppm = float(_draw(exp, run_index, "dvl_scale_factor", exp.dvl.scale_factor_ppm))
        update["dvl"] = exp.dvl.model_copy(update={"scale_factor_ppm": ppm})
    clock = {
        key: float(_draw(exp, run_index, what, getattr(exp.beidou.clock, key)))
        for what, key in (("clock_bias", "bias_m"), ("clock_drift", "drift_mps"))
        if what in exp.monte_carlo_draws
    }
    if clock:
        update["beidou"] = exp.beidou.model_copy(update={"clock": exp.beidou.clock.model_copy(update=clock)})
    if "outage_start" in exp.monte_carlo_draws:
        update |= _drawn_outages(exp, run_index, update)
    if "initial_errors" in exp.monte_carlo_draws:
        e = exp.initial_errors
        values = _draw(exp, run_index, "initial_errors", [getattr(e, k) for k in INITIAL_ERROR_KEYS])
        update["initial_errors"] = e.model_copy(update=dict(zip(INITIAL_ERROR_KEYS, _floats(values))))
    return exp.model_copy(update=update)
