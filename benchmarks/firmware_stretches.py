"""Where a closed-loop run's cross-track error comes from: gnss-ekf (or another scenario) with one transport, the
scored samples cut into the row legs the robot drove, each leg's rms / max and its worst stretch (when, how far
into the row, how long after the row was entered, what the pose estimate's error and the camera's guidance were
then), e.g. `PYTHONPATH=. python benchmarks/firmware_stretches.py 80 direct --seed 41 --save /tmp/d41.json`.
A stretch is a run of consecutive scored samples with |cte| above `--above-cm`."""

import argparse
import json
import math
import resource
import time

import numpy as np

from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario


def cpu_s() -> tuple[float, float]:
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, children.ru_utime + children.ru_stime


def legs(samples: list[tuple], est_err: list[float]) -> list[dict]:
    """Consecutive samples in row/exit mode on the same row form one leg (the turns between are not scored)."""
    out, cur = [], None
    for s, e in zip(samples, est_err):
        t, mode, row, cte = s[0], s[10], s[11], s[12]
        if mode in ("row", "exit") and row is not None:
            if cur is None or cur["row"] != row:
                cur = {"row": row, "t0_s": t, "rows": []}
                out.append(cur)
            cur["rows"].append((t, mode, cte, e, s[5], s[7], s[9]))
        else:
            cur = None
    return out


def stretches(leg: dict, above_m: float) -> list[dict]:
    found, run = [], []
    for r in leg["rows"] + [(None, None, None, None, None, None, None)]:
        if r[2] is not None and abs(r[2]) > above_m:
            run.append(r)
        elif run:
            k = int(np.argmax([abs(x[2]) for x in run]))
            found.append({"t0_s": run[0][0], "t1_s": run[-1][0], "peak_t_s": run[k][0],
                          "since_row_entry_s": round(run[0][0] - leg["t0_s"], 2),
                          "peak_cte_cm": round(100 * run[k][2], 2), "mode": run[k][1],
                          "est_err_cm": round(100 * run[k][3], 1),
                          "guidance_offset_cm": None if run[k][4] is None else round(100 * run[k][4], 1),
                          "confidence": None if run[k][5] is None else round(run[k][5], 2),
                          "sq_share": float(sum(x[2] ** 2 for x in run))})
            run = []
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("duration_s", type=float)
    parser.add_argument("transport", choices=("direct", "wire", "firmware"))
    parser.add_argument("--scenario", default="scenarios/gnss-ekf.yaml")
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--rows", choices=("scenario", "straight"), default="scenario")
    parser.add_argument("--above-cm", type=float, default=4.0)
    parser.add_argument("--save", default=None, help="write the samples (t, mode, row, cte, estimate error) here")
    args = parser.parse_args()
    scenario, field = load_scenario(args.scenario)
    if args.rows == "straight":
        field = field.model_copy(update={"rows": field.rows.model_copy(update={"shape": "straight"})})
    update = {"transport": args.transport, **({} if args.seed is None else {"seed": args.seed})}
    t0, (py0, ch0) = time.time(), cpu_s()
    result = run_scenario(scenario.model_copy(update=update), field, duration_s=args.duration_s)
    wall, (py1, ch1) = time.time() - t0, cpu_s()
    rid = next(iter(result.records))
    rec = result.records[rid]
    m = result.metrics()["robots"][rid]
    total_sq = sum(s[12] ** 2 for s in rec.samples if s[11] is not None and s[12] is not None)
    print(f"{args.transport} seed {result.seed} rows {field.rows.shape}: rms {100 * m['cte_rms_m']:.2f} cm, "
          f"p95 {100 * m['cte_p95_m']:.2f}, max {100 * m['cte_max_m']:.2f}, {m['samples']} samples, "
          f"pose est. rms {100 * m['pose_estimate_rms_m']:.1f} cm; sim {result.sim_time_s:.1f} s, wall {wall:.0f} s, "
          f"cpu python {py1 - py0:.1f} s + harness {ch1 - ch0:.1f} s")
    for leg in legs(rec.samples, rec.estimate_error_m):
        cte = np.array([r[2] for r in leg["rows"] if r[2] is not None])
        if len(cte) == 0:
            continue
        rms_cm = 100 * math.sqrt(np.mean(cte**2))
        print(f"  row {leg['row']} from {leg['t0_s']:.2f} s: {len(cte)} samples, rms {rms_cm:.2f} cm, "
              f"max {100 * np.max(np.abs(cte)):.2f} cm, share of the run's sum of squares "
              f"{100 * np.sum(cte**2) / total_sq:.1f} %")
        for st in stretches(leg, args.above_cm / 100.0):
            st["sq_share"] = f"{100 * st['sq_share'] / total_sq:.1f} %"
            print("    ", st)
    if args.save:
        with open(args.save, "w") as f:
            json.dump({"metrics": m, "samples": [[s[0], s[10], s[11], s[12], e, s[5], s[7], s[8], s[9]]
                                                 for s, e in zip(rec.samples, rec.estimate_error_m)]}, f)


if __name__ == "__main__":
    main()
