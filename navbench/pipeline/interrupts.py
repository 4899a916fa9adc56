"""SIGINT and SIGTERM during the command line's long commands (issue 23 item 6).

Within `handled()` the first of them raises KeyboardInterrupt and later ones are only recorded,
so that a second Ctrl-C cannot cut short the stop the first began (the cluster closed, the line
of runs on disk printed). CPython would swallow a KeyboardInterrupt raised inside a
garbage-collection callback (JAX has one) or a __del__, with a traceback on stderr ("Exception
ignored in ..."), and the batch would go on: there the signal is only recorded, and the next
signal raises it, or `check()`, which the batch calls between its steps.
"""

from __future__ import annotations

import gc
import signal
from contextlib import contextmanager

_received: list[int] = []  # the signals of the latest handled(), in order
_raised: list[bool] = []  # whether their KeyboardInterrupt has been raised


@contextmanager
def handled():
    """SIGINT and SIGTERM handled as above within the block; the earlier handlers after it."""
    _received.clear()
    _raised.clear()
    previous = {s: signal.signal(s, _handle) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _handle(signum, frame) -> None:
    _received.append(signum)
    if _raised or _in_finaliser(frame):
        return
    _raised.append(True)
    raise KeyboardInterrupt


def _in_finaliser(frame) -> bool:
    """Whether `frame` runs inside a garbage-collection callback or a __del__, where CPython prints
    and drops an exception instead of raising it."""
    callbacks = {getattr(cb, "__code__", None) for cb in gc.callbacks}
    while frame is not None:
        if frame.f_code in callbacks or frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def check() -> None:
    """Raise KeyboardInterrupt if a signal came within `handled()` (its own raise may have been
    put off or swallowed)."""
    if _received:
        _raised.append(True)
        raise KeyboardInterrupt


def received() -> bool:
    """Whether a SIGINT or SIGTERM came within the latest `handled()`."""
    return bool(_received)


def exit_code() -> int:
    """The exit status of an interrupted command: 143 if its first signal was SIGTERM, else 130."""
    return 143 if _received[:1] == [signal.SIGTERM] else 130
