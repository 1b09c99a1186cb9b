"""Throughput of RowFollow-v0: env.step per second with images, features, the baseline policy, and AsyncVectorEnv."""

from __future__ import annotations

import platform
import time

import numpy as np
from agritwin import cli_args

# The first steps of an episode build the soil tiles the camera sees first: kept out of the per-step times.
WARMUP_STEPS = 5


def add_arguments(parser) -> None:
    parser.add_argument("--scenario", default="straight", help="scenario path or name (default straight)")
    parser.add_argument("--steps", type=cli_args.count, default=200, help="steps timed per case (default 200)")
    parser.add_argument("--processes", type=cli_args.count, default=2, help="AsyncVectorEnv worker processes (default 2)")
    parser.add_argument("--seed", type=cli_args.seed, default=0, help="field seed of the first episode (default 0)")


def _single(scenario: str, obs: str, steps: int, seed: int, *, baseline: bool) -> dict:
    import gymnasium as gym

    from agritwin.envs import baseline_policy

    env = gym.make("agritwin/RowFollow-v0", scenario=scenario, obs=obs)
    try:
        t = time.perf_counter()
        ob, info = env.reset(seed=seed)
        reset_s = time.perf_counter() - t
        policy = baseline_policy(env) if baseline else None
        straight = np.zeros(2, dtype=np.float32)  # 0.5 m/s straight on: the camera sees the field go by
        times, episode = [], 0
        while len(times) < steps + WARMUP_STEPS:
            t = time.perf_counter()
            ob, _, terminated, truncated, info = env.step(policy(ob, info) if policy else straight)
            times.append(time.perf_counter() - t)
            if terminated or truncated:
                episode += 1
                ob, info = env.reset(seed=seed + episode)
    finally:
        env.close()
    ms = np.asarray(times[WARMUP_STEPS:]) * 1000.0
    return {"reset_s": reset_s, "median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95)),
            "steps_per_s": 1000.0 / float(np.mean(ms))}


def _vector(scenario: str, processes: int, steps: int, seed: int) -> float:
    import gymnasium as gym

    envs = gym.make_vec("agritwin/RowFollow-v0", num_envs=processes, vectorization_mode="async",
                        scenario=scenario, obs="image")
    try:
        envs.reset(seed=seed)
        action = np.zeros((processes, 2), dtype=np.float32)
        for _ in range(WARMUP_STEPS):
            envs.step(action)
        t = time.perf_counter()
        for _ in range(steps):
            envs.step(action)
        wall = time.perf_counter() - t
    finally:
        envs.close()
    return steps * processes / wall


def run(args) -> int:
    import cv2

    import agritwin  # noqa: F401  (registers the environment)
    from agritwin.envs.params import EnvError
    from agritwin.envs.row_follow import resolve_scenario

    if args.steps < 1 or args.processes < 1:
        raise EnvError("--steps and --processes must be >= 1")
    resolve_scenario(args.scenario)  # a bad name fails before the table starts
    cv2.setNumThreads(1)
    sim_step_s = 0.1
    print(f"machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
          f"scenario {args.scenario}, {args.steps} steps per case, one step = {sim_step_s} s simulated")
    print(f"{'case':<28} {'reset s':>7} {'ms/step':>8} {'p95 ms':>7} {'steps/s':>8} {'x real time':>11}")
    cases = (("image, straight action", "image", False), ("features, straight action", "features", False),
             ("image, baseline policy", "image", True))
    for name, obs, baseline in cases:
        r = _single(args.scenario, obs, args.steps, args.seed, baseline=baseline)
        print(f"{name:<28} {r['reset_s']:>7.2f} {r['median_ms']:>8.2f} {r['p95_ms']:>7.2f} {r['steps_per_s']:>8.1f} "
              f"{r['steps_per_s'] * sim_step_s:>11.2f}")
    rate = _vector(args.scenario, args.processes, args.steps, args.seed)
    name = f"image, AsyncVectorEnv x{args.processes}"
    print(f"{name:<28} {'':>7} {'':>8} {'':>7} {rate:>8.1f} {rate * sim_step_s:>11.2f}")
    return 0
