"""agritwin: a simulation-first digital twin of vision-guided weeding robots."""

__version__ = "0.1.0"

# Gymnasium environments: string entry points, so `import agritwin` loads neither PyBullet nor the simulator.
import gymnasium as _gymnasium  # noqa: E402

if "agritwin/RowFollow-v0" not in _gymnasium.registry:
    # 800 steps of 0.1 s: the default scenario's (scenarios/straight.yaml) 80 s duration.
    _gymnasium.register(id="agritwin/RowFollow-v0", entry_point="agritwin.envs.row_follow:RowFollowEnv",
                        max_episode_steps=800)
