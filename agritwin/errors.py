"""One exception type per layer; the CLI turns any of them into one line and exit status 2."""


class AgritwinError(Exception):
    """Base of every error meant for a person rather than a traceback."""


class ScenarioError(AgritwinError):
    """A field or scenario file that cannot be used (names the file, the key path and the problem)."""


class DeviceError(AgritwinError):
    """A device that cannot be opened or configured."""


class ProtocolError(AgritwinError):
    """A malformed message on a wire or network link."""
