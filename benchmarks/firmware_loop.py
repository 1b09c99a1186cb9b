"""gnss-ekf with each transport, back to back: cross-track error, pose estimate and CPU time (Python and the
firmware harness process apart), e.g. `PYTHONPATH=. python benchmarks/firmware_loop.py 80 direct firmware`.
`--seed N` runs another seed, `--rows straight` the same robot on straight rows (a second scenario),
`--firmware-step-ms 10` steps the harness as before session 3 (every third physics step).
Needs `make firmware` for the firmware transport. CPU times, not wall-clock, compare on a shared machine."""

import argparse
import resource
import time

import agritwin.hal.sim_firmware as sim_firmware
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

KEYS = ("samples", "cte_rms_m", "cte_p95_m", "cte_max_m", "pose_estimate_rms_m", "plants_damaged")


def cpu_s() -> tuple[float, float]:
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, children.ru_utime + children.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("duration_s", type=float)
    parser.add_argument("transports", nargs="+", choices=("direct", "wire", "firmware"))
    parser.add_argument("--scenario", default="scenarios/gnss-ekf.yaml")
    parser.add_argument("--seed", type=int, default=None, help="the scenario's own seed unless given")
    parser.add_argument("--rows", choices=("scenario", "straight"), default="scenario",
                        help="straight: the field's rows straight (the scenario's row length kept)")
    parser.add_argument("--firmware-step-ms", type=float, default=None,
                        help="step the harness once this much world time has gathered (default: "
                             "sim_firmware.FIRMWARE_STEP_S, 0 = every physics step)")
    args = parser.parse_args()
    if args.firmware_step_ms is not None:
        sim_firmware.FIRMWARE_STEP_S = args.firmware_step_ms / 1000.0
    scenario, field = load_scenario(args.scenario)
    if args.rows == "straight":
        field = field.model_copy(update={"rows": field.rows.model_copy(update={"shape": "straight"})})
    update = {} if args.seed is None else {"seed": args.seed}
    for transport in args.transports:
        t0, (py0, ch0) = time.time(), cpu_s()
        result = run_scenario(scenario.model_copy(update={**update, "transport": transport}), field,
                              duration_s=args.duration_s)
        m = result.metrics()["robots"]["r1"]
        wall, (py1, ch1) = time.time() - t0, cpu_s()
        print(f"{transport} (seed {result.seed}, rows {field.rows.shape}): sim {result.sim_time_s:.1f} s, "
              f"wall {wall:.1f} s, cpu python {py1 - py0:.1f} s + harness {ch1 - ch0:.1f} s",
              {k: m[k] for k in KEYS if k in m}, flush=True)


if __name__ == "__main__":
    main()
