"""The checks of a run config that need its trajectory, made before anything is simulated:
every Beidou satellite stays above beidou.elevation_mask_deg for the whole run, along the truth
(navbench.recordings.tracks.motion, which refuses a track reaching config.base.MAX_ABS_LAT_DEG of
latitude). They compute with numpy, so that `navbench validate` and the planning of `navbench
run` do not import JAX (issue 22 item 4)."""

from __future__ import annotations

import numpy as np

from navbench.config import Beidou, ConfigError, Experiment, schedule
from navbench.physics import gnss
from navbench.physics.trajectory import Motion


def elevation_table(cfg: Beidou, motion: Motion, duration_s: float):
    """The satellites' elevations along the truth trajectory.

    Parameters
    ----------
    cfg : navbench.config.Beidou
    motion : navbench.physics.trajectory.Motion
        Evaluated with numpy.
    duration_s : float, s

    Returns
    -------
    t : (N,), s
        The Beidou sample grid over the whole run, outages included.
    elevation : (N, S), deg
    """
    t = schedule.sample_times(cfg.interval_s, cfg.phase_s, duration_s)
    with np.errstate(all="ignore"):  # as in JAX: an overflow is an inf (a 1e300 m height), not a warning line
        lat, lon, *_ = motion.state_at(t)
        return t, np.rad2deg(gnss.elevation(gnss.constellation(cfg, np), t, lat, lon, motion.height_m, np))


def check(exp: Experiment, motion: Motion, source: str = "<config>"):
    """Refuse a config with a satellite below the elevation mask at some sample time (outages included).

    Raises a one-line ConfigError naming the key, e.g. 'SOURCE: beidou.satellites.2: satellite ...
    is at elevation ...' for the first such satellite.

    Parameters
    ----------
    exp : navbench.config.Experiment
    motion : navbench.physics.trajectory.Motion
    source : str
        The config's name in the message.

    Returns
    -------
    t : (N,), s
    elevation : (N, S), deg
        What it checked.
    """
    cfg = exp.beidou
    t, el = elevation_table(cfg, motion, exp.duration_s)
    below = el < cfg.elevation_mask_deg
    if below.any():
        i = int(np.argmax(below.any(axis=0)))
        k = int(np.argmax(below[:, i]))
        raise ConfigError(
            f"{source}: beidou.satellites.{i}: satellite {cfg.satellites[i].name!r} is at elevation "
            f"{el[k, i]:.2f} deg at t = {t[k]:g} s, below elevation_mask_deg ({cfg.elevation_mask_deg:g})"
        )
    return t, el
