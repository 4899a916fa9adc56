"""The CKF time update of eq. (16) as one native kernel (ckf_time_update.cc) on the CPU.

XLA runs the JAX time update (sigma.predict over es.transition: 34 points through two evaluations
of eq. 16, their moments, the Cholesky factor of P + Q) as a few hundred small kernels, with each
angle's sine computed several times over (docs/performance.md); the C++ kernel does it in one
call. It orders the floating-point operations differently, so its runs agree with the JAX path's
within the numbers policy's tolerance, not bit for bit. `install()` registers it in
sigma.TIME_UPDATES where the library builds (navbench.native.build) and JAX runs on the CPU, and
`NAVBENCH_TIME_UPDATE=jax` is not set; otherwise the JAX path runs, with a one-line note on stderr
where the library was wanted but could not be built; what `install()` returns is metrics.json's
provenance.time_update.
"""

from __future__ import annotations

import ctypes
import functools
import os
import sys

import jax
import jax.numpy as jnp

from navbench.filters import sigma
from navbench.models import error_state as es
from navbench.native import build
from navbench.physics import earth

TARGET = "navbench_ckf_time_update"
ENV = "NAVBENCH_TIME_UPDATE"  # "jax": the JAX path even where the kernel builds


def _nominal(n: es.Nominal) -> jax.Array:
    return jnp.concatenate([jnp.stack([n.lat, n.lon, n.h]), n.v, n.c_bn.reshape(-1), n.f_n])


def time_update(x, S, rule: sigma.Rule, Q, nom0: es.Nominal, nom1: es.Nominal, p: es.Params, dt):
    """sigma.predict's moments and factor of es.transition over the 2n points, by the kernel.

    Parameters
    ----------
    x : (17,)
    S : (17, 17)
        P = S S^T.
    rule : Rule
        Of 2n points (no centre).
    Q : (17, 17), state units squared
    nom0, nom1, p, dt
        es.transition's arguments after x: the SINS solution at the step's ends, Params, the step (s).

    Returns
    -------
    x : (17,)
        The points' weighted mean.
    S : (17, 17)
        cholesky(symmetrize(P + Q)), NaN where it is not positive definite.
    """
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
    shapes = (jax.ShapeDtypeStruct((es.N,), jnp.float64), jax.ShapeDtypeStruct((es.N, es.N), jnp.float64))
    call = jax.ffi.ffi_call(TARGET, shapes, vmap_method="broadcast_all")
    return call(x, S, _nominal(nom0), _nominal(nom1), par, Q, rule.wm, rule.wc)


@functools.cache
def install() -> str:
    """Register the kernel for es.transition where it can run, once per process: "native" or "jax"."""
    if os.environ.get(ENV, "").lower() == "jax" or jax.default_backend() != "cpu":
        return "jax"
    try:
        from jax import ffi
    except ImportError:
        lib, why = None, f"JAX {jax.__version__} has no jax.ffi (0.4.38 or later has)"
    else:
        lib, why = build.library()
    if lib is None:
        print(f"navbench: {why}: the CKF time update runs on the slower JAX path", file=sys.stderr)
        return "jax"
    ffi.register_ffi_target(TARGET, ffi.pycapsule(ctypes.cdll.LoadLibrary(str(lib)).CkfTimeUpdate), platform="cpu")
    sigma.TIME_UPDATES[es.transition] = time_update
    return "native"
