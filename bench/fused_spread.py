"""Issue 14 item 2, measured: the paper run with the CKF time update's 34-point spread (Heun's
transition of eq. 16 at every cubature point, sigma.spread) as one hand-written XLA FFI kernel
(bench/fused_spread.cc, built here with g++ against jaxlib's FFI headers) against the JAX loop:
the fused loop's median time after compile, and how far the positions move (the kernel orders
the floating-point operations differently). Not used by navbench, which keeps the JAX spread
until a tolerance for such changes is decided (docs/performance.md).
`python -m bench.fused_spread [duration_s]` (make bench: its table "Fused time-update spread"); needs g++.
"""

from __future__ import annotations

import contextlib
import ctypes
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from bench.timing import median_time
from navbench.filters import sigma
from navbench.fusion import loop, runner
from navbench.models import error_state as es
from navbench.physics import earth
from navbench.physics.trajectory import Motion
from navbench.pipeline import batch_file
from navbench.sensors import simulation

HERE = Path(__file__).resolve().parent
TABLE2 = HERE.parent / "configs" / "paper" / "table2.yaml"
R_EARTH_M = 6.4e6


def _build(tmp: Path) -> None:
    lib = tmp / "libfused_spread.so"
    subprocess.run(
        [
            "g++",
            "-O3",
            "-march=native",
            "-std=c++17",
            "-shared",
            "-fPIC",
            "-w",
            f"-I{jax.ffi.include_dir()}",
            str(HERE / "fused_spread.cc"),
            "-o",
            str(lib),
        ],
        check=True,
    )
    jax.ffi.register_ffi_target(
        "fused_spread", jax.ffi.pycapsule(ctypes.cdll.LoadLibrary(str(lib)).CkfSpread), platform="cpu"
    )


def _nominal(n: es.Nominal):
    return jnp.concatenate([jnp.stack([n.lat, n.lon, n.h]), n.v, n.c_bn.reshape(-1), n.f_n])


def _fused(jax_spread):
    def spread(g, x, S, rule, *args):
        if g is not es.transition or rule.wm.shape[0] != 2 * x.shape[0]:
            return jax_spread(g, x, S, rule, *args)
        nom0, nom1, p, dt = args
        par = jnp.stack(
            [
                jnp.asarray(v, jnp.float64)
                for v in (
                    p.clock_tau_s,
                    p.dvl_velocity_tau_s,
                    p.dvl_angle_tau_s,
                    dt,
                    rule.c,
                    earth.A_M,
                    earth.E2,
                    earth.OMEGA_IE_RADPS,
                )
            ]
        )
        Y = jax.ffi.ffi_call("fused_spread", jax.ShapeDtypeStruct((x.shape[0], 2 * x.shape[0]), jnp.float64))(
            x, S, _nominal(nom0), _nominal(nom1), par
        )
        y = Y @ rule.wm
        return y, rule.c * jnp.hstack([S, -S]), Y - y[:, None]

    return spread


@contextlib.contextmanager
def fused_spread():
    jax_spread = sigma.spread
    sigma.spread = _fused(jax_spread)
    jax.clear_caches()  # the jitted loop was traced with the JAX spread
    try:
        yield
    finally:
        sigma.spread = jax_spread
        jax.clear_caches()


def run(duration_s: float = 10_800.0) -> list[dict]:
    if shutil.which("g++") is None:
        return [{"benchmark": "paper run fusion loop, fused FFI spread", "note": "not measured: no g++ here"}]
    exp = batch_file.rows(TABLE2)[2].model_copy(update={"duration_s": duration_s})  # SINS/BD/DVL, CKF
    motion = Motion(exp.trajectory)
    st, num, carry0, inputs = runner.prepare(exp, motion, simulation.streams(exp, motion, 0))
    fused = lambda: jax.block_until_ready(loop.run(st, num, carry0, inputs))  # noqa: E731
    rows, tracks = [], {}
    with tempfile.TemporaryDirectory(prefix="navbench-fused-") as tmp:
        _build(Path(tmp))
        for name, ctx in (("JAX spread (navbench)", contextlib.nullcontext), ("fused FFI spread", fused_spread)):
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

    print_table("Fused time-update spread (one core)", run(float(sys.argv[1]) if len(sys.argv) > 1 else 10_800.0))
