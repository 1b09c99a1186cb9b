"""Which difference between `transport: direct` and `transport: firmware` moves the closed loop: gnss-ekf with the
direct backend and one of the firmware path's models put into it at a time, e.g.
`PYTHONPATH=. python benchmarks/firmware_gap.py 80 none body body+pwm`.

- `body`: wheel-encoder counts made up from the body's speed and yaw rate through the nominal effective track, as
  the firmware path made them before issue 20's fix (slip-free: exactly the robot's own odometry model), instead of
  the wheels' true rotation;
- `pwm`: wheel commands through the board's integer path (‰ of full PWM, then the sketch's 0..255 duty, truncated,
  read back as ‰), instead of exact floats;
- `latency`: a wheel command takes effect at the next harness step (`sim_firmware.FIRMWARE_STEP_S` of world time
  gathered: since session 3 the next 240 Hz physics step, before it every third), as the firmware path's board
  reads it, instead of at once.
"""

import argparse
import resource
from dataclasses import replace

import agritwin.hal.sim_direct as sim_direct
import agritwin.runner.onboard as onboard
from agritwin.hal.board import _permille
from agritwin.hal.firmware_board import PWM_FULL_DUTY, duty_to_permille
from agritwin.hal.protocol import DRIVE_FULL_SCALE_PERMILLE
from agritwin.hal.sim_firmware import FIRMWARE_STEP_S
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

KEYS = ("samples", "cte_rms_m", "cte_p95_m", "cte_max_m", "pose_estimate_rms_m")
NOMINAL_EFFECTIVE_TRACK_M = 0.8025     # agritwin.sim.robot.RobotParams.effective_track_m


class BodyMotionEncoders(sim_direct.DirectEncoders):
    """Counts the distance each side would roll if the body's motion came from slip-free wheels."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._wheel_m, self._t_s = [0.0, 0.0], 0.0

    def feed(self, truth) -> None:
        dt_s = truth.stamp_s - self._t_s
        if dt_s > 0:
            half = NOMINAL_EFFECTIVE_TRACK_M / 2.0
            for i, side in enumerate((-1.0, 1.0)):
                self._wheel_m[i] += (truth.speed_mps + side * truth.yaw_rate_radps * half) * dt_s
            self._t_s = truth.stamp_s
        super().feed(replace(truth, left_wheel_m=self._wheel_m[0], right_wheel_m=self._wheel_m[1]))


class HarnessStepLatch:
    """Holds the last wheel command until the world time a firmware harness step would pass it to the wheels."""

    def __init__(self, on_drive_mps) -> None:
        self.on_drive_mps, self.pending, self._t_s = on_drive_mps, None, 0.0

    def command(self, left_mps: float, right_mps: float) -> None:
        self.pending = (left_mps, right_mps)

    def feed(self, truth) -> None:
        if truth.stamp_s - self._t_s < FIRMWARE_STEP_S - 1e-9:
            return
        self._t_s = truth.stamp_s
        if self.pending is not None:
            self.on_drive_mps(*self.pending)
            self.pending = None


def board_drive(open_sim_hal, *, pwm: bool, latency: bool):
    def opened(config, *, on_drive_mps, max_wheel_speed_mps, **kwargs):
        def through_pwm(speed_mps: float) -> float:
            permille = _permille(speed_mps, max_wheel_speed_mps)
            duty = abs(permille) * PWM_FULL_DUTY // DRIVE_FULL_SCALE_PERMILLE
            return duty_to_permille(duty, permille >= 0) * max_wheel_speed_mps / DRIVE_FULL_SCALE_PERMILLE

        wheels = on_drive_mps
        if pwm:
            wheels = lambda left, right: on_drive_mps(through_pwm(left), through_pwm(right))   # noqa: E731
        latch = HarnessStepLatch(wheels) if latency else None
        hal = open_sim_hal(config, on_drive_mps=latch.command if latch else wheels,
                           max_wheel_speed_mps=max_wheel_speed_mps, **kwargs)
        if latch is not None:
            hal.sim_feeds.append(latch)
        return hal
    return opened


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("duration_s", type=float)
    parser.add_argument("variants", nargs="+", choices=("none", "body", "pwm", "latency", "body+pwm",
                                                            "pwm+latency"))
    parser.add_argument("--scenario", default="scenarios/gnss-ekf.yaml")
    parser.add_argument("--seed", type=int, default=None, help="the scenario's own seed unless given")
    args = parser.parse_args()
    scenario, field = load_scenario(args.scenario)
    encoders, opener = sim_direct.DirectEncoders, sim_direct.open_sim_hal
    for variant in args.variants:
        parts = variant.split("+")
        sim_direct.DirectEncoders = BodyMotionEncoders if "body" in parts else encoders
        onboard.open_sim_hal = board_drive(opener, pwm="pwm" in parts, latency="latency" in parts)
        cpu0 = resource.getrusage(resource.RUSAGE_SELF).ru_utime
        seed = {} if args.seed is None else {"seed": args.seed}
        m = run_scenario(scenario.model_copy(update={"transport": "direct", **seed}), field,
                         duration_s=args.duration_s).metrics()["robots"]["r1"]
        cpu = resource.getrusage(resource.RUSAGE_SELF).ru_utime - cpu0
        print(f"direct + {variant}: cpu {cpu:.1f} s", {k: m[k] for k in KEYS}, flush=True)
    sim_direct.DirectEncoders, onboard.open_sim_hal = encoders, opener


if __name__ == "__main__":
    main()
