import pytest
import gymnasium as gym
import numpy as np

import agritwin  # noqa: F401
from agritwin.envs import EnvError, RowFollowEnv, baseline_policy, run_episode
from agritwin.runner.simrun import run_scenario
from agritwin.scenario import load_scenario

from .conftest import AS_SCENARIO


def test_baseline_drives_as_the_runner_does(short_row_scenario):
    """Same scenario, same seed: the policy's trajectory is the runner's (on-board loop driven by the runner)."""
    scenario, field_spec = load_scenario(short_row_scenario)
    runner = run_scenario(scenario, field_spec, duration_s=3.0).records["r1"].samples
    env = gym.make("agritwin/RowFollow-v0", scenario=str(short_row_scenario), obs="image", **AS_SCENARIO)
    try:
        policy = baseline_policy(env)
        obs, info = env.reset(seed=scenario.seed)
        for sample in runner:
            pose = env.unwrapped._robot.pose()
            assert abs(info["time_s"] - sample[0]) < 1e-6
            assert np.hypot(pose.x_m - sample[2], pose.y_m - sample[3]) < 1e-6
            action = policy(obs, info)
            assert abs(policy.last_command.yaw_rate_radps - sample[9]) < 1e-6
            obs, _, terminated, _, info = env.step(action)
            assert not terminated
    finally:
        env.close()


def test_baseline_follows_the_row_to_its_end_in_both_observation_modes(short_row_scenario):
    results = {}
    for obs in ("image", "features"):
        env = RowFollowEnv(scenario=short_row_scenario, obs=obs, **AS_SCENARIO)
        try:
            results[obs] = run_episode(env, baseline_policy(env), seed=7)
        finally:
            env.close()
    image, features = results["image"], results["features"]
    assert image.row_completed and image.terminated and 55 <= image.steps <= 75
    assert image.cte_mean_abs_m < 0.03 and image.plants_damaged == 0
    # The features mode hands the loop the navigation unit's result on the same frame, for the detection's centre
    # row; in image mode the loop's prior may pick another detected row (5 of 61 frames here, near the row's end,
    # where the detection holds spurious rows; the loop's jump gate then ignores them): nearly the same episode.
    assert (features.steps, features.row_completed, features.terminated) == (image.steps, True, True)
    assert features.episode_return == pytest.approx(image.episode_return, rel=0.01)
    assert abs(features.cte_mean_abs_m - image.cte_mean_abs_m) < 0.0005 and features.plants_damaged == 0


def test_baseline_policy_needs_a_rowfollow_env():
    env = gym.make("CartPole-v1")
    try:
        try:
            baseline_policy(env)
        except EnvError as exc:
            assert "needs an agritwin RowFollow environment, got CartPoleEnv" in str(exc)
        else:
            raise AssertionError("no EnvError")
    finally:
        env.close()
