"""Checks of command-line values, shared by every command: argparse `type=` functions and output-path checks.

A value that fails here stops the command before it reads a file or starts a simulation, so nothing is
half-written. argparse turns the ArgumentTypeError into one line and exit status 2 (agritwin.cli).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from pathlib import Path

from agritwin.errors import AgritwinError

SEED_MAX = 2**63 - 1
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def _number(text: str, kind):
    try:
        return kind(text)
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"expected {'an integer' if kind is int else 'a number'}, "
                                         f"got {text[:20]!r}") from None


def seed(text: str) -> int:
    value = _number(text, int)
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"a seed must be in 0..2^63-1, got {text[:24]}")
    return value


def count(text: str) -> int:
    """An integer >= 1."""
    value = _number(text, int)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (a duration, a rate)."""
    value = _number(text, float)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text[:20]}")
    return value


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _probe_writable(folder: Path, path: Path, what: str) -> None:
    """Create and remove a file in `folder`: the only check that holds for root, read-only mounts and /proc."""
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".agritwin-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise AgritwinError(f"{what} {path}: cannot write in {folder} ({exc.strerror or exc})") from None


def _check_parent(path: Path, what: str) -> None:
    anchor = _nearest_existing(path.parent)
    if not anchor.is_dir():
        raise AgritwinError(f"{what} {path}: {anchor} is a file, not a folder")
    _probe_writable(anchor, path, what)


def check_output_file(path: Path, *, what: str, extensions: tuple[str, ...] | None = None) -> None:
    """A file we are about to write: not a folder, its folder creatable and writable, its extension known."""
    if path.is_dir():
        raise AgritwinError(f"{what} {path}: is a folder; give a file name")
    if extensions is not None and path.suffix.lower() not in extensions:
        raise AgritwinError(f"{what} {path}: unknown image type {path.suffix or '(no extension)'!s} "
                            f"(use one of {', '.join(extensions)})")
    if path.exists() and not os.access(path, os.W_OK):
        raise AgritwinError(f"{what} {path}: cannot overwrite (permission denied)")
    _check_parent(path, what)


def check_output_dir(path: Path, *, what: str) -> None:
    """A folder we are about to fill: not a file, creatable and writable."""
    if path.exists():
        if not path.is_dir():
            raise AgritwinError(f"{what} {path}: exists and is not a folder")
        _probe_writable(path, path, what)
        return
    _check_parent(path, what)


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _number(text, float)
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text[:20]}")
    return value


def non_negative_int(text: str) -> int:
    value = _number(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def tcp_port(text: str) -> int:
    """0 (any free port) .. 65535."""
    value = _number(text, int)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a TCP port is 0..65535, got {text[:20]}")
    return value
