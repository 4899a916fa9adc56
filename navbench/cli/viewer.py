"""The Rerun viewer of `navbench view` (docs/logs.md): the Rerun CLI shipped with rerun-sdk on one
.rrd, its servers bound to 127.0.0.1 on free ports, with Rerun's analytics off; with --web it is
up once both its ports accept a connection."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from urllib.parse import quote

HOST = "127.0.0.1"
START_TIMEOUT_S = 30.0  # for --web's two ports to accept a connection
_LOG_PREFIX = re.compile(r"^\S+\s+(?:ERROR|WARN)\s+\S+:\s*")  # Rerun's log lines: time, level, target
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def rerun_executable() -> str:
    """The Rerun CLI binary shipped with rerun-sdk (`python -m rerun_cli` loses its exit code)."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    return shutil.which("rerun") or "rerun"


class ViewerError(Exception):
    """The viewer did not come up; the message is one line."""


def no_display() -> bool:
    """Linux without an X11 or Wayland display, where the native viewer cannot open a window."""
    return sys.platform.startswith("linux") and not any(
        os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")
    )


def free_ports(n: int, taken: set[int] = frozenset()) -> list[int]:
    """n distinct ports that the OS has free on 127.0.0.1, none of them in taken."""
    socks, ports = [], []
    try:
        while len(ports) < n:  # the sockets stay bound until all n are chosen: no port twice
            s = socket.socket()
            socks.append(s)
            s.bind((HOST, 0))
            if s.getsockname()[1] not in taken:
                ports.append(s.getsockname()[1])
    finally:
        for s in socks:
            s.close()
    return ports


def in_use(port: int) -> bool:
    """Whether a server could not listen on 127.0.0.1:port (Rerun, given a taken web viewer port,
    hung at exit in 3 of 8 tries instead of exiting)."""
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((HOST, port))
            return False
        except OSError:
            return True


def ports(web: bool, port: int | None, grpc_port: int | None) -> tuple[int, int]:
    """The web viewer's port (unused without web) and the gRPC port: those given, checked, the
    others free ones; ValueError (one line) for a bad or taken port, or no display without web."""
    given = {"--port": port, "--grpc-port": grpc_port}
    for name, value in given.items():
        if value is not None and not 0 < value < 65536:
            raise ValueError(f"{name}: must be 1-65535, got {value}")
    if web and port is not None and port == grpc_port:
        raise ValueError(f"--port and --grpc-port: must differ, both are {port}")
    for name, value in given.items():
        if value is not None and (web or name == "--grpc-port") and in_use(value):
            raise ValueError(f"{name} {value}: in use on {HOST} (leave {name} out for a free port)")
    if not web and no_display():
        raise ValueError(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset) for the viewer's window: "
            "use navbench view RUN --web and open its address in a browser"
        )
    free = iter(free_ports(2, {port, grpc_port} - {None}))
    return port or next(free), grpc_port or next(free)


def command(rrd: Path, web: bool, port: int, grpc_port: int) -> list[str]:
    """The Rerun CLI command: the viewer's gRPC server on grpc_port; with web, the web viewer's
    HTTP server on port instead of a window (the gRPC server then serves it the recording)."""
    cmd = [rerun_executable(), "--bind", HOST, "--port", str(grpc_port)]
    if web:
        cmd += ["--serve-web", "--web-viewer-port", str(port)]
    return cmd + [str(rrd)]


def environment(config_dir: Path | None = None) -> dict[str, str]:
    """This process's environment with Rerun's analytics off: CI set (re_analytics starts no
    pipeline on CI) and FORCE_RERUN_ANALYTICS unset; config_dir (--web) as XDG_CONFIG_HOME, its
    rerun/analytics.json disabled, which the web viewer's page follows (`rerun analytics
    disable` writes it there, not in the user's own config)."""
    env = {k: v for k, v in os.environ.items() if k != "FORCE_RERUN_ANALYTICS"}
    env["CI"] = "1"
    if config_dir is not None:
        env["XDG_CONFIG_HOME"] = str(config_dir)
    return env


