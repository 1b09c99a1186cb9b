"""The firmware tests build the sketch and the simavr harness first (`make -C firmware`, incremental). Without the
toolchain they skip with one line; with AGRITWIN_REQUIRE_FIRMWARE=1 (set by .ci/run) a missing toolchain fails."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"
TOOLS = ("avr-gcc", "avr-g++", "avr-objcopy", "avr-size", "cc", "make")
SIMAVR_HEADER = Path("/usr/include/simavr/sim_avr.h")
ARDUINO_CORE = Path("/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h")


def _missing() -> str | None:
    for tool in TOOLS:
        if shutil.which(tool) is None:
            return f"{tool} not installed"
    for path, package in ((SIMAVR_HEADER, "libsimavr-dev"), (ARDUINO_CORE, "arduino-core-avr")):
        if not path.is_file():
            return f"{package} not installed ({path} missing)"
    return None


@pytest.fixture(scope="session")
def firmware_built():
    reason = _missing()
    if reason is not None:
        message = f"firmware toolchain missing: {reason} (apt-get install gcc-avr avr-libc arduino-core-avr libsimavr-dev)"
        if os.environ.get("AGRITWIN_REQUIRE_FIRMWARE") == "1":
            pytest.fail(message)
        pytest.skip(message)
    done = subprocess.run(["make", "-C", str(FIRMWARE_DIR)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"make -C firmware failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    return FIRMWARE_DIR / "build"
