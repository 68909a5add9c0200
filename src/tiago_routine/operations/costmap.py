"""The navigation costmap: the static map's walls, an obstacle layer marked and cleared by the
laser, and one marked by the depth camera (what the laser's plane misses: the pick-up table's
top), inflated by the robot's radius. Pure numpy/scipy; move_base feeds it.

Distances are metres to the nearest obstacle cell. Cells nearer than the robot's radius are
lethal (the footprint would overlap an obstacle); up to ``radius + inflation_margin`` they are
allowed at a high cost (so a start or goal near a table still plans), beyond that the cost
decays to zero at ``inflation_radius``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from tiago_routine.models.occupancy_grid import OccupancyGrid

NEAR_COST = 1.0  # cost inside the inflation margin (beyond it, < 1 and decaying)


@dataclass
class CostmapSettings:
    robot_radius: float = 0.275
    inflation_margin: float = 0.05
    inflation_radius: float = 0.8
    laser_obstacle_range: float = 4.0
    laser_clear_range: float = 5.0

    @classmethod
    def from_config(cls, config: dict) -> CostmapSettings:
        costmap = config["costmap"]
        return cls(
            robot_radius=float(config["robot"]["radius"]),
            inflation_margin=float(costmap["inflation_margin"]),
            inflation_radius=float(costmap["inflation_radius"]),
            laser_obstacle_range=float(costmap["laser_obstacle_range"]),
            laser_clear_range=float(costmap["laser_clear_range"]),
        )


class Costmap:
    """Layers on the static map's grid; call ``update`` after marking to refresh distances."""

    def __init__(self, static: OccupancyGrid, settings: CostmapSettings | None = None) -> None:
        self.grid = static
        self.settings = settings or CostmapSettings()
        self.static = static.occupied.copy()
        self.laser = np.zeros_like(self.static)
        self.camera = np.zeros_like(self.static)
        self.distance = np.zeros(self.static.shape)
        self.update()

    # --- layers ------------------------------------------------------------------------------
    def mark_laser(self, origin: tuple[float, float], points: np.ndarray) -> None:
        """One scan in the map frame: ``points`` (N, 2) are the beams' ends (inf/NaN rows are
        rays without a hit, given as the ray's end at the clearing range). Cells a ray crosses
        are cleared, hit cells within the obstacle range marked."""
        points = np.asarray(points, float).reshape(-1, 2)
        origin = np.asarray(origin, float)
        vectors = points - origin
        lengths = np.linalg.norm(vectors, axis=1)
        valid = np.isfinite(lengths) & (lengths > 1e-6)
        vectors, lengths = vectors[valid], lengths[valid]
        hit = lengths <= self.settings.laser_obstacle_range
        clear_to = np.minimum(lengths, self.settings.laser_clear_range) - self.grid.resolution
        step = self.grid.resolution / 2
        samples = np.arange(0.0, max(float(clear_to.max(initial=0.0)), 0.0), step)
        if samples.size and vectors.size:
            directions = vectors / lengths[:, None]
            along = samples[None, :] * (samples[None, :] < clear_to[:, None])
            xs = origin[0] + directions[:, 0:1] * along
            ys = origin[1] + directions[:, 1:2] * along
            self._set(self.laser, xs.ravel(), ys.ravel(), False)
        ends = origin + vectors[hit]
        self._set(self.laser, ends[:, 0], ends[:, 1], True)

    def mark_camera(self, points: np.ndarray) -> None:
        """Obstacle points seen by the depth camera (map frame, already height-filtered)."""
        points = np.asarray(points, float).reshape(-1, 2)
        self._set(self.camera, points[:, 0], points[:, 1], True)

    def clear_obstacles(self) -> None:
        """Forget the sensor layers (a recovery); the walls stay."""
        self.laser[:] = False
        self.camera[:] = False
        self.update()

    def clear_around(self, x: float, y: float, radius: float) -> None:
        """Forget sensor marks within ``radius`` of (x, y): the robot's own footprint."""
        rows, cols = np.ogrid[0 : self.grid.height, 0 : self.grid.width]
        cx, cy = self.grid.to_world(rows, cols)
        inside = (cx - x) ** 2 + (cy - y) ** 2 <= radius**2
        self.laser[inside] = False
        self.camera[inside] = False

    def _set(self, layer: np.ndarray, x, y, value: bool) -> None:
        rows, cols = self.grid.to_cell(x, y)
        inside = self.grid.inside(rows, cols)
        layer[rows[inside], cols[inside]] = value

    # --- queries -----------------------------------------------------------------------------
    @property
    def obstacles(self) -> np.ndarray:
        return self.static | self.laser | self.camera

    def update(self) -> None:
        """Distance of every cell to the nearest obstacle cell (m)."""
        obstacles = self.obstacles
        if obstacles.any():
            self.distance = ndimage.distance_transform_edt(~obstacles) * self.grid.resolution
        else:
            self.distance = np.full(obstacles.shape, np.inf)

    @property
    def lethal(self) -> np.ndarray:
        return self.distance < self.settings.robot_radius

    def cost(self) -> np.ndarray:
        """Per-cell cost in [0, 1] (1 in the margin and lethal zones)."""
        s = self.settings
        near = s.robot_radius + s.inflation_margin
        decay = np.clip(
            (s.inflation_radius - self.distance) / max(s.inflation_radius - near, 1e-6), 0, 1
        )
        return np.where(self.distance < near, NEAR_COST, decay**2)

    def clearance(self, x, y) -> np.ndarray:
        """Distance (m) from world points to the nearest obstacle cell; 0 outside the map."""
        rows, cols = self.grid.to_cell(x, y)
        inside = self.grid.inside(rows, cols)
        result = np.zeros(np.shape(rows))
        result[inside] = self.distance[rows[inside], cols[inside]]
        return result

    def footprint_free(self, x, y) -> np.ndarray:
        """True where a robot centred at (x, y) overlaps no obstacle cell."""
        return self.clearance(x, y) >= self.settings.robot_radius
