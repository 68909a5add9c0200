"""The navigation costmap: the static map's walls, an obstacle layer marked and cleared by the
laser, and one marked by the depth camera (what the laser's plane misses: the pick-up table's
top), inflated by the robot's radius. Pure numpy/scipy; move_base feeds it.

Distances are metres to the nearest obstacle cell. Cells nearer than the robot's radius plus
``inflation_margin`` (the local controller's stop margin, so the planner never plans where the
controller would refuse to drive) are lethal; beyond, the cost decays to zero at
``inflation_radius``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from tiago_routine.models.occupancy_grid import OCCUPIED, OccupancyGrid

# costmap_2d's published cell values: the obstacle itself, cells where the robot's centre may not
# be (inscribed), and the top of the decaying cost below it.
INSCRIBED = 99
MAX_INFLATED = 98
LOCAL_WINDOW = 2.0  # m, half the side of the local controller's fresh clearance window
MAPPED_MARGIN = 2  # cells: sensor marks this near a wall of the map are that wall


@dataclass
class CostmapSettings:
    robot_radius: float = 0.275
    inflation_margin: float = 0.1
    goal_margin: float = 0.1
    inflation_radius: float = 0.8
    laser_obstacle_range: float = 4.0
    laser_clear_range: float = 5.0

    @classmethod
    def from_config(cls, config: dict) -> CostmapSettings:
        costmap = config["costmap"]
        return cls(
            robot_radius=float(config["robot"]["radius"]),
            inflation_margin=float(costmap["inflation_margin"]),
            goal_margin=float(costmap["goal_margin"]),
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
        self._near_walls = ndimage.binary_dilation(self.static, iterations=MAPPED_MARGIN)
        self.laser = np.zeros_like(self.static)
        self.camera = np.zeros_like(self.static)
        self.distance = np.zeros(self.static.shape)
        self.update()

    # --- layers ------------------------------------------------------------------------------
    def mark_laser(
        self, origin: tuple[float, float], points: np.ndarray, misses: np.ndarray | None = None
    ) -> None:
        """One scan in the map frame: ``points`` (N, 2) are the beams' hits, ``misses`` the
        far ends of rays that hit nothing. Cells a ray crosses are cleared, hits within the
        obstacle range marked."""
        points = np.asarray(points, float).reshape(-1, 2)
        misses = np.zeros((0, 2)) if misses is None else np.asarray(misses, float).reshape(-1, 2)
        origin = np.asarray(origin, float)
        vectors = np.vstack([points, misses]) - origin
        lengths = np.linalg.norm(vectors, axis=1)
        hit = np.arange(len(vectors)) < len(points)
        valid = np.isfinite(lengths) & (lengths > 1e-6)
        vectors, lengths, hit = vectors[valid], lengths[valid], hit[valid]
        hit &= lengths <= self.settings.laser_obstacle_range
        clear_to = np.minimum(lengths, self.settings.laser_clear_range) - self.grid.resolution
        # Every half cell along each ray up to its own end (a ray's k-th sample at k steps),
        # rather than every ray padded to the longest one's samples at its origin.
        step = self.grid.resolution / 2
        counts = np.ceil(np.maximum(clear_to, 0.0) / step).astype(int)
        if counts.sum():
            directions = vectors / lengths[:, None]
            ray = np.repeat(np.arange(len(counts)), counts)
            along = (np.arange(len(ray)) - np.repeat(np.cumsum(counts) - counts, counts)) * step
            xs = origin[0] + directions[ray, 0] * along
            ys = origin[1] + directions[ray, 1] * along
            self._set(self.laser, xs, ys, False)
        ends = origin + vectors[hit]
        self._set(self.laser, ends[:, 0], ends[:, 1], True)

    def mark_camera(self, points: np.ndarray) -> None:
        """Obstacle points seen by the depth camera (map frame, already height-filtered)."""
        points = np.asarray(points, float).reshape(-1, 2)
        self._set(self.camera, points[:, 0], points[:, 1], True)

    def mark_discs(self, discs: list[tuple[float, float, float]]) -> None:
        """Round obstacles (x, y, radius) known otherwise (the tables the laser found), into
        the camera's layer."""
        rows, cols = np.ogrid[0 : self.grid.height, 0 : self.grid.width]
        cx, cy = self.grid.to_world(rows, cols)
        for x, y, radius in discs:
            self.camera |= (cx - x) ** 2 + (cy - y) ** 2 <= radius**2

    def clear_obstacles(self, camera: bool = True) -> None:
        """Forget the sensor layers (a recovery); the walls stay. ``camera=False`` keeps the
        depth camera's marks: the laser re-marks what it sees at once, but a table top only
        the camera saw would be gone until it comes into view again."""
        self.laser[:] = False
        if camera:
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
        """Cells the planner keeps the robot's centre out of: nearer than the radius plus the
        margin (the local controller's stop distance) to an obstacle."""
        return self.distance < self.settings.robot_radius + self.settings.inflation_margin

    def cost(self, distance: np.ndarray | None = None) -> np.ndarray:
        """Per-cell cost in [0, 1]: 1 at the lethal distance, decaying to 0 at the inflation
        radius; of every cell, or of the given ``distance`` values (a path's cells)."""
        s = self.settings
        near = s.robot_radius + s.inflation_margin
        distance = self.distance if distance is None else distance
        decay = np.clip(
            (s.inflation_radius - distance) / max(s.inflation_radius - near, 1e-6), 0, 1
        )
        return decay**2

    def clearance(self, x, y) -> np.ndarray:
        """Distance (m) from world points to the nearest obstacle cell; 0 outside the map."""
        rows, cols = self.grid.to_cell(x, y)
        inside = self.grid.inside(rows, cols)
        result = np.zeros(np.shape(rows))
        result[inside] = self.distance[rows[inside], cols[inside]]
        return result

    def local_clearance(
        self, x: float, y: float, half_size: float = LOCAL_WINDOW
    ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """A clearance function fresh from the current layers, computed only in a window
        around (x, y) (cheap enough for every control step; the full ``update`` is not).
        Points outside the window read ``half_size``."""
        grid = self.grid
        r0, r1, c0, c1 = self._window(x, y, half_size)
        window = self.obstacles[r0:r1, c0:c1]
        if window.any():
            distance = ndimage.distance_transform_edt(~window) * grid.resolution
        else:
            distance = np.full(window.shape, half_size)

        def clearance(xs, ys) -> np.ndarray:
            rows, cols = grid.to_cell(xs, ys)
            rows, cols = np.asarray(rows) - r0, np.asarray(cols) - c0
            inside = (rows >= 0) & (rows < r1 - r0) & (cols >= 0) & (cols < c1 - c0)
            result = np.full(np.shape(rows), half_size, float)
            result[inside] = np.minimum(distance[rows[inside], cols[inside]], half_size)
            return result

        return clearance

    def unmapped_clearance(self, x: float, y: float, half_size: float = LOCAL_WINDOW) -> float:
        """Distance (m) from (x, y) to the nearest sensor mark that is not a wall of the map
        (a table, a cone, a person), at most ``half_size``: what may have been seen late."""
        row, col = (int(v) for v in self.grid.to_cell(x, y))
        r0, r1, c0, c1 = self._window(x, y, half_size)
        window = np.s_[r0:r1, c0:c1]
        marks = (self.laser[window] | self.camera[window]) & ~self._near_walls[window]
        rows, cols = np.nonzero(marks)
        if rows.size == 0:
            return half_size
        nearest = np.hypot(rows + r0 - row, cols + c0 - col).min() * self.grid.resolution
        return float(min(nearest, half_size))

    def _window(self, x: float, y: float, half_size: float) -> tuple[int, int, int, int]:
        """Rows r0:r1 and columns c0:c1 of the cells within ``half_size`` of (x, y), clipped
        to the grid."""
        grid = self.grid
        row, col = (int(v) for v in grid.to_cell(x, y))
        n = int(half_size / grid.resolution)
        r0, c0 = max(0, row - n), max(0, col - n)
        return r0, min(grid.height, row + n + 1), c0, min(grid.width, col + n + 1)

    def occupancy(self, around: tuple[float, float] | None = None, half_size: float = 0.0):
        """The costmap as costmap_2d publishes it (nav_msgs/OccupancyGrid values): 100 on an
        obstacle, 99 where the robot's centre may not be, 1-98 the decaying cost, 0 free; the
        whole map, or the window of ``half_size`` around the point ``around``."""
        values = np.rint(self.cost() * MAX_INFLATED).astype(np.int8)
        values[self.lethal] = INSCRIBED
        values[self.obstacles] = OCCUPIED
        if around is None:
            return OccupancyGrid(values, self.grid.resolution, self.grid.origin)
        r0, r1, c0, c1 = self._window(around[0], around[1], half_size)
        resolution = self.grid.resolution
        origin = (self.grid.origin[0] + c0 * resolution, self.grid.origin[1] + r0 * resolution)
        return OccupancyGrid(values[r0:r1, c0:c1].copy(), resolution, origin)

    def footprint_free(self, x, y) -> np.ndarray:
        """True where a robot centred at (x, y) overlaps no obstacle cell."""
        return self.clearance(x, y) >= self.settings.robot_radius
