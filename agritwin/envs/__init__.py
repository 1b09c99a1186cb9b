"""Gymnasium environments (registered in agritwin/__init__.py): `agritwin/RowFollow-v0` and its baseline policy."""

from agritwin.envs.baseline import BaselinePolicy, baseline_policy
from agritwin.envs.evaluate import EpisodeStats, run_episode
from agritwin.envs.params import ActionParams, EnvError, RewardParams, StartParams, VarietyParams
from agritwin.envs.row_follow import RowFollowEnv

__all__ = ["ActionParams", "BaselinePolicy", "EnvError", "EpisodeStats", "RewardParams", "RowFollowEnv",
           "StartParams", "VarietyParams", "baseline_policy", "run_episode"]
