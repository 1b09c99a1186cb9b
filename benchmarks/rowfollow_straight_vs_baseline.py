"""RowFollow-v0 with its defaults (randomised start, scenario variety at each reset): a fixed straight action
against the shipped baseline policy, over seeds neither was tuned on, and env steps per second.

    PYTHONPATH=. python benchmarks/rowfollow_straight_vs_baseline.py [--seeds 100 101 102 103 104] [--obs features]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import agritwin  # noqa: F401  (registers the environment)
from agritwin.envs import baseline_policy, run_episode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103, 104])
    ap.add_argument("--obs", default="features", choices=("features", "image"))
    ap.add_argument("--scenario", default="straight")
    args = ap.parse_args()
    env = gym.make("agritwin/RowFollow-v0", scenario=args.scenario, obs=args.obs)
    straight = np.zeros(2, dtype=np.float32)  # no steering, 0.5 m/s
    rows = {"baseline": [], "straight": []}
    steps = 0
    t0 = time.perf_counter()
    try:
        for seed in args.seeds:
            for name in rows:
                policy = baseline_policy(env) if name == "baseline" else (lambda obs, info: straight)
                stats = run_episode(env, policy, seed=seed)
                steps += stats.steps
                variety = env.unwrapped.episode_variety
                rows[name].append(stats)
                print(f"seed {seed} {name:<9} return {stats.episode_return:8.1f}  steps {stats.steps:4d}  "
                      f"row completed {stats.row_completed!s:<5}  cte rms {stats.cte_rms_m * 100:6.2f} cm  "
                      f"sine rows {bool(variety.get('rows.sine'))}", flush=True)
    finally:
        env.close()
    wall = time.perf_counter() - t0
    for name, stats in rows.items():
        ret = np.array([s.episode_return for s in stats])
        done = sum(s.row_completed for s in stats)
        print(f"{name:<9} mean return {ret.mean():8.1f} (min {ret.min():.1f}, max {ret.max():.1f}); "
              f"rows completed {done}/{len(stats)}")
    print(f"{steps} env steps in {wall:.1f} s: {steps / wall:.1f} steps/s (obs={args.obs}, policies included, "
          f"machine shared)")


if __name__ == "__main__":
    main()
