"""One exception type per layer; the CLI turns any of them into one line and exit status 2."""

from typing import Any

EXCERPT_CHARS = 40
REASON_CHARS = 200  # a logged rejection reason (kept by servers, shown to every browser)


class AgritwinError(Exception):
    """Base of every error meant for a person rather than a traceback."""


class ScenarioError(AgritwinError):
    """A field or scenario file that cannot be used (names the file, the key path and the problem)."""


class DeviceError(AgritwinError):
    """A device that cannot be opened or configured."""


class ProtocolError(AgritwinError):
    """A malformed message on a wire or network link."""


def excerpt(value: Any, *, limit_chars: int = EXCERPT_CHARS) -> str:
    """A short, printable rendering of a value for an error message (never the whole of a hostile input)."""
    if isinstance(value, (dict, list, tuple, set)):
        # repr of a nested value walks all of it (a billion-laughs alias expands here): name the kind only.
        return f"a {type(value).__name__} of {len(value)} item{'s' if len(value) != 1 else ''}"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**18:
        # str() of a huge int is slow (and refused past 4300 digits): its size is enough to name the problem.
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    text = repr(value)
    return text if len(text) <= limit_chars else text[: limit_chars - 1] + "…"


def bounded_reason(reason: str, *, limit_chars: int = REASON_CHARS) -> str:
    """A rejection reason cut to a fixed size, for logs that a sender can fill."""
    return reason if len(reason) <= limit_chars else reason[: limit_chars - 1] + "…"
