"""The paper run's fusion loop (CKF, SINS/BD/DVL) on the two CKF time updates: the JAX path
(sigma.predict: moments over the 34 points, Cholesky) and the native kernel (navbench.native,
what navbench runs where it builds): the medians after compile, the ratio, and how far the
positions move (the kernel orders the floating-point operations differently).
`python -m bench.time_update [duration_s]` (make bench: its table "CKF time update").
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import jax
import numpy as np

from bench.timing import median_time
from navbench.filters import sigma
from navbench.fusion import loop, runner
from navbench.models import error_state as es
from navbench.native import time_update
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file
from navbench.sensors import simulation

TABLE2 = Path(__file__).resolve().parents[1] / "configs" / "paper" / "table2.yaml"
R_EARTH_M = 6.4e6


@contextlib.contextmanager
def jax_path():
    """The JAX time update for the loops traced inside (the kernel's registration set aside)."""
    kernel = sigma.TIME_UPDATES.pop(es.transition, None)
    jax.clear_caches()
    try:
        yield
    finally:
        if kernel is not None:
            sigma.TIME_UPDATES[es.transition] = kernel
        jax.clear_caches()


def run(duration_s: float = 10_800.0) -> list[dict]:
    if time_update.install() != "native":
        return [{"benchmark": "paper run fusion loop, native time update", "note": "not measured: no kernel here"}]
    exp = batch_file.rows(TABLE2)[2].model_copy(update={"duration_s": duration_s})  # SINS/BD/DVL, CKF
    motion = Motion(exp.trajectory)
    st, num, carry0, inputs = runner.prepare(exp, motion, simulation.streams(exp, motion, 0))
    fused = lambda: jax.block_until_ready(loop.run(st, num, carry0, inputs))  # noqa: E731
    rows, tracks = [], {}
    for name, ctx in (("JAX time update", jax_path), ("native time update (navbench)", contextlib.nullcontext)):
        with ctx():
            tracks[name] = np.stack([np.asarray(a) for a in fused()[1]])
            rows.append(
                {
                    "benchmark": f"paper run fusion loop, {duration_s:,.0f} s, {name}",
                    "median_s": median_time(fused, repeat=3),
                }
            )
    a, b = tracks.values()
    rows[-1]["note"] = (
        f"{rows[1]['median_s'] / rows[0]['median_s']:.2f}x; positions differ by up to "
        f"{np.abs(a - b).max() * R_EARTH_M:.1e} m"
    )
    return rows


if __name__ == "__main__":
    import os

    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    from bench.__main__ import print_table

    print_table("CKF time update (one core)", run(float(sys.argv[1]) if len(sys.argv) > 1 else 10_800.0))
