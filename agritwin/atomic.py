"""Files written whole or not at all: into a temporary file in the same folder, flushed, then renamed over the
target (rename is atomic on POSIX), so a crash or a signal never leaves a half-written result behind."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from agritwin.errors import AgritwinError


def write_bytes_atomic(path: Path, data: bytes) -> None:
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    except OSError as exc:
        raise AgritwinError(f"{path}: cannot write ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise AgritwinError(f"{path}: cannot write ({exc.strerror or exc})") from None
        raise


def write_text_atomic(path: Path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def write_image_atomic(path: Path, image) -> None:
    """An OpenCV image (BGR) encoded by the file's extension, then written atomically."""
    import cv2

    path = Path(path)
    ok, buf = cv2.imencode(path.suffix or ".png", image)
    if not ok:
        raise AgritwinError(f"{path}: cannot encode an image of type {path.suffix or '(no extension)'}")
    write_bytes_atomic(path, buf.tobytes())