def url(port: int, grpc_port: int) -> str:
    """The web viewer's address, with the recording's gRPC source in its url parameter."""
    return f"http://{HOST}:{port}/?url={quote(f'rerun+http://{HOST}:{grpc_port}/proxy', safe='')}"


class _Relay(threading.Thread):
    """The viewer's stderr: kept until it is up (a cause if it exits before), then copied to ours."""

    def __init__(self, stream):
        super().__init__(daemon=True)
        self.stream, self.lines, self.live, self.lock = stream, [], False, threading.Lock()

    def run(self):
        for line in self.stream:
            with self.lock:
                if self.live:
                    sys.stderr.write(line)
                else:
                    self.lines.append(line)

    def go_live(self):
        with self.lock:
            sys.stderr.write("".join(self.lines))
            sys.stderr.flush()
            self.live = True

    def cause(self) -> str:
        """The last error or warning the viewer printed (else its last line), without colours,
        time stamp and log target."""
        self.join(timeout=5)
        lines = [line.strip() for line in (_ANSI.sub("", line) for line in self.lines) if line.strip()]
        errors = [line for line in lines if _LOG_PREFIX.match(line) or line.lower().startswith("error")]
        cause = (errors or lines or ["no output"])[-1]
        return _LOG_PREFIX.sub("", cause).removeprefix("Error: ")


def _accepts(port: int) -> bool:
    try:
        socket.create_connection((HOST, port), timeout=0.5).close()
        return True
    except OSError:
        return False


def _wait_up(proc: subprocess.Popen, relay: _Relay, pair: tuple[int, int], timeout_s: float) -> None:
    t0 = time.monotonic()
    while not all(_accepts(p) for p in pair):
        if proc.poll() is not None:
            raise ViewerError(f"the Rerun viewer exited (status {proc.returncode}) before it was up: {relay.cause()}")
        if time.monotonic() - t0 > timeout_s:
            raise ViewerError(
                f"the Rerun viewer did not accept connections on {HOST} ports "
                f"{pair[0]} and {pair[1]} within {timeout_s:g} s"
            )
        time.sleep(0.05)
    relay.go_live()


def _analytics_off(env: dict[str, str]) -> None:
    """`rerun analytics disable` in env's XDG_CONFIG_HOME."""
    done = subprocess.run(
        [rerun_executable(), "analytics", "disable"], env=env, capture_output=True, text=True, timeout=60
    )
    if done.returncode != 0:
        said = (done.stderr or done.stdout).strip().splitlines() or ["no output"]
        raise ViewerError(f"rerun analytics disable exited with status {done.returncode}: {said[-1]}")


@contextlib.contextmanager
def running(rrd: Path, web: bool, port: int, grpc_port: int, timeout_s: float = START_TIMEOUT_S):
    """The viewer process (with web: once up, else ViewerError); killed if still running on the
    way out (an error, Ctrl-C, SIGTERM)."""
    with tempfile.TemporaryDirectory(prefix="navbench-rerun-") as tmp:
        env = environment(Path(tmp) if web else None)
        try:
            if web:
                _analytics_off(env)
            proc = subprocess.Popen(
                command(rrd, web, port, grpc_port), env=env, stderr=subprocess.PIPE if web else None, text=True
            )
        except OSError as exc:
            raise ViewerError(f"cannot start the Rerun CLI ({rerun_executable()}): {exc.strerror or exc}") from None
        except subprocess.TimeoutExpired:
            raise ViewerError("rerun analytics disable did not finish within 60 s") from None
        relay = _Relay(proc.stderr) if web else None
        try:
            if relay:
                relay.start()
                _wait_up(proc, relay, (port, grpc_port), timeout_s)
            yield proc
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
            if relay:
                relay.join(timeout=1)  # its last lines
