"""Compile navbench's C++ kernels into a shared library, once per source, compiler, jaxlib and CPU.

The library lands in a cache folder (`NAVBENCH_NATIVE_CACHE`, else `$XDG_CACHE_HOME/navbench/native`,
else `~/.cache/navbench/native`) under a name hashed from the source, the compiler's version, the
flags, jaxlib's version and the CPU's feature flags, so an edit or an upgrade rebuilds it, and
concurrent processes (dask workers) share one build: each compiles to its own temporary name and
renames it into place.
`make setup` builds it (`python -m navbench.native.build`); a process that finds none builds it
at first use. Without a compiler (`CXX`, else g++ or c++) it returns None with the reason.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SOURCE = Path(__file__).with_name("ckf_time_update.cc")
FLAGS = ("-O3", "-march=native", "-std=c++17", "-shared", "-fPIC")
COMPILE_TIMEOUT_S = 300


def cache_dir() -> Path:
    """Where the built libraries are kept."""
    if os.environ.get("NAVBENCH_NATIVE_CACHE"):
        return Path(os.environ["NAVBENCH_NATIVE_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "navbench" / "native"


def compiler() -> str | None:
    """The C++ compiler: `CXX` if set (None where it is not found), else g++ or c++ on PATH."""
    if os.environ.get("CXX"):
        return shutil.which(os.environ["CXX"])
    return shutil.which("g++") or shutil.which("c++")


def _cpu_flags() -> str:
    """The CPU's feature flags (-march=native compiles for them): a cache shared by two machines keeps two."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            return next((ln for ln in fh if ln.startswith(("flags", "Features"))), "")
    except OSError:
        return platform.machine()


def _key(cxx: str) -> str:
    version = subprocess.run([cxx, "--version"], capture_output=True, text=True, timeout=60).stdout
    parts = (SOURCE.read_bytes(), version, " ".join(FLAGS), importlib.metadata.version("jaxlib"), _cpu_flags())
    return hashlib.sha256(b"\0".join(p if isinstance(p, bytes) else p.encode() for p in parts)).hexdigest()[:16]


def library() -> tuple[Path | None, str]:
    """The built library, compiled now if it is not in the cache: (path, "") or (None, why not)."""
    cxx = compiler()
    if cxx is None:
        return None, f"no C++ compiler ({os.environ.get('CXX') or 'g++ or c++'}) on PATH"
    try:
        target = cache_dir() / f"libnavbench_{SOURCE.stem}_{_key(cxx)}.so"
        if target.exists():
            return target, ""
        import jax.ffi

        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            built = Path(tmp) / target.name
            cmd = [cxx, *FLAGS, f"-I{jax.ffi.include_dir()}", str(SOURCE), "-o", str(built)]
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S)
            if proc.returncode != 0:
                first = next((ln for ln in proc.stderr.splitlines() if "error" in ln), proc.stderr.strip()[:200])
                return None, f"{Path(cxx).name} failed on {SOURCE.name}: {first}"
            os.replace(built, target)
        return target, ""
    except (OSError, subprocess.SubprocessError) as exc:
        return None, f"cannot build {SOURCE.name}: {exc}"


def main() -> int:
    """`python -m navbench.native.build`: build the library (make setup); a one-line note without one."""
    path, why = library()
    print(f"navbench native kernels: {path}" if path else f"note: {why}: the JAX path is used", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
