"""The body's sideways slides on terrain, apart from perception and the on-board controller.

Builds a scenario's world (as `agritwin run` does, same seed streams), then drives its first robot along its plant
row with a steering law fed the TRUE pose against the planted row (no camera, no estimator): what cross-track error
is left is the physics' (furrows, side slopes, ruts, the wet patch's edges). Per run prints the true cross-track
rms / p95 / max (cm), the sideways distance the body slid (the integral of |lateral body velocity| over the row, cm)
and the slide events (the error changing by more than 2 cm within 0.3 s), with where they happened.

Run from a checkout: PYTHONPATH=. python benchmarks/terrain_slides.py scenarios/realistic/combined.yaml --seed 186 2
[--set field.overrides.terrain.beds.formed_on=planned ...] [--no-friction-anchor]
(each --set KEY=VALUE edits the scenario data, a YAML value)
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import yaml

TICK_STEPS = 8  # 30 Hz at the world's 240 Hz, the loop's rate
SPEED_MPS = 0.5
GAIN_OFFSET_PER_M = 2.0  # rad/s of yaw rate per metre of offset...
GAIN_HEADING_PER_RAD = 2.0  # ...and per radian of heading error: a critically damped ~1 s settle at 0.5 m/s
MAX_YAW_RATE_RADPS = 0.5
SLIDE_STEP_M, SLIDE_WINDOW_S = 0.02, 0.3


def _set(data: dict, dotted: str, value: str) -> None:
    keys = dotted.split(".")
    node = data
    for key in keys[:-1]:
        node = node.setdefault(key, {})
    node[keys[-1]] = yaml.safe_load(value)


def probe(path: Path, seed: int, sets: list[str], *, friction_anchor: bool = True,
          until_m: float | None = None) -> dict:
    """The truth-steered drive along the first robot's row (to its end, or `until_m` along it) and its figures."""
    from functools import partial

    import agritwin.sim.setup as sim_setup
    from agritwin.scenario import scenario_from_data
    from agritwin.sim.world import WorldParams

    # build_sim makes its own WorldParams; the A/B switch is a default of it (the probe's process only).
    sim_setup.WorldParams = partial(WorldParams, terrain_friction_anchor=friction_anchor)

    data = yaml.safe_load(path.read_text())
    for item in sets:
        key, _, value = item.partition("=")
        _set(data, key, value)
    scenario, field_spec = scenario_from_data(data, path=path)
    setup = sim_setup.build_sim(scenario, field_spec, seed=seed)
    try:
        spec = scenario.robots[0]
        row = setup.field.rows[spec.start_row]
        robot = setup.robots[spec.id]
        world = setup.world
        line = row.centerline
        direction = (line[-1] - line[0]) / np.linalg.norm(line[-1] - line[0])
        # The planted line is straight to within its wobble: offsets against the nearest vertex's local line.
        seg_dir = np.gradient(line, axis=0)
        seg_dir /= np.linalg.norm(seg_dir, axis=1, keepdims=True)
        t, along, cte, lateral = [], [], [], []
        dt = TICK_STEPS * world.dt_s
        while True:
            pose = robot.pose()
            xy = np.array([pose.x_m, pose.y_m])
            k = int(np.argmin(np.linalg.norm(line - xy, axis=1)))
            d = seg_dir[k]
            e = float((xy - line[k]) @ np.array([-d[1], d[0]]))
            s = float((xy - line[0]) @ direction)
            if s > (row.length_m if until_m is None else until_m):
                break
            psi = math.remainder(pose.yaw_rad - math.atan2(d[1], d[0]), math.tau)
            yaw_rate = float(np.clip(-GAIN_OFFSET_PER_M * e - GAIN_HEADING_PER_RAD * psi,
                                     -MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS))
            robot.set_velocity_command(SPEED_MPS, yaw_rate)
            world.step(TICK_STEPS)
            if s >= 0.0:
                t.append(world.time_s)
                along.append(s)
                cte.append(e)
                lateral.append(robot.velocity().lateral_mps)
    finally:
        setup.world.close()
    t, along, cte, lateral = map(np.asarray, (t, along, cte, lateral))
    window = max(1, int(round(SLIDE_WINDOW_S / dt)))
    jumps = np.abs(cte[window:] - cte[:-window]) > SLIDE_STEP_M
    events, last = [], -1e9
    for i in np.flatnonzero(jumps):
        if t[i] - last > 0.5:
            events.append(round(float(along[i]), 2))
        last = t[i]
    return {"seed": seed, "rms_cm": round(100 * float(np.sqrt(np.mean(cte ** 2))), 2),
            "p95_cm": round(100 * float(np.percentile(np.abs(cte), 95)), 2),
            "max_cm": round(100 * float(np.abs(cte).max()), 2),
            "slid_cm": round(100 * float(np.sum(np.abs(lateral)) * dt), 1),
            "slides_at_m": events}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", type=Path)
    ap.add_argument("--seed", type=int, nargs="+", required=True)
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE on the scenario data (dotted key)")
    ap.add_argument("--no-friction-anchor", action="store_true", help="the terrain without Bullet's friction anchors")
    args = ap.parse_args()
    for seed in args.seed:
        result = probe(args.scenario, seed, args.set, friction_anchor=not args.no_friction_anchor)
        print(json.dumps({"scenario": args.scenario.stem, "set": args.set,
                          "friction_anchor": not args.no_friction_anchor, **result}), flush=True)


if __name__ == "__main__":
    main()
