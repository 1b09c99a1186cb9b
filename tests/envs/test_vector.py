import gymnasium as gym
import numpy as np

import agritwin  # noqa: F401


def _make(obs):
    return lambda: gym.make("agritwin/RowFollow-v0", obs=obs)


def test_async_vector_env_with_two_processes():
    envs = gym.vector.AsyncVectorEnv([_make("image"), _make("image")])
    try:
        obs, info = envs.reset(seed=[1, 2])
        assert obs.shape == (2, 300, 400, 3) and obs.dtype == np.uint8
        assert not np.array_equal(obs[0], obs[1])  # two fields
        for _ in range(3):
            obs, reward, terminated, truncated, info = envs.step(np.zeros((2, 2), dtype=np.float32))
        assert reward.shape == (2,) and np.all(reward > 0) and not terminated.any() and not truncated.any()
        assert np.allclose(info["time_s"], 0.3)
        assert np.all(np.abs(info["cte_m"]) < 0.1)
    finally:
        envs.close()


def test_make_vec_async_features():
    envs = gym.make_vec("agritwin/RowFollow-v0", num_envs=2, vectorization_mode="async", obs="features")
    try:
        obs, info = envs.reset(seed=5)
        assert obs.shape == (2, 5) and obs.dtype == np.float32
        obs, *_ = envs.step(np.zeros((2, 2), dtype=np.float32))
        assert envs.single_observation_space.contains(obs[0])
        assert len(info["guidance"]) == 2
    finally:
        envs.close()
