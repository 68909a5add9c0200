"""The robot's simulated sensors on a MuJoCo world: the base laser and the head RGB-D camera.

Pure functions of (model, data): the bridge node calls them from its loops, the tests and the
snapshot tool call them directly. Numbers from robot.md §5.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim_bridge.constants import LASER_GEOM_GROUPS
from sim_bridge.tiago import CAMERA_FX, CAMERA_HEIGHT, CAMERA_NAME, CAMERA_WIDTH, LASER_SITE


@dataclass(frozen=True)
class LaserSpec:
    """SICK TiM571 as TIAGo's simulation has it."""

    beams: int = 666
    angle_min: float = -1.9199
    angle_max: float = 1.9199
    range_min: float = 0.05
    range_max: float = 25.0
    rate_hz: float = 10.0

    @property
    def angle_increment(self) -> float:
        return (self.angle_max - self.angle_min) / (self.beams - 1)

    @property
    def angles(self) -> np.ndarray:
        return np.linspace(self.angle_min, self.angle_max, self.beams)


class LaserScanner:
    """Casts the laser's beams from ``base_laser`` against the world (never the robot)."""

    def __init__(self, model: mujoco.MjModel, spec: LaserSpec | None = None) -> None:
        self.model = model
        self.spec = spec or LaserSpec()
        self._site = model.site(LASER_SITE).id
        angles = self.spec.angles
        self._local_dirs = np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
        self._geomgroup = np.array(LASER_GEOM_GROUPS, dtype=np.uint8)
        self._geomid = np.zeros(self.spec.beams, dtype=np.int32)
        self._dist = np.zeros(self.spec.beams)

    def scan(
        self, data: mujoco.MjData, noise_stddev: float = 0.0, rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """Ranges in metres, beam i at angle_min + i * increment; ``inf`` where nothing is hit
        within range_max, readings below range_min reported as ``inf`` too (as the driver)."""
        origin = data.site_xpos[self._site].copy()
        rotation = data.site_xmat[self._site].reshape(3, 3)
        directions = (self._local_dirs @ rotation.T).reshape(-1).copy()
        mujoco.mj_multiRay(
            self.model,
            data,
            origin,
            directions,
            self._geomgroup,
            True,
            -1,
            self._geomid,
            self._dist,
            None,
            self.spec.beams,
            self.spec.range_max,
        )
        ranges = self._dist.copy()
        hit = ranges >= 0.0
        if noise_stddev > 0.0:
            rng = rng or np.random.default_rng()
            ranges[hit] += rng.normal(0.0, noise_stddev, int(hit.sum()))
        ranges[~hit] = np.inf
        ranges[(ranges < self.spec.range_min) | (ranges > self.spec.range_max)] = np.inf
        return ranges


def camera_matrix(
    width: int = CAMERA_WIDTH, height: int = CAMERA_HEIGHT, fovy_deg: float | None = None
) -> np.ndarray:
    """The pinhole K of a MuJoCo camera (square pixels, principal point at the centre)."""
    fy = CAMERA_FX if fovy_deg is None else height / 2.0 / np.tan(np.radians(fovy_deg) / 2.0)
    return np.array([[fy, 0.0, (width - 1) / 2.0], [0.0, fy, (height - 1) / 2.0], [0, 0, 1.0]])


class _ColourAndDepthRenderer(mujoco.Renderer):
    """mujoco.Renderer with one more mode: the colour image and the depth buffer of the same
    pass. Its depth mode draws the scene a second time (flat colours, for the depth alone); a
    frame that needs both then costs two passes where one holds both buffers."""

    def colour_and_depth(self) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8 and depth along the optical axis (H, W) float32 in metres, of
        the scene last updated, as ``render`` returns them in its two modes."""
        if self._gl_context:
            self._gl_context.make_current()
        rgb = np.empty((self._height, self._width, 3), np.uint8)
        buffer = np.empty((self._height, self._width), np.float32)
        mujoco.mjr_render(self._rect, self._scene, self._mjr_context)
        mujoco.mjr_readPixels(rgb, buffer, self._rect, self._mjr_context)
        if self._gl_context:  # EGL and OSMesa images come bottom row first
            rgb, buffer = np.flipud(rgb), np.flipud(buffer)
        return np.ascontiguousarray(rgb), self._metric(buffer)

    def _metric(self, buffer: np.ndarray) -> np.ndarray:
        """Metres from the (reversed-Z) depth buffer: the perspective projection's inverse
        with MuJoCo's clipping planes, in float32 coefficients as glFrustum has them."""
        if self._scene.camera[0].orthographic:
            raise ValueError("an orthographic camera's depth is not supported")
        extent = self._model.stat.extent
        far = np.float32(self._model.vis.map.zfar * extent)
        near = np.float32(self._model.vis.map.znear * extent)
        c = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)
        d = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))
        return (d / (buffer.astype(np.float64) + c)).astype(np.float32)


class CameraRenderer:
    """Renders the head camera's RGB and depth images (one GL context: use it from one thread).

    The K matrix returned by :meth:`intrinsics` is computed from the camera's own ``fovy`` in
    the compiled model, so camera_info matches the rendering exactly.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int = CAMERA_WIDTH,
        height: int = CAMERA_HEIGHT,
        camera: str = CAMERA_NAME,
    ) -> None:
        self.model = model
        self.width, self.height = width, height
        self.camera = camera
        self._renderer = _ColourAndDepthRenderer(model, height, width)
        self._fovy = float(model.cam(camera).fovy[0])

    def intrinsics(self) -> np.ndarray:
        return camera_matrix(self.width, self.height, self._fovy)

    def rgb(self, data: mujoco.MjData) -> np.ndarray:
        self._renderer.disable_depth_rendering()
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render().copy()

    def depth(self, data: mujoco.MjData) -> np.ndarray:
        """Depth along the optical axis in metres (float32)."""
        self._renderer.enable_depth_rendering()
        self._renderer.update_scene(data, camera=self.camera)
        depth = self._renderer.render().astype(np.float32)
        self._renderer.disable_depth_rendering()
        return depth

    def rgb_and_depth(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Both images of one instant from one pass, a third cheaper than ``rgb`` and then
        ``depth``: the same pixels, but where the sky box is (its depth, beyond any range the
        camera measures, where ``depth`` has the far plane's)."""
        self._renderer.disable_depth_rendering()
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.colour_and_depth()

    def close(self) -> None:
        self._renderer.close()
