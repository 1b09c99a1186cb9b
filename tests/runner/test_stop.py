"""The stop handler: raises before a loop polls it, only notes a signal once a loop does (a KeyboardInterrupt raised
inside a C extension's callback comes out as a SystemError with a traceback, the CI failure of 2026-12-18)."""

import os
import signal
import sys

import pytest

from agritwin.commands.run import _caused_by_interrupt
from agritwin.runner.stop import stop_signals

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


def test_before_polling_the_first_signal_interrupts():
    with stop_signals() as s:
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)  # Python runs the handler before the next bytecode
        assert s.stopped and s.exit_status == 130


def test_once_polled_a_signal_is_only_noted_and_the_loop_sees_it():
    steps = 0
    with stop_signals() as s:
        while not s.should_stop():
            steps += 1
            if steps == 3:
                os.kill(os.getpid(), signal.SIGTERM)
            assert steps < 10_000, "the loop never saw the signal"
    assert s.exit_status == 128 + signal.SIGTERM and s.received == 1


def test_an_interrupt_wrapped_by_an_extension_is_recognised():
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as k:
            raise SystemError("returned a result with an exception set") from k
    except SystemError as e:
        assert _caused_by_interrupt(e)
    assert not _caused_by_interrupt(ValueError("bad row"))
