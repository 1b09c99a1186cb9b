import pytest

from agritwin.errors import DeviceError
from agritwin.hal.port import ReconnectingPort, ReconnectParams


class FlakyDevice:
    """Reads fail after `good_reads` reads, as a yanked USB adapter's do."""

    def __init__(self, good_reads: int) -> None:
        self.left = good_reads
        self.in_waiting = 3

    def read(self, n):
        if self.left <= 0:
            raise OSError(5, "Input/output error")
        self.left -= 1
        return b"abc"[:n]

    def write(self, data):
        return len(data)

    def close(self):
        pass


def test_backoff_doubles_up_to_its_cap_and_resets_after_a_reconnect():
    now = [0.0]
    attempts = []
    plugged = [True]

    def opener():
        attempts.append(now[0])
        if not plugged[0]:
            raise OSError(2, "No such file or directory")
        return FlakyDevice(good_reads=1)

    port = ReconnectingPort(opener, name="fake", params=ReconnectParams(first_retry_s=0.1, max_retry_s=0.4),
                            clock=lambda: now[0])
    assert port.read() == b"abc"
    plugged[0] = False
    assert port.read() == b"" and not port.connected and port.last_error == "Input/output error"
    for _ in range(200):                          # 2 s of polling every 10 ms
        now[0] += 0.01
        port.read()
    gaps = [round(b - a, 2) for a, b in zip(attempts[1:], attempts[2:])]
    assert gaps[:3] == [0.1, 0.2, 0.4] and set(gaps[3:]) == {0.4}
    plugged[0] = True
    while not port.connected:
        now[0] += 0.01
        port.read()
    assert port.reconnects == 1 and port.disconnects == 1 and port.write(b"x")


def test_a_port_that_cannot_be_opened_at_start_is_a_device_error():
    def opener():
        raise OSError(2, "No such file or directory")

    with pytest.raises(DeviceError, match=r"^/dev/ttyX: cannot open \(No such file or directory\)$"):
        ReconnectingPort(opener, name="/dev/ttyX")
