"""Run a policy for whole episodes and summarise how well it followed the row."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

Policy = Callable[[np.ndarray, dict[str, Any]], np.ndarray]


@dataclass(frozen=True)
class EpisodeStats:
    """cte_mean_abs_m / cte_rms_m: over the steps the robot was on its row (between the row's start and end),
    true cross-track error; row_completed: the episode ended past the row's end."""

    seed: int
    steps: int
    episode_return: float
    cte_mean_abs_m: float
    cte_rms_m: float
    plants_damaged: int
    row_completed: bool
    terminated: bool


def run_episode(env, policy: Policy, *, seed: int, max_steps: int | None = None) -> EpisodeStats:
    """One episode from reset(seed=seed) until it ends (or after max_steps steps)."""
    obs, info = env.reset(seed=seed)
    ctes, total, steps = [], 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated) and (max_steps is None or steps < max_steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        total += reward
        steps += 1
        if 0.0 <= info["along_m"] <= info["row_length_m"]:
            ctes.append(info["cte_m"])
    cte = np.abs(np.asarray(ctes, dtype=float))
    nan = float("nan")
    return EpisodeStats(seed=seed, steps=steps, episode_return=total,
                        cte_mean_abs_m=float(cte.mean()) if len(cte) else nan,
                        cte_rms_m=float(np.sqrt(np.mean(cte**2))) if len(cte) else nan,
                        plants_damaged=int(info["plants_damaged"]), row_completed=bool(info["row_completed"]),
                        terminated=bool(terminated))
