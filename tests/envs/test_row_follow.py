import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import agritwin  # noqa: F401  (registers the environments)
from agritwin.envs import EnvError, RowFollowEnv

from .conftest import AS_SCENARIO

ENV_ID = "agritwin/RowFollow-v0"


@pytest.mark.parametrize("obs", ["image", "features"])
def test_check_env_passes_without_warnings(obs):
    env = gym.make(ENV_ID, obs=obs, render_mode="rgb_array")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped)
    finally:
        env.close()


def test_import_agritwin_registers_without_loading_pybullet():
    code = ("import sys, gymnasium, agritwin; "
            "assert 'agritwin/RowFollow-v0' in gymnasium.registry; "
            "assert 'pybullet' not in sys.modules, 'pybullet imported'; "
            "print(gymnasium.spec('agritwin/RowFollow-v0').max_episode_steps)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "800"


def test_spaces_and_time_limit():
    env = gym.make(ENV_ID, obs="image")
    try:
        assert env.observation_space.shape == (300, 400, 3) and env.observation_space.dtype == np.uint8
        assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        assert isinstance(env, gym.wrappers.TimeLimit) and env.spec.max_episode_steps == 800
    finally:
        env.close()
    env = gym.make(ENV_ID, obs="features", max_episode_steps=3)
    try:
        env.reset(seed=1)
        ends = [env.step(np.array([0.0, 0.0], dtype=np.float32))[3] for _ in range(3)]
        assert ends == [False, False, True]
    finally:
        env.close()


def test_each_seed_is_a_new_field_and_the_same_seed_the_same_one():
    env = RowFollowEnv(obs="image")
    try:
        a, info_a = env.reset(seed=3)
        plants_a = env._setup.field.plants.xy.copy()
        b, _ = env.reset(seed=4)
        plants_b = env._setup.field.plants.xy.copy()
        c, info_c = env.reset(seed=3)
        assert not np.array_equal(a, b)
        assert plants_a.shape != plants_b.shape or not np.array_equal(plants_a, plants_b)
        assert np.array_equal(a, c) and np.array_equal(plants_a, env._setup.field.plants.xy)
        assert info_a == info_c and info_a["sim_seed"] == 3
    finally:
        env.close()


def test_reward_and_info_follow_the_truth(short_row_scenario):
    env = RowFollowEnv(scenario=short_row_scenario, obs="features", **AS_SCENARIO)
    try:
        obs, info = env.reset(seed=2)
        assert obs.shape == (5,) and obs.dtype == np.float32 and env.observation_space.contains(obs)
        assert abs(info["cte_m"]) < 0.02 and info["time_s"] == 0.0
        total = 0.0
        for _ in range(5):  # straight ahead at 0.5 m/s, on the row: progress outweighs the small errors
            obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
            total += reward
        assert not terminated and not truncated
        assert info["time_s"] == pytest.approx(0.5) and info["along_m"] == pytest.approx(0.25, abs=0.05)
        assert total == pytest.approx(10.0 * 0.25, abs=0.6)
        assert obs[3] == pytest.approx(0.5, abs=0.05) and info["guidance"].confidence > 0.5
    finally:
        env.close()


def test_leaving_the_row_band_terminates(short_row_scenario):
    env = RowFollowEnv(scenario=short_row_scenario, obs="image", **AS_SCENARIO)
    try:
        env.reset(seed=2)
        for step in range(40):
            _, reward, terminated, truncated, info = env.step(np.array([0.6, 1.0], dtype=np.float32))
            if terminated:
                break
        assert terminated and not truncated and not info["row_completed"]
        assert abs(info["cte_m"]) > 0.375
    finally:
        env.close()


def test_truncated_at_the_scenario_duration(tmp_path, short_row_scenario):
    text = short_row_scenario.read_text(encoding="utf-8").replace("duration_s: 10.0", "duration_s: 0.5")
    path = tmp_path / "half-second.yaml"
    path.write_text(text, encoding="utf-8")
    env = RowFollowEnv(scenario=path, obs="image", **AS_SCENARIO)
    try:
        env.reset(seed=0)
        flags = [env.step(np.zeros(2, dtype=np.float32))[3] for _ in range(5)]
        assert flags == [False] * 4 + [True]
    finally:
        env.close()


def test_start_state_randomisation_uses_the_env_generator():
    env = RowFollowEnv(obs="image", start_offset_range_m=0.2, start_heading_range_deg=10.0)
    try:
        ctes = {round(env.reset(seed=s)[1]["cte_m"], 6) for s in (1, 1, 2)}
        assert len(ctes) == 2 and all(abs(c) <= 0.21 for c in ctes)
    finally:
        env.close()


@pytest.mark.parametrize("kwargs, message", [
    ({"obs": "pixels"}, "obs must be one of image, features"),
    ({"scenario": "no-such-scenario"}, "scenario 'no-such-scenario' not found"),
    ({"robot_id": "r9"}, "no robot 'r9'"),
    ({"render_mode": "human"}, "render_mode must be None or 'rgb_array'"),
    ({"start_offset_range_m": 2.0}, "start offset range must be in [0, 0.5] m"),
])
def test_bad_arguments_give_one_clear_error(kwargs, message):
    with pytest.raises(EnvError) as err:
        RowFollowEnv(**kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_step_before_reset_and_bad_actions():
    env = RowFollowEnv(obs="image")
    try:
        with pytest.raises(EnvError, match="call reset"):
            env.step(np.zeros(2, dtype=np.float32))
        env.reset(seed=0)
        with pytest.raises(EnvError, match="2 finite numbers"):
            env.step(np.array([np.nan, 0.0]))
        with pytest.raises(EnvError, match="2 finite numbers"):
            env.step(np.zeros(3))
    finally:
        env.close()


def test_each_reset_draws_scenario_variety_from_the_seed():
    env = RowFollowEnv(obs="features")
    try:
        drawn = []
        for seed in (11, 12, 11):
            env.reset(seed=seed)
            drawn.append((dict(env.episode_variety), env._setup.field.spec.plants.gap_fraction,
                          env.scenario.lighting.sun_elevation_deg))
        assert drawn[0] == drawn[2] and drawn[0][0] != drawn[1][0]
        variety, gap, _ = drawn[0]
        assert gap == variety["plants.gap_fraction"] and 0.0 <= gap <= 0.25
        assert 25.0 <= variety["sun_elevation_deg"] <= 80.0
    finally:
        env.close()
