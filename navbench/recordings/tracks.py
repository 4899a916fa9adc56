"""The truth a run simulates its sensors along: the paper's Table 1 trajectory (trajectory.Motion),
or a recorded track (trajectory.Track), the reference.csv of the recording folder that
`trajectory.recording` names (issue 21 item 7; docs/recordings.md). Reading that file is the
pipeline's part (the science has no I/O); the simulator takes the motion made here.
"""

from __future__ import annotations

import numpy as np

from navbench.config import ConfigError, Experiment
from navbench.config.base import MAX_ABS_LAT_DEG, MAX_SPEED_MPS
from navbench.physics.trajectory import Motion, PolarTrack, Track
from navbench.recordings import recording
from navbench.recordings.recording_csv import fail

AT_REST_MPS = 0.05  # the largest speed of a track over an alignment stage, which needs the ship moored


def motion(exp: Experiment, xp=None, source: str = "<config>"):
    """The run's truth: Motion(exp.trajectory) or the Track of trajectory.recording, in xp
    (jax.numpy by default; numpy for the checks that run without JAX); a track reaching the
    poles' bound is a one-line ConfigError naming `source` (or the reference.csv)."""
    kw = {} if xp is None else {"xp": xp}
    if exp.trajectory.recording is None:
        try:
            return Motion(exp.trajectory, **kw)
        except PolarTrack as exc:
            raise ConfigError(f"{source}: trajectory.segments: {exc}") from None
    rec = recording.read(exp.trajectory.recording)
    t, lat, lon, h, v_n, euler = recording.reference(
        rec, exp.duration_s, "trajectory.recording: the track is the recording's reference"
    )
    _check(rec.folder / f"{recording.REFERENCE}.csv", exp, t, lat, v_n, euler)
    return Track(t, lat, lon, h, v_n, euler, **kw)


def _check(path, exp: Experiment, t, lat, v_n, euler) -> None:
    """A one-line ConfigError naming the file for a track the simulator cannot follow: off the
    poles' bound, faster than a surface vehicle, pitched to +-90 deg (the Euler angles are
    singular), or under way during the configured alignment."""
    run = t <= exp.duration_s + 1e-9
    speed = np.hypot(v_n[:, 0], v_n[:, 1])
    checks = [
        (
            np.abs(np.rad2deg(lat)) >= MAX_ABS_LAT_DEG,
            "lat_rad",
            f"the latitude reaches {MAX_ABS_LAT_DEG:g} deg (the navigation frame is singular at the poles)",
        ),
        (speed > MAX_SPEED_MPS, "vE_mps", f"the speed exceeds {MAX_SPEED_MPS:g} m/s (a surface vehicle)"),
        (
            np.abs(np.rad2deg(euler[:, 0])) >= 89.0,
            "pitch_rad",
            "the pitch reaches 89 deg (the Euler angles are singular at 90 deg)",
        ),
    ]
    if exp.alignment.kind != "none":
        checks.append(
            (
                speed * (t <= exp.alignment.duration_s) > AT_REST_MPS,
                "vE_mps",
                f"the track moves faster than {AT_REST_MPS:g} m/s within alignment.duration_s "
                f"({exp.alignment.duration_s:g} s), which needs the ship at rest",
            )
        )
    for bad, name, why in checks:
        if (bad & run).any():
            k = int(np.argmax(bad & run))
            fail(path, name, k + 1, f"at t = {t[k]:g} s {why} (trajectory.recording)")
