"""Stopping a run on a signal without losing it.

Before a run loop starts, the first SIGINT or SIGTERM raises KeyboardInterrupt in the main thread (a run being set
up stops at once). A loop that asks `should_stop()` every step turns that off from its first call: from then on a
signal is only noted and the loop ends at its next step. An exception raised from a signal handler lands wherever the
interpreter is, and inside a C extension's callback (numba unpickling a cached kernel, say) it comes out as a
SystemError with a traceback instead of a clean stop. Once the run is winding down (`shielded`), and for every
further signal, the handler only notes it: a second Ctrl-C while the results are being written must not cut the
writing short.
"""

from __future__ import annotations

import signal
import sys
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass
class StopSignals:
    received: int = 0
    shielded: bool = False
    first_signal: int = 0
    polled: bool = False

    @property
    def exit_status(self) -> int:
        """The shell's convention for a process ended by a signal: 128 + its number (130 for Ctrl-C)."""
        return 128 + self.first_signal if self.first_signal else 0

    @property
    def stopped(self) -> bool:
        return self.received > 0

    def _handle(self, signum, frame) -> None:
        self.received += 1
        self.first_signal = self.first_signal or int(signum)
        if self.received == 1 and not (self.shielded or self.polled):
            raise KeyboardInterrupt
        print(f"agritwin: {signal.Signals(signum).name} again: still writing the results, please wait",
              file=sys.stderr, flush=True)

    def should_stop(self) -> bool:
        """For a loop that calls this every step; from the first call on a signal no longer raises, it is only noted."""
        self.polled = True
        return self.received > 0

    def wind_down(self) -> None:
        """From here on a signal no longer interrupts (the run is being torn down and its results put together)."""
        self.shielded = True

    @contextmanager
    def shield(self):
        """From here on a signal no longer interrupts (the results are being put together and written)."""
        self.wind_down()
        yield self


@contextmanager
def stop_signals():
    """Install the handlers for SIGINT and SIGTERM for the duration of a run; restore the old ones after."""
    state = StopSignals()
    kinds = (signal.SIGINT, signal.SIGTERM)
    old = {k: signal.getsignal(k) for k in kinds}
    for k in kinds:
        signal.signal(k, state._handle)
    try:
        yield state
    finally:
        for k in kinds:
            signal.signal(k, old[k])
