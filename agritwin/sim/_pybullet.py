"""PyBullet, imported once and quietly: its C module prints its build date on stderr at import, and a CLI error
must stay one line. Modules that use PyBullet import it from here: `from agritwin.sim._pybullet import p`."""

import os
import sys


def _import_pybullet_quietly() -> None:
    """PyBullet's C module prints its build date on stderr at import; a CLI error must stay one line."""
    if "pybullet" in sys.modules:
        return
    try:
        saved = os.dup(2)
    except OSError:
        import pybullet  # noqa: F401

        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        sys.stderr.flush()
        os.dup2(devnull, 2)
        import pybullet  # noqa: F401
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


_import_pybullet_quietly()

import pybullet as p  # noqa: E402
