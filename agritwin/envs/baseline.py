"""The shipped navigation unit + on-board loop as a policy of RowFollow-v0, to compare learned policies with.

`baseline_policy(env)` wraps `agritwin.robot.loop.OnboardLoop` as the runner drives it: each step the loop gets the
control time, the camera's latest frame (with the time it was taken) and the wheel-odometry pose, all from the
step's observation and info; its command is mapped to the normalised action. With `obs="image"` the loop runs the
navigation unit on the observed image itself; with `obs="features"` it takes the navigation unit's result the
environment computed on the same frame (`info["guidance"]`). A new loop is built at every reset, from the
episode's mission, camera and start pose.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.envs.params import EnvError
from agritwin.envs.row_follow import RowFollowEnv, command_to_action
from agritwin.robot.control import Command
from agritwin.robot.loop import OnboardLoop
from agritwin.robot.vision import camera_guidance
from agritwin.types import Frame, Pose2D, RowGuidance

# Features mode: the loop needs a Frame for its timestamp only; the pixels stay with the environment.
_NO_PIXELS = np.zeros((0, 0, 3), dtype=np.uint8)


class BaselinePolicy:
    """policy(obs, info) -> action (float32, shape (2,)). `last_command` is the loop's last Command."""

    def __init__(self, env):
        unwrapped = getattr(env, "unwrapped", env)
        if not isinstance(unwrapped, RowFollowEnv):
            raise EnvError(f"baseline_policy needs an agritwin RowFollow environment, got {type(unwrapped).__name__}")
        self._env = unwrapped
        self._episode: int | None = None
        self._loop: OnboardLoop | None = None
        self._guidance: RowGuidance | None = None
        self.last_command: Command | None = None

    def _start_episode(self) -> None:
        env = self._env
        guidance_fn = camera_guidance if env.obs_mode == "image" else self._given_guidance
        self._loop = OnboardLoop(env.mission, env.camera_model, env.start_pose, params=env.control_params,
                                 guidance_fn=guidance_fn)
        self._episode = env.episode

    def _given_guidance(self, frame: Frame, camera: CameraModel, prior: RowGuidance | None = None) -> RowGuidance:
        return self._guidance

    def __call__(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        env = self._env
        if env.mission is None:
            raise EnvError("reset() the environment before asking the baseline policy for an action")
        if self._episode != env.episode:
            self._start_episode()
        odom = Pose2D(info["odom_x_m"], info["odom_y_m"], info["odom_yaw_rad"])
        if env.obs_mode == "image":
            frame = Frame(rgb=obs, stamp_s=info["frame_stamp_s"], camera_id=env.robot_id)
        else:
            self._guidance = info["guidance"]
            frame = Frame(rgb=_NO_PIXELS, stamp_s=info["frame_stamp_s"], camera_id=env.robot_id)
        cmd = self._loop.step(info["time_s"], frame, odom)
        self.last_command = cmd
        return command_to_action(cmd.speed_mps, cmd.yaw_rate_radps, env.action_params)


def baseline_policy(env) -> BaselinePolicy:
    """The shipped perception + controller as a callable `policy(obs, info) -> action` for this environment."""
    return BaselinePolicy(env)
