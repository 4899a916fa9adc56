"""navbench.pipeline.interrupts (issue 23 item 6): the first SIGINT / SIGTERM raises KeyboardInterrupt,
later ones wait for the stop it began, and one that lands in a garbage-collection callback (where
CPython would print and drop the exception, and the batch go on) is kept for `check()`. The
command-line test of interrupts at random moments is in test_faults.py."""

import gc
import os
import signal
import sys

import pytest

from navbench.pipeline import interrupts


def _signal_self(signum) -> None:
    os.kill(os.getpid(), signum)
    for _ in range(10_000):  # Python lines, on which the handler runs
        pass


@pytest.mark.parametrize("signum,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["sigint", "sigterm"])
def test_the_first_signal_raises_and_later_ones_wait(signum, code):
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with interrupts.handled():
        assert not interrupts.received()
        with pytest.raises(KeyboardInterrupt):
            _signal_self(signum)
        _signal_self(signal.SIGINT)  # the stop is under way: recorded, not raised
        _signal_self(signal.SIGTERM)
        assert interrupts.received() and interrupts.exit_code() == code
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.parametrize("finaliser_seen", [True, False], ids=["kept", "without-the-check"])
def test_a_signal_in_a_gc_callback_is_kept_for_check(monkeypatch, finaliser_seen):
    dropped = []
    monkeypatch.setattr(sys, "unraisablehook", dropped.append)
    if not finaliser_seen:  # the check of the frame removed: CPython drops the interrupt
        monkeypatch.setattr(interrupts, "_in_finaliser", lambda frame: False)

    def callback(phase, info):
        if phase == "start":
            _signal_self(signal.SIGINT)

    with interrupts.handled():
        gc.callbacks.append(callback)
        try:
            gc.collect()
        finally:
            gc.callbacks.remove(callback)
        assert interrupts.received()
        if finaliser_seen:
            assert dropped == []
            with pytest.raises(KeyboardInterrupt):
                interrupts.check()
        else:
            assert [type(d.exc_value) for d in dropped] == [KeyboardInterrupt]
