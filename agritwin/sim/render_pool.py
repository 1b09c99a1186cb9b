"""Camera rendering in worker processes: each holds a copy of the static field and the robots' bodies, receives
the robots' poses and renders the frames of the cameras it owns.

Rendering N cameras is what a multi-robot run costs; physics, perception and control stay in the main process.
A frame is a function of its pose, stamp and camera's noise key only (agritwin.sim.camera), so a worker's copy
of a camera renders exactly the frames the main process would: a run with a pool is deterministic. Robot bodies in the workers are placed at
the reported base poses (their wheels do not turn there: a few pixels of wheel may differ from a one-process run).
Workers are started with the "spawn" method: forking a process that holds a PyBullet client is not safe.

Frames travel through one shared-memory buffer per camera (a file in /dev/shm mapped by both sides), not through
the pipe: the pipe carries only the request and a one-line reply, where a pickled frame cost a copy and a
serialisation on each side. One buffer per camera suffices because a camera has at most one frame in flight (a
new request first collects the previous one). The pool waits for every worker to have built its world before
it returns, so a run's clock starts with the workers ready, as it starts after the main world is built.
OpenCV runs single-threaded in a worker: the workers and the main process already share the cores.

A worker with no request waiting makes the ground tiles its cameras will see next (under the footprint
PREFETCH_AHEAD_M ahead of each one's newest pose): a tile is a function of its grid cell only, so making it
early changes no frame, and the main process is then stepping physics or perceiving, not waiting for it.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import tempfile
from dataclasses import dataclass

import numpy as np

from agritwin.camera_model import CameraModel
from agritwin.errors import AgritwinError
from agritwin.sim.appearance import Appearance
from agritwin.sim.camera import CameraParams, SimCamera
from agritwin.sim.field import FieldModel
from agritwin.sim.lighting import LightingSpec

# A worker that does not answer in this long is dead (a frame takes milliseconds, building its world seconds;
# a loaded machine stretches both).
REPLY_TIMEOUT_S = 60.0
START_TIMEOUT_S = 300.0
# How far ahead of a camera's newest pose a worker makes ground tiles while it waits: the footprint 1 m on (the
# robots drive ≤ 1 m/s), not more, since tiles made ahead of where a run ends are work nobody reads.
PREFETCH_AHEAD_M = 1.0
READY = "ready"
# Shared memory as files here where the system has it (Linux); elsewhere the temporary directory's files.
SHM_DIR = "/dev/shm"


@dataclass(frozen=True)
class CameraJob:
    """What a worker needs to own one camera: its model and params, its noise key, its robot's URDF."""

    robot_id: str
    model: CameraModel
    params: CameraParams
    noise_key: tuple[int, int]
    urdf_path: str
    spawn_z_m: float


def frame_buffer(path: str, model: CameraModel, *, create: bool) -> np.memmap:
    """The H×W×3 uint8 frame buffer of one camera, mapped from the file at path (made, zeroed, when create)."""
    shape = (model.height_px, model.width_px, 3)
    return np.memmap(path, dtype=np.uint8, mode="w+" if create else "r+", shape=shape)


def _worker(conn, field: FieldModel, lighting: LightingSpec, appearance: Appearance | None, jobs: list[CameraJob],
            all_robots: list[tuple[str, str, float]], buffers: dict[str, str]):
    import signal

    import cv2

    from agritwin.sim._pybullet import p
    from agritwin.sim.world import World

    # Ctrl-C reaches the whole process group; the main process decides when the run stops and closes the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    cv2.setNumThreads(1)
    world = World(field, lighting, appearance=appearance)
    bodies = {rid: p.loadURDF(urdf, [0, 0, z], physicsClientId=world.client) for rid, urdf, z in all_robots}
    cameras = {j.robot_id: SimCamera(world, j.model, params=j.params, noise_key=j.noise_key) for j in jobs}
    out = {j.robot_id: frame_buffer(buffers[j.robot_id], j.model, create=False) for j in jobs}
    conn.send(READY)
    ahead: list[tuple[int, int]] = []  # tiles to make while no request waits
    try:
        while True:
            if ahead and not conn.poll(0):
                world.ground.tile(*ahead.pop())
                continue
            msg = conn.recv()
            if msg is None:
                break
            robot_id, t_world_robot, base_poses, stamp_s, before = msg
            for rid, (pos, orn) in base_poses.items():
                p.resetBasePositionAndOrientation(bodies[rid], pos, orn, physicsClientId=world.client)
            out[robot_id][:] = cameras[robot_id].render(t_world_robot, stamp_s=stamp_s, t_world_robot_before=before)
            conn.send(robot_id)
            ahead = sorted(set(ahead) | tiles_ahead(cameras[robot_id], t_world_robot, world.ground.params.tile_m))
    finally:
        world.close()


def tiles_ahead(camera: SimCamera, t_world_robot: np.ndarray, tile_m: float) -> set[tuple[int, int]]:
    """Ground tiles (grid cells) under the camera's footprint if the robot were PREFETCH_AHEAD_M further along its
    heading (on the plane z = 0: on terrain an approximation, which only makes a tile early or needlessly)."""
    t = t_world_robot.copy()
    t[:3, 3] += t[:3, 0] * PREFETCH_AHEAD_M
    eye, r_wc = camera.pose_world(t)
    fp, _ = camera.footprint_world(eye, r_wc)
    lo = np.floor(fp.min(axis=0) / tile_m).astype(int)
    hi = np.floor(fp.max(axis=0) / tile_m).astype(int)
    return {(tx, ty) for tx in range(lo[0], hi[0] + 1) for ty in range(lo[1], hi[1] + 1)}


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
        self._dir = tempfile.mkdtemp(prefix="agritwin-frames-", dir=SHM_DIR if os.path.isdir(SHM_DIR) else None)
        paths = {j.robot_id: os.path.join(self._dir, f"{k}.rgb") for k, j in enumerate(jobs)}
        self._buffers = {j.robot_id: frame_buffer(paths[j.robot_id], j.model, create=True) for j in jobs}
        try:
            for w in range(n):
                parent, child = ctx.Pipe()
                mine = [j for j in jobs if self._owner[j.robot_id] == w]
                proc = ctx.Process(target=_worker, args=(child, field, lighting, appearance, mine, all_robots, paths),
                                   daemon=True)
                proc.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(proc)
            for w in range(len(self._conns)):
                if self._receive(w, timeout_s=START_TIMEOUT_S) != READY:
                    raise AgritwinError(f"render worker {w} did not start")
        except BaseException:
            self.close()
            raise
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
        while True:
            rid = self._receive(w)
            # A copy: the buffer is the camera's next frame's once it is asked for.
            frame = np.array(self._buffers[rid])
            if rid == robot_id:
                return frame
            self._early[rid] = frame

    def _receive(self, w: int, *, timeout_s: float = REPLY_TIMEOUT_S):
        conn = self._conns[w]
        try:
            if not conn.poll(timeout_s):
                raise AgritwinError(f"render worker {w} did not answer in {timeout_s:.0f} s")
            return conn.recv()
        except (EOFError, OSError) as e:
            raise AgritwinError(f"render worker {w} died ({e.__class__.__name__})") from None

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
        self._buffers = {}
        if self._dir is not None:
            for name in os.listdir(self._dir):
                os.unlink(os.path.join(self._dir, name))
            os.rmdir(self._dir)
            self._dir = None
