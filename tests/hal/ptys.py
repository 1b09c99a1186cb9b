"""Pseudo-terminal pairs as serial ports: a scripted device on the master side, the driver on the slave side."""

from __future__ import annotations

import os
import threading
import time
import tty

import serial

from agritwin.hal.port import ReconnectingPort, ReconnectParams

READ_TIMEOUT_S = 0.02
FAST_RETRY = ReconnectParams(first_retry_s=0.02, max_retry_s=0.1)


class PtyDevice:
    """A device that can be unplugged (master closed) and plugged back in (a new pair, a new path)."""

    def __init__(self) -> None:
        self.master = -1
        self.slave = -1
        self.path = ""
        self.plug()

    def plug(self) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def unplug(self) -> None:
        os.close(self.master)
        os.close(self.slave)
        self.master = self.slave = -1

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            n = os.write(self.master, view)
            view = view[n:]

    def read_available(self, timeout_s: float = READ_TIMEOUT_S) -> bytes:
        import select

        ready, _, _ = select.select([self.master], [], [], timeout_s)
        return os.read(self.master, 4096) if ready else b""

    def opener(self):
        # Reads the current path at call time: after a re-plug the driver finds the new pair.
        def open_port():
            if self.master < 0:
                raise serial.SerialException(f"could not open port {self.path}: device unplugged")
            return serial.Serial(self.path, baudrate=115200, timeout=READ_TIMEOUT_S)

        return open_port

    def port(self) -> ReconnectingPort:
        return ReconnectingPort(self.opener(), name=f"pty {self.path}", params=FAST_RETRY)

    def close(self) -> None:
        if self.master >= 0:
            self.unplug()


def run_until(step, done, *, timeout_s: float) -> bool:
    """Call step() until done() or the deadline; returns whether done() became true."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        step()
        if done():
            return True
    return done()


def start_thread(target, *args) -> threading.Thread:
    t = threading.Thread(target=target, args=args, daemon=True)
    t.start()
    return t
