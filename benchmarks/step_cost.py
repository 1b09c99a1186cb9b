"""Per physics step costs of the bench's world (4 robots of scenarios/four-robots.yaml driving): stepSimulation,
and the wheel odometry as numpy did it (before i16f) against the plain-float version, alternated call by call
on the same wheel states so a shared machine's load hits both alike (thread CPU, means over the steps).

    PYTHONPATH=$PWD python benchmarks/step_cost.py [--steps 2400]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sim"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2400)
    args = ap.parse_args()
    from test_odometry_steps import _numpy_step

    from agritwin.config import SCENARIOS_DIR
    from agritwin.scenario import load_scenario
    from agritwin.sim._pybullet import p
    from agritwin.sim.setup import build_sim

    scenario, field = load_scenario(SCENARIOS_DIR / "four-robots.yaml")
    setup = build_sim(scenario, field)
    world = setup.world
    robots = list(setup.robots.values())
    for k, r in enumerate(robots):
        r.set_velocity_command(0.5, 0.1 * (k - 1.5))
    state = {id(r): (r.wheel_odometry(), np.array(r._wheel_angles_list)) for r in robots}
    t_step, t_old, t_new = [], [], []
    try:
        for _ in range(args.steps):
            c0 = time.thread_time()
            p.stepSimulation(physicsClientId=world.client)
            c1 = time.thread_time()
            for r in robots:
                odo, before = state[id(r)]
                state[id(r)] = _numpy_step(r, odo, before, (0.0, 0.0))
            c2 = time.thread_time()
            for r in robots:
                r.update_odometry()
            c3 = time.thread_time()
            t_step.append(c1 - c0)
            t_old.append((c2 - c1) / len(robots))
            t_new.append((c3 - c2) / len(robots))
        same = all(state[id(r)][0] == r.wheel_odometry() for r in robots)
    finally:
        setup.close()
    us = lambda v: 1e6 * float(np.mean(v))
    print(f"{len(robots)} robots, {args.steps} steps: stepSimulation {us(t_step):.0f} µs a step; odometry a robot-step "
          f"numpy {us(t_old):.1f} µs, floats {us(t_new):.1f} µs (ratio {us(t_new) / us(t_old):.2f}); same odometry: {same}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
