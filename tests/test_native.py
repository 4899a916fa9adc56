"""The native CKF time update (navbench.native): the kernel against the JAX path it replaces, its
batching rule, its refusal of a covariance that is not positive definite, the one-line fallback
without a compiler, the rebuild of an edited source, and the golden numbers on either path."""

import os
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from navbench.filters import ckf, sigma
from navbench.filters.state import sqrt_init
from navbench.models import error_state as es
from navbench.native import build, time_update
from navbench.scoring import golden
from test_golden import GOLDEN, _scored

ROOT = Path(__file__).resolve().parents[1]
NATIVE = pytest.mark.skipif(build.compiler() is None, reason="no C++ compiler: the JAX path is all there is")
SIGMA = np.array([3e-6, 3e-6, 0.5, 0.5, 0.02, 0.02, 0.1, 1e-3, 1e-3, 5e-7, 5e-7, 5e-7, 30.0, 0.1, 0.05, 2e-3, 1e-4])
PARAMS = es.Params(3600.0, 600.0, 600.0)


def _nominal(rng, lat):
    c_bn = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    return es.Nominal(
        jnp.float64(lat),
        jnp.float64(2.0),
        jnp.float64(3.0),
        jnp.asarray(rng.normal(size=3) * 5.0),
        jnp.asarray(c_bn),
        jnp.asarray([0.1, -0.2, 9.8]) + rng.normal(size=3),
    )


def _runs(count, seed=0):
    """States with strongly correlated covariances at the error model's scales, and their nominals."""
    rng = np.random.default_rng(seed)
    runs = []
    for k in range(count):
        a = rng.normal(size=(17, 17)) * 0.5 + np.eye(17)
        cov = a @ a.T * np.outer(SIGMA, SIGMA)
        state = sqrt_init(jnp.asarray(rng.normal(size=17) * SIGMA), jnp.asarray(cov))
        runs.append((state, _nominal(rng, 0.4 + 0.1 * k), _nominal(rng, 0.4 + 0.1 * k)))
    return runs


Q = jnp.diag(jnp.asarray(SIGMA**2 * 1e-3))


def _jax_path(state, nom0, nom1, q=Q):
    x, cov, _ = sigma.moments(es.transition, state.x, state.S, ckf.rule(es.N), nom0, nom1, PARAMS, 0.1)
    return x, jnp.linalg.cholesky(sigma.symmetrize(cov + q))


def _kernel(state, nom0, nom1, q=Q):
    return time_update.time_update(state.x, state.S, ckf.rule(es.N), q, nom0, nom1, PARAMS, 0.1)


@NATIVE
def test_the_kernel_is_the_jax_time_update_to_rounding():
    assert time_update.install() == "native"
    for state, nom0, nom1 in _runs(4):
        x, s = jax.jit(_kernel)(state, nom0, nom1)
        x_ref, s_ref = jax.jit(_jax_path)(state, nom0, nom1)
        assert np.max(np.abs(x - x_ref) / SIGMA) < 1e-12
        assert np.max(np.abs(s - s_ref) / SIGMA[:, None]) < 1e-12
        assert np.allclose(np.triu(np.asarray(s), 1), 0.0, atol=0.0)  # a lower factor, as the JAX path's


@NATIVE
def test_a_batch_gives_each_run_its_single_numbers_bit_for_bit():
    assert time_update.install() == "native"
    runs = _runs(3, seed=1)
    step = jax.jit(lambda s, a, b: ckf.predict(s, es.transition, Q, a, b, PARAMS, 0.1))
    batched = jax.jit(jax.vmap(step))(*jax.tree.map(lambda *a: jnp.stack(a), *runs))
    for k, run in enumerate(runs):
        single = step(*run)
        assert np.array_equal(batched.x[k], single.x) and np.array_equal(batched.S[k], single.S)


@NATIVE
def test_a_covariance_that_is_not_positive_definite_is_refused_as_on_the_jax_path():
    assert time_update.install() == "native"
    state, nom0, nom1 = _runs(1, seed=2)[0]
    out = ckf.predict(state, es.transition, -1e6 * jnp.eye(es.N), nom0, nom1, PARAMS, 0.1)
    assert not bool(out.ok) and int(out.fail_step) == 0
    assert np.array_equal(out.x, state.x) and np.array_equal(out.S, state.S)  # frozen at the last good state
    assert np.all(np.isnan(_kernel(state, nom0, nom1, -1e6 * jnp.eye(es.N))[1]))


def _install_in(env_changes: dict, tmp_path: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in (time_update.ENV, "CXX")}
    env.update({"NAVBENCH_NATIVE_CACHE": str(tmp_path / "cache"), **env_changes})
    code = "from navbench.native import time_update; print(time_update.install())"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)


@pytest.mark.parametrize(
    "change, words",
    [
        ({"CXX": "/nonexistent/c++"}, ["no C++ compiler", "/nonexistent/c++", "JAX path"]),
        ({"CXX": "false"}, ["false failed on ckf_time_update.cc", "JAX path"]),
        ({time_update.ENV: "jax"}, []),
    ],
    ids=["no compiler", "a compiler that fails", "the JAX path asked for"],
)
def test_where_the_kernel_cannot_be_had_the_jax_path_runs_after_one_line(change, words, tmp_path):
    proc = _install_in(change, tmp_path)
    assert proc.returncode == 0 and proc.stdout.strip() == "jax", proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == (1 if words else 0) and all(w in proc.stderr for w in words), proc.stderr
    assert not list((tmp_path / "cache").glob("*.so"))


def test_an_edited_kernel_another_jaxlib_or_another_cpu_gets_its_own_library(tmp_path, monkeypatch):
    cxx = build.compiler() or "/bin/sh"
    source = tmp_path / build.SOURCE.name
    source.write_text(build.SOURCE.read_text())
    monkeypatch.setattr(build, "SOURCE", source)
    first = build._key(cxx)
    source.write_text(build.SOURCE.read_text() + "// an edit\n")
    edited = build._key(cxx)
    monkeypatch.setattr(build.importlib.metadata, "version", lambda dist: "0.0.1")
    upgraded = build._key(cxx)
    monkeypatch.setattr(build, "_cpu_flags", lambda: "flags : fpu sse2")
    assert len({first, edited, upgraded, build._key(cxx)}) == 4


def test_the_library_is_kept_where_the_environment_says(tmp_path, monkeypatch):
    monkeypatch.setenv("NAVBENCH_NATIVE_CACHE", str(tmp_path / "a"))
    assert build.cache_dir() == tmp_path / "a"
    monkeypatch.delenv("NAVBENCH_NATIVE_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert build.cache_dir() == tmp_path / "xdg" / "navbench" / "native"


@NATIVE
def test_the_jax_path_keeps_the_golden_numbers_too(monkeypatch):
    """The golden numbers hold on the path accelerators and machines without a compiler run."""
    assert time_update.install() == "native"
    monkeypatch.delitem(sigma.TIME_UPDATES, es.transition)
    jax.clear_caches()  # the loop was traced with the kernel
    try:
        runs = _scored("ckf")
    finally:
        jax.clear_caches()
    want = {k: v for k, v in golden.loads(GOLDEN.read_text()).items() if k.startswith("ckf/")}
    d = golden.distance(runs, want)
    assert d.within(golden.TRANSIENT_TOLERANCE_M), d.summary(golden.TRANSIENT_TOLERANCE_M)
