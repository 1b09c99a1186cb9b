"""Train a small PPO policy on agritwin/RowFollow-v0 and compare it with the shipped baseline on the same seeds.

    pip install torch==2.13.0            # a CPU build first, or pip pulls a CUDA build of several GB
    pip install -e '.[rl]'               # stable-baselines3
    python examples/train_rowfollow.py --timesteps 3000

The policy sees the "features" observation (navigation unit + measured velocity); a few thousand steps teach it to
drive forward and steer towards the row, far from what the baseline does: the point is the workflow, not the score.
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import agritwin  # noqa: F401  (registers agritwin/RowFollow-v0)
from agritwin.envs import baseline_policy, run_episode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="straight", help="scenario path or name (default straight)")
    parser.add_argument("--timesteps", type=int, default=3000, help="training steps (default 3000)")
    parser.add_argument("--eval-seeds", type=int, default=3, help="evaluation episodes per policy (default 3)")
    parser.add_argument("--save", help="write the trained model to this .zip")
    args = parser.parse_args(argv)
    try:
        import torch
        from stable_baselines3 import PPO
    except ImportError as exc:
        print(f"train_rowfollow: needs the 'rl' extra ({exc.name} is missing): pip install -e '.[rl]'",
              file=sys.stderr)
        return 2
    torch.set_num_threads(1)  # small networks: one thread is as fast and leaves the other core to the simulator

    # Start a little off the row so the policy sees errors to correct.
    train_env = gym.make("agritwin/RowFollow-v0", scenario=args.scenario, obs="features",
                         start_offset_range_m=0.1, start_heading_range_deg=5.0)
    model = PPO("MlpPolicy", train_env, n_steps=512, batch_size=64, n_epochs=5, learning_rate=3e-4,
                policy_kwargs={"net_arch": [32, 32]}, seed=0, verbose=0)
    model.learn(total_timesteps=args.timesteps)
    train_env.close()
    if args.save:
        model.save(args.save)

    seeds = [1000 + k for k in range(args.eval_seeds)]
    env = gym.make("agritwin/RowFollow-v0", scenario=args.scenario, obs="features")
    policies = {"ppo": lambda obs, info: model.predict(obs, deterministic=True)[0],
                "baseline": baseline_policy(env)}
    print(f"{'policy':<9} {'seed':>5} {'steps':>6} {'return':>8} {'|cte| mean m':>13} {'damaged':>8} {'row done':>9}")
    means = {}
    try:
        for name, policy in policies.items():
            ctes = []
            for seed in seeds:
                s = run_episode(env, policy, seed=seed)
                ctes.append(s.cte_mean_abs_m)
                print(f"{name:<9} {seed:>5} {s.steps:>6} {s.episode_return:>8.1f} {s.cte_mean_abs_m:>13.4f} "
                      f"{s.plants_damaged:>8} {str(s.row_completed):>9}")
            means[name] = float(np.nanmean(ctes))
    finally:
        env.close()
    for name, value in means.items():
        print(f"mean episode cross-track error, {name}: {value:.4f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
