"""What the firmware-in-the-loop harness costs per simulated second, apart from the twin: one board (built image
and harness from a build folder) stepped in lockstep at the world's 240 Hz, the host driver reading its frames and
sending a DRIVE frame at the loop's 10 Hz, wheels turning; CPU seconds of the harness process and of Python, e.g.
`PYTHONPATH=. python benchmarks/firmware_harness_cost.py 10 firmware/build /tmp/old/firmware/build` (each folder
in turn, back to back; CPU time, not wall-clock, compares on a shared machine)."""

import argparse
import resource
import time
from pathlib import Path

from agritwin.hal.board import ArduinoBoard, BoardImu
from agritwin.hal.firmware_board import FirmwareBoard, SensorInput
from agritwin.hal.port import ReconnectingPort
from agritwin.hal.protocol import DRIVE_STRUCT, MsgType

PHYSICS_STEP_S = 1.0 / 240.0
DRIVE_PERIOD_S = 0.1
TICKS_PER_STEP = (3, 2)          # about 0.5 m/s on the sim's encoders, turning gently
SENSORS = SensorInput(rate_dps=(0.5, -0.3, 10.0), specific_force_g=(0.05, 0.02, 1.0))


def cpu_s() -> tuple[float, float]:
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, children.ru_utime + children.ru_stime


def run(build_dir: Path, seconds: float) -> tuple[int, float, float, float]:
    (py0, ch0), t0 = cpu_s(), time.time()
    fw = FirmwareBoard(build_dir=build_dir)
    t = {"s": 0.0}
    host = ArduinoBoard(ReconnectingPort(fw.open_port, name="fil"), clock=lambda: t["s"])
    imu = BoardImu(host)
    frames, ticks, next_drive = 0, [0, 0], 0.0
    try:
        for _ in range(round(seconds / PHYSICS_STEP_S)):
            if t["s"] >= next_drive - 1e-9:
                host.send(MsgType.DRIVE, DRIVE_STRUCT.pack(500, 450))
                next_drive += DRIVE_PERIOD_S
            ticks = [ticks[0] + TICKS_PER_STEP[0], ticks[1] + TICKS_PER_STEP[1]]
            fw.step(PHYSICS_STEP_S, SENSORS, left_ticks=ticks[0], right_ticks=ticks[1])
            t["s"] += PHYSICS_STEP_S
            host.poll()
            frames += len(imu.read())
    finally:
        host.close()
        fw.close()
    (py1, ch1), wall = cpu_s(), time.time() - t0
    return frames, py1 - py0, ch1 - ch0, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("seconds", type=float)
    parser.add_argument("build_dirs", nargs="+", type=Path)
    args = parser.parse_args()
    for d in args.build_dirs:
        frames, py, harness, wall = run(d, args.seconds)
        print(f"{d}: {args.seconds:.0f} s simulated, {frames} IMU frames; cpu harness {harness:.2f} s "
              f"({harness / args.seconds:.3f} per simulated s), python {py:.2f} s, wall {wall:.1f} s", flush=True)


if __name__ == "__main__":
    main()
