"""`agritwin/RowFollow-v0`: one robot follows one crop row in a procedurally generated field."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agritwin.config import SCENARIOS_DIR
from agritwin.config import deep_merge
from agritwin.envs.params import (OBS_MODES, ActionParams, EnvError, FeatureParams, RewardParams, StartParams,
                                  VarietyParams)
from agritwin.envs.rowband import RowBand, RowBandParams, row_half_width_m
from agritwin.hal.samples import TruthState
from agritwin.hal.sim_direct import DirectEncoders
from agritwin.hal.sim_encoders import SimEncoderParams
from agritwin.sim.crop_damage import CropDamage
from agritwin.perception.guidance import NO_GUIDANCE
from agritwin.robot.mission import Mission
from agritwin.robot.odometry import WheelOdometer
from agritwin.robot.vision import camera_guidance
from agritwin.runner.onboard import drive_geometry
from agritwin.runner.schedule import TickSchedule
from agritwin.runner.simrun import build_missions
from agritwin.scenario import Scenario, control_params, load_scenario
from agritwin.sim.setup import believed_start_pose, build_sim
from agritwin.sim.world import robot_ground_transform
from agritwin.types import Frame, Pose2D, RowGuidance

DEFAULT_SCENARIO = "straight"
N_FEATURES = 5


def resolve_scenario(scenario: str | Path) -> Path:
    """A scenario is a path to a YAML file, or the name of one in scenarios/ ("straight")."""
    given = Path(scenario)
    for path in (given, SCENARIOS_DIR / given, SCENARIOS_DIR / f"{given}.yaml"):
        if path.is_file():
            return path
    raise EnvError(f"scenario '{scenario}' not found (as a path, or a name in {SCENARIOS_DIR})")


class RowFollowEnv(gym.Env):
    """
    ## Description
    A four-wheel skid-steer weeding robot straddles a crop row in a procedurally generated field (PyBullet) and
    must drive along it to its end, keeping its wheels in the furrows either side of the row. The field, the
    lighting and the camera come from an agritwin scenario file; every `reset(seed=...)` generates a new field
    (rows, plant spacing and gaps, weeds, soil texture) from that seed. One step is one control period of the
    on-board loop (0.1 s at the default 10 Hz: 24 physics steps at 240 Hz). The camera runs at its own rate
    (15 fps): the observation is the latest frame the camera took, as the on-board code gets it.

    ## Action Space
    `Box(-1, 1, (2,), float32)`: `[steering, speed]`. steering × 1.5 rad/s is the commanded yaw rate (left > 0);
    speed maps linearly from [-1, 1] to [0, 1.0] m/s forward (0 → 0.5 m/s). Actions outside the box are clipped.
    The wheel motors saturate at 1.5 m/s rim speed, keeping the commanded curvature.

    ## Observation Space
    - `obs="image"`: `Box(0, 255, (300, 400, 3), uint8)`, the RGB camera frame (size from the scenario's camera:
      1.10 m above the ground, 30° from vertical, 45° vertical field of view).
    - `obs="features"`: `Box((5,), float32)` (bounds in `FeatureParams`, values clipped to them), what the navigation unit and the wheel encoders report:
      `[lateral_offset_m, heading_error_rad, confidence, speed_mps, yaw_rate_radps]`. lateral offset > 0: the
      row lies left of the robot; heading error > 0: the row points left of the robot's heading (both 0 with
      confidence 0 when no row is found); speed and yaw rate: the robot's measured forward and yaw velocity.

    ## Rewards
    Per step: 10 × metres gained along the row − 0.1 s × (20 × |cross-track error m| + 5 × |heading error rad|)
    − 2 per crop plant a wheel crushed during the step (weights in `RewardParams`). Errors are the true ones,
    against the row's centre-line.

    ## Starting State
    The scenario's start pose for the robot (`start_row`, `start_along_m`, `start_offset_m`, `start_heading_deg`),
    shifted by uniform draws in ±`start_offset_range_m` (default 0.15 m) across the row and
    ±`start_heading_range_deg` (default 10°), after the robot has settled on its wheels. By default each reset also
    draws scenario variety (`VarietyParams`): sine rows in half the episodes (amplitude 0.1–0.3 m, period 10–20 m,
    any phase), the gap fraction (0–0.25), the weed density (0–4 /m²) and the sun (elevation 25–80°, any azimuth);
    `env.episode_variety` says what was drawn. So driving straight does not solve the task. `variety=None` and
    both ranges 0 give the scenario as it is (as `agritwin run` drives it). `env.start_pose` is the pose the
    on-board side believes at the start (the planned row's start with the scenario's nominal offsets), not the truth.

    ## Episode End
    Terminated when the robot leaves its row band: more than half a row spacing (0.375 m) from the centre-line, so
    that its wheels run on the neighbouring rows, or past the row's end (the row is done: `info["row_completed"]`).
    Truncated when the scenario's `duration_s` is up, and by the `TimeLimit` wrapper of `gymnasium.make` at
    `max_episode_steps` (registered: 800 steps = 80 s, the duration of the default scenario; pass
    `max_episode_steps=` to `gymnasium.make` for another limit).

    `info`: `cte_m` (true signed cross-track error, > 0 left of the row), `heading_error_rad`, `along_m`,
    `row_length_m`, `time_s`, `frame_stamp_s` (when the observed frame was taken), `odom_x_m`, `odom_y_m`,
    `odom_yaw_rad` (wheel odometry from the simulated encoders, as the on-board robot integrates it), `plants_damaged` (so far), `row_completed`, and with `obs="features"`
    `guidance` (the navigation unit's full `RowGuidance`, including `crop_ahead_m`).

    ## Arguments
    ```python
    import gymnasium, agritwin
    env = gymnasium.make("agritwin/RowFollow-v0", scenario="straight", obs="image", robot_id=None,
                         start_offset_range_m=0.15, start_heading_range_deg=10.0, variety=VarietyParams(),
                         render_mode=None)
    ```
    `scenario`: a scenario YAML path or a name in scenarios/ (default "straight"); `obs`: "image" or "features";
    `robot_id`: which of the scenario's robots (default the first; the others are left out); the start ranges
    as above; `render_mode`: None or "rgb_array" (the last camera frame). `agritwin.envs.baseline_policy(env)` is
    the shipped navigation unit + on-board controller as a policy.

    ## Version History
    - v0: initial version; the start randomisation and the scenario variety are on by default (issue 21).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario: str | Path = DEFAULT_SCENARIO, obs: str = "image", *, robot_id: str | None = None,
                 start_offset_range_m: float = StartParams.offset_range_m,
                 start_heading_range_deg: float = StartParams.heading_range_deg,
                 variety: VarietyParams | None = VarietyParams(),
                 render_mode: str | None = None, action_params: ActionParams = ActionParams(),
                 reward_params: RewardParams = RewardParams(), band_params: RowBandParams = RowBandParams(),
                 feature_params: FeatureParams = FeatureParams()):
        if obs not in OBS_MODES:
            raise EnvError(f"obs must be one of {', '.join(OBS_MODES)}, got {obs!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.scenario_path = resolve_scenario(scenario)
        scen, self.field_spec = load_scenario(self.scenario_path)
        ids = [r.id for r in scen.robots]
        robot_id = ids[0] if robot_id is None else robot_id
        if robot_id not in ids:
            raise EnvError(f"{self.scenario_path}: no robot '{robot_id}' (robots: {', '.join(ids)})")
        spec = next(r for r in scen.robots if r.id == robot_id)
        # The environment is about one row: the robot alone, on its start row only.
        self.scenario: Scenario = scen.model_copy(update={"robots": [spec.model_copy(update={"rows": None})]})
        self.robot_id = robot_id
        self.obs_mode = obs
        self.render_mode = render_mode
        self.control_params = control_params(self.scenario, source=self.scenario_path)
        self.action_params, self.reward_params, self.band_params = action_params, reward_params, band_params
        self.feature_params = feature_params
        self.start_params = StartParams(start_offset_range_m, start_heading_range_deg)
        self.variety = variety
        self.episode_variety: dict[str, float] = {}
        self.dt_s = 1.0 / self.control_params.rate_hz
        self.camera_model = self.scenario.camera.model()
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        if obs == "image":
            cam = self.scenario.camera
            self.observation_space = gym.spaces.Box(0, 255, shape=(cam.height_px, cam.width_px, 3), dtype=np.uint8)
        else:
            fp = feature_params
            high = np.array([fp.offset_limit_m, math.pi / 2, 1.0, fp.speed_limit_mps, fp.yaw_rate_limit_radps],
                            dtype=np.float32)
            low = -high
            low[2] = 0.0  # confidence
            self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._setup = None
        self.mission: Mission | None = None
        self.start_pose: Pose2D | None = None
        self.sim_seed: int | None = None
        self.episode = 0

    # --- episode ----------------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """seed: the field's seed (the same seed as `agritwin run --seed` gives the same field); without one, a
        seed is drawn from the environment's generator."""
        super().reset(seed=seed)
        self.close()
        self.sim_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        scenario, field_spec = self._varied(self._start_scenario())
        self._setup = build_sim(scenario, field_spec, seed=self.sim_seed)
        s = self._setup
        self._robot = s.robots[self.robot_id]
        self._camera = s.cameras[self.robot_id]
        # What the on-board side (odometry, the baseline's loop) believes: the planned row's start with the
        # scenario's nominal offsets; the random start draw and the sowing error are the world's, unknown to it.
        self.start_pose = believed_start_pose(s.field, self.scenario.robots[0])
        self.mission = build_missions(scenario, s.field)[self.robot_id]
        leg = self.mission.legs[0]
        # The band scores against the row as planted (the truth); the mission's leg is the farm's map of it.
        self.band = RowBand(s.field.rows[leg.row_id].centerline, half_width_m=row_half_width_m(s.field, self.band_params),
                            params=self.band_params)
        self._damage = CropDamage(s.field, self._robot.wheel_contact_points())
        self._t0 = s.world.time_s
        self._t = 0.0
        # The wheel encoders as the runner's HAL has them (50 Hz counts), integrated as the on-board robot does.
        self._encoders = DirectEncoders(SimEncoderParams(wheel_radius_m=self._robot.params.wheel_radius_m))
        self._odometer = WheelOdometer(drive_geometry(self._robot), self.start_pose)
        self._schedule = TickSchedule.from_rates(camera_fps=self.scenario.camera.fps,
                                                 control_rate_hz=self.control_params.rate_hz)
        self._frame: Frame | None = None
        self._cam_tick = None
        self._guidance: tuple[float, RowGuidance] | None = None
        self.episode += 1
        self._tick()
        self._state = self.band.state(self._robot.pose())
        return self._observation(), self._info(new_damage=0)

    def _start_scenario(self) -> Scenario:
        sp = self.start_params
        spec = self.scenario.robots[0]
        if sp.offset_range_m == 0.0 and sp.heading_range_deg == 0.0:
            return self.scenario
        d_off, d_head = self.np_random.uniform(-1.0, 1.0, size=2) * (sp.offset_range_m, sp.heading_range_deg)
        # Kept inside what a scenario file may say (RobotSpec's bounds).
        moved = spec.model_copy(update={"start_offset_m": float(np.clip(spec.start_offset_m + d_off, -1.0, 1.0)),
                                        "start_heading_deg": float(np.clip(spec.start_heading_deg + d_head, -45, 45))})
        return self.scenario.model_copy(update={"robots": [moved]})

    def _varied(self, scenario: Scenario):
        """The episode's field and lighting: the scenario's, with VarietyParams' draws when variety is on."""
        v = self.variety
        if v is None:
            return scenario, self.field_spec
        from agritwin.sim.field_spec import FieldSpec
        from agritwin.sim.lighting import LightingSpec

        rng = self.np_random
        rows: dict[str, Any] = {}
        if rng.uniform() < v.sine_fraction:
            rows = {"shape": "sine", "amplitude_m": float(rng.uniform(*v.amplitude_range_m)),
                    "period_m": float(rng.uniform(*v.period_range_m)), "phase_deg": float(rng.uniform(0, 360))}
        overrides = {"rows": rows, "plants": {"gap_fraction": float(rng.uniform(*v.gap_fraction_range))},
                     "weeds": {"density_per_m2": float(rng.uniform(*v.weed_density_range_per_m2))}}
        field_spec = FieldSpec.model_validate(deep_merge(self.field_spec.model_dump(), overrides))
        lighting = LightingSpec.model_validate({**scenario.lighting.model_dump(),
                                                "sun_elevation_deg": float(rng.uniform(*v.sun_elevation_range_deg)),
                                                "sun_azimuth_deg": float(rng.uniform(*v.sun_azimuth_range_deg))})
        self.episode_variety = {**{f"rows.{k}": x for k, x in rows.items() if k != "shape"},
                                "rows.sine": float(bool(rows)),
                                "plants.gap_fraction": overrides["plants"]["gap_fraction"],
                                "weeds.density_per_m2": overrides["weeds"]["density_per_m2"],
                                "sun_elevation_deg": lighting.sun_elevation_deg,
                                "sun_azimuth_deg": lighting.sun_azimuth_deg}
        return scenario.model_copy(update={"lighting": lighting}), field_spec

    def step(self, action):
        if self._setup is None:
            raise EnvError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        if a.shape != (2,) or not np.isfinite(a).all():
            raise EnvError(f"action must be 2 finite numbers, got {action!r}")
        speed, yaw_rate = action_to_command(a, self.action_params)
        self._robot.set_velocity_command(speed, yaw_rate)
        before = self._state
        while True:
            self._setup.world.step()
            self._t = self._setup.world.time_s - self._t0
            wheels = self._robot.wheel_odometry()
            # The encoders count wheel turns only: the pose fields are not read.
            self._encoders.feed(TruthState(stamp_s=self._t, x_m=0.0, y_m=0.0, yaw_rad=0.0,
                                           left_wheel_m=wheels.left_distance_m, right_wheel_m=wheels.right_distance_m))
            if self._tick():
                break
        self._odometer.update(self._encoders.read())
        pose = self._robot.pose()
        self._state = st = self.band.state(pose)
        new_damage = self._damage.update(np.array([pose.x_m, pose.y_m]), self._robot.wheel_contact_points())
        rp = self.reward_params
        reward = (rp.progress_per_m * (st.along_m - before.along_m)
                  - self.dt_s * (rp.cross_track_per_m_s * abs(st.cte_m) + rp.heading_per_rad_s * abs(st.heading_error_rad))
                  - rp.per_damaged_plant * new_damage)
        terminated = self.band.left_sideways(st) or self.band.past_end(st)
        truncated = self._schedule.ended(self._t, self.scenario.duration_s)
        return self._observation(), float(reward), bool(terminated), bool(truncated), self._info(new_damage)

    def _tick(self) -> bool:
        """The camera's and the loop's ticks at the current time, on the runner's schedule; True on a control tick."""
        if self._schedule.camera_due(self._t):
            # The tick before's pose too: a frame's motion blur comes from it (agritwin.sim.camera).
            before = self._cam_tick[1] if self._cam_tick is not None else None
            self._cam_tick = (self._t, robot_ground_transform(self._setup.world, self._robot), before)
        return self._schedule.control_due(self._t)

    # --- what the agent gets ------------------------------------------------------------------------------------

    def frame(self) -> Frame:
        """The camera's latest frame, rendered on first use (from the pose of its tick)."""
        stamp, pose_t, before = self._cam_tick
        if self._frame is None or self._frame.stamp_s != stamp:
            self._frame = Frame(rgb=self._camera.render(pose_t, stamp_s=stamp, t_world_robot_before=before),
                                stamp_s=stamp, camera_id=self.robot_id)
        return self._frame

    def guidance(self) -> RowGuidance:
        """The navigation unit on the latest frame (computed once per frame)."""
        frame = self.frame()
        if self._guidance is None or self._guidance[0] != frame.stamp_s:
            self._guidance = (frame.stamp_s, camera_guidance(frame, self.camera_model))
        return self._guidance[1]

    def _observation(self) -> np.ndarray:
        if self.obs_mode == "image":
            return self.frame().rgb
        g = self.guidance()
        v = self._robot.velocity()
        feats = np.array([g.lateral_offset_m, g.heading_error_rad, g.confidence, v.forward_mps, v.yaw_rate_radps])
        if not np.isfinite(feats[:3]).all():  # the navigation unit found no usable row
            feats[:3] = (NO_GUIDANCE.lateral_offset_m, NO_GUIDANCE.heading_error_rad, NO_GUIDANCE.confidence)
        space = self.observation_space
        return np.clip(feats, space.low, space.high).astype(np.float32)

    def _info(self, new_damage: int) -> dict[str, Any]:
        odom = self._odometer.pose
        st = self._state
        info = {"cte_m": st.cte_m, "heading_error_rad": st.heading_error_rad, "along_m": st.along_m,
                "row_length_m": self.band.length_m, "time_s": self._t, "frame_stamp_s": self._cam_tick[0],
                "odom_x_m": odom.x_m, "odom_y_m": odom.y_m, "odom_yaw_rad": odom.yaw_rad,
                "plants_damaged": len(self._damage.damaged), "new_damage": new_damage,
                "row_completed": self.band.past_end(st), "sim_seed": self.sim_seed}
        if self.obs_mode == "features":
            info["guidance"] = self.guidance()
        return info

    def render(self):
        if self.render_mode == "rgb_array" and self._setup is not None:
            return self.frame().rgb.copy()
        return None

    def close(self) -> None:
        if self._setup is not None:
            self._setup.close()
            self._setup = None


def action_to_command(action: np.ndarray, params: ActionParams) -> tuple[float, float]:
    """Normalised [steering, speed] → (speed m/s, yaw rate rad/s)."""
    steer, speed = (float(x) for x in np.clip(action, -1.0, 1.0))
    return (speed + 1.0) / 2.0 * params.max_speed_mps, steer * params.max_yaw_rate_radps


def command_to_action(speed_mps: float, yaw_rate_radps: float, params: ActionParams) -> np.ndarray:
    """(speed m/s, yaw rate rad/s) → the normalised action, clipped to the box."""
    a = np.array([yaw_rate_radps / params.max_yaw_rate_radps, 2.0 * speed_mps / params.max_speed_mps - 1.0])
    return np.clip(a, -1.0, 1.0).astype(np.float32)

