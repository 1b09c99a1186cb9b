"""The twin's camera view of any robot: the mirror's PyBullet copy of the field (agritwin.sim.twin_world) with every
robot placed at its last reported pose, rendered from the chosen robot's camera, the detected rows drawn on it.

PyBullet is used from one thread only: the server hands each request to this object's single worker thread.
The world is built on the first request (a server without camera requests never loads PyBullet).
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

from agritwin.camera_model import CameraModel
from agritwin.fleet.mirror.frames import FrameParams, rows_jpeg
from agritwin.sim.field import FieldModel
from agritwin.sim.lighting import LightingSpec
from agritwin.types import Pose2D


class TwinCamera:
    def __init__(self, field: FieldModel, lighting: LightingSpec, camera: CameraModel, *,
                 frame: FrameParams = FrameParams()) -> None:
        self.field, self.lighting, self.camera, self.frame = field, lighting, camera, frame
        self.executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="twin")
        self._world = None
        self._lock = threading.Lock()
        self.rendered = 0

    def view_jpeg(self, robot_id: str, poses: dict[str, Pose2D]) -> bytes:
        """Run in `executor`: place every robot, render robot_id's camera, draw the detected rows, encode."""
        with self._lock:
            if self._world is None:
                from agritwin.sim.twin_world import TwinWorld
                self._world = TwinWorld(self.field, self.lighting, self.camera, seed=self.field.seed)
            for rid, pose in poses.items():
                self._world.place(rid, pose)
            rgb = self._world.render(robot_id)
            self.rendered += 1
        return rows_jpeg(rgb, params=self.frame)

    def close(self) -> None:
        def shut() -> None:
            if self._world is not None:
                self._world.close()
                self._world = None
        self.executor.submit(shut).result()
        self.executor.shutdown(wait=True)
