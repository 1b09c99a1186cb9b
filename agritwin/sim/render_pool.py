"""Camera rendering in worker processes: each holds a copy of the static field and the robots' bodies, receives
the robots' poses and renders the frames of the cameras it owns.

Rendering N cameras is what a multi-robot run costs; physics, perception and control stay in the main process.
A frame is a function of its pose, stamp and camera's noise key only (agritwin.sim.camera), so a worker's copy
of a camera renders exactly the frames the main process would: a run with a pool is deterministic. Robot bodies in the workers are placed at
the reported base poses (their wheels do not turn there: a few pixels of wheel may differ from a one-process run).
Workers are started with the "spawn" method: forking a process that holds a PyBullet client is not safe.
"""

from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.errors import AgritwinError
from agritwin.sim.appearance import Appearance
from agritwin.sim.camera import CameraParams, SimCamera
from agritwin.sim.field import FieldModel
from agritwin.sim.lighting import LightingSpec

# A worker that does not answer in this long is dead (a frame takes milliseconds).
REPLY_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class CameraJob:
    """What a worker needs to own one camera: its model and params, its noise key, its robot's URDF."""

    robot_id: str
    model: CameraModel
    params: CameraParams
    noise_key: tuple[int, int]
    urdf_path: str
    spawn_z_m: float


def _worker(conn, field: FieldModel, lighting: LightingSpec, appearance: Appearance | None, jobs: list[CameraJob],
            all_robots: list[tuple[str, str, float]]):
    import signal

    from agritwin.sim._pybullet import p
    from agritwin.sim.world import World

    # Ctrl-C reaches the whole process group; the main process decides when the run stops and closes the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    world = World(field, lighting, appearance=appearance)
    bodies = {rid: p.loadURDF(urdf, [0, 0, z], physicsClientId=world.client) for rid, urdf, z in all_robots}
    cameras = {j.robot_id: SimCamera(world, j.model, params=j.params, noise_key=j.noise_key) for j in jobs}
    try:
        while True:
            msg = conn.recv()
            if msg is None:
                break
            robot_id, t_world_robot, base_poses, stamp_s, before = msg
            for rid, (pos, orn) in base_poses.items():
                p.resetBasePositionAndOrientation(bodies[rid], pos, orn, physicsClientId=world.client)
            conn.send((robot_id, cameras[robot_id].render(t_world_robot, stamp_s=stamp_s,
                                                          t_world_robot_before=before)))
    finally:
        world.close()


class RenderPool:
    def __init__(self, field: FieldModel, lighting: LightingSpec, jobs: list[CameraJob], *, workers: int,
                 appearance: Appearance | None = None) -> None:
        if workers < 1:
            raise AgritwinError(f"render workers: need at least 1, got {workers}")
        ctx = mp.get_context("spawn")
        all_robots = [(j.robot_id, j.urdf_path, j.spawn_z_m) for j in jobs]
        n = min(workers, len(jobs))
        self._owner: dict[str, int] = {j.robot_id: i % n for i, j in enumerate(jobs)}
        self._conns, self._procs = [], []
        for w in range(n):
            parent, child = ctx.Pipe()
            mine = [j for j in jobs if self._owner[j.robot_id] == w]
            proc = ctx.Process(target=_worker, args=(child, field, lighting, appearance, mine, all_robots), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        self._pending: dict[str, int] = {}
        self._early: dict[str, np.ndarray] = {}  # frames that arrived while another camera's was awaited

    def submit(self, robot_id: str, t_world_robot: np.ndarray, base_poses: dict, *, stamp_s: float,
               t_world_robot_before: np.ndarray | None = None) -> None:
        """Ask for the frame at stamp_s (SimCamera.render's arguments); several may be in flight, one per camera.
        A frame never collected is dropped when the next one is asked for."""
        if robot_id in self._pending:
            self.collect(robot_id)
        w = self._owner[robot_id]
        self._conns[w].send((robot_id, t_world_robot, base_poses, stamp_s, t_world_robot_before))
        self._pending[robot_id] = w

    def collect(self, robot_id: str) -> np.ndarray:
        """The requested frame of robot_id (blocks until it is rendered). Replies of one worker come in order."""
        w = self._pending.pop(robot_id)
        if robot_id in self._early:
            return self._early.pop(robot_id)
        conn = self._conns[w]
        while True:
            if not conn.poll(REPLY_TIMEOUT_S):
                raise AgritwinError(f"render worker {w} did not answer in {REPLY_TIMEOUT_S:.0f} s")
            rid, rgb = conn.recv()
            if rid == robot_id:
                return rgb
            self._early[rid] = rgb

    def close(self) -> None:
        for conn in self._conns:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for proc in self._procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
        self._conns, self._procs = [], []
