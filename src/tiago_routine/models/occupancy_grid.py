"""The map: an occupancy grid rasterized from the room's walls (config/room.yaml), as the
original's static map held walls only. Pure numpy; ``grid_message`` and ``grid_from_message``
convert to and from nav_msgs/OccupancyGrid (the map server's and the costmap's topics)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg

from tiago_routine.util.paths import config_file

OCCUPIED = 100
FREE = 0
UNKNOWN = -1


@dataclass
class OccupancyGrid:
    """Cells ``data[row, col]`` (row = y), origin = the world position of cell (0, 0)'s corner,
    as nav_msgs/OccupancyGrid."""

    data: np.ndarray  # int8, OCCUPIED / FREE / UNKNOWN
    resolution: float
    origin: tuple[float, float]

    @property
    def height(self) -> int:
        return self.data.shape[0]

    @property
    def width(self) -> int:
        return self.data.shape[1]

    def to_cell(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of world points (arrays or floats), not clipped."""
        col = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(int)
        return row, col

    def to_world(self, row, col) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) of cell centres."""
        x = self.origin[0] + (np.asarray(col) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(row) + 0.5) * self.resolution
        return x, y

    def inside(self, row, col) -> np.ndarray:
        row, col = np.asarray(row), np.asarray(col)
        return (row >= 0) & (row < self.height) & (col >= 0) & (col < self.width)

    @property
    def occupied(self) -> np.ndarray:
        return self.data == OCCUPIED


def load_walls(path: Path | str | None = None) -> tuple[dict[str, tuple], float]:
    """The wall centre-lines and thickness of config/room.yaml."""
    data = yaml.safe_load(Path(path or config_file("room.yaml")).read_text())
    walls = {name: tuple(float(v) for v in seg) for name, seg in data["walls"].items()}
    return walls, float(data["wall_thickness"])


def rasterize_walls(
    walls: dict[str, tuple], thickness: float, resolution: float, padding: float
) -> OccupancyGrid:
    """Cells whose centre lies within half the thickness of a wall's centre-line (its
    rectangle with square caps) are occupied; the rest of the bounding box is free."""
    segments = np.array(list(walls.values()), dtype=float)
    low = segments.reshape(-1, 2).min(axis=0) - thickness / 2 - padding
    high = segments.reshape(-1, 2).max(axis=0) + thickness / 2 + padding
    width, height = np.ceil((high - low) / resolution).astype(int)
    grid = OccupancyGrid(np.zeros((height, width), np.int8), resolution, (low[0], low[1]))
    rows, cols = np.mgrid[0:height, 0:width]
    x, y = grid.to_world(rows, cols)
    points = np.stack([x, y], axis=-1)
    half = thickness / 2 + 1e-9
    for x1, y1, x2, y2 in segments:
        a, b = np.array([x1, y1]), np.array([x2, y2])
        length = np.linalg.norm(b - a)
        axis = (b - a) / length
        relative = points - a
        along = relative @ axis
        across = relative @ np.array([-axis[1], axis[0]])
        inside = (along >= -half) & (along <= length + half) & (np.abs(across) <= half)
        grid.data[inside] = OCCUPIED
    return grid


def load_map(resolution: float = 0.05, padding: float = 0.5) -> OccupancyGrid:
    walls, thickness = load_walls()
    return rasterize_walls(walls, thickness, resolution, padding)


def grid_from_message(message) -> OccupancyGrid:
    """An OccupancyGrid (ours) from a nav_msgs/OccupancyGrid (unknown cells count as walls)."""
    data = np.array(message.data, np.int8).reshape(message.info.height, message.info.width)
    data = np.where(data < 0, OCCUPIED, data).astype(np.int8)
    origin = message.info.origin.position
    return OccupancyGrid(data, message.info.resolution, (origin.x, origin.y))


def grid_message(grid: OccupancyGrid, stamp, frame_id: str = "map") -> OccupancyGridMsg:
    """nav_msgs/OccupancyGrid of ``grid``, stamped ``stamp`` (a rospy.Time)."""
    message = OccupancyGridMsg()
    message.header.frame_id = frame_id
    message.header.stamp = stamp
    info = message.info
    info.map_load_time = stamp
    info.resolution = grid.resolution
    info.width, info.height = grid.width, grid.height
    info.origin.position.x, info.origin.position.y = float(grid.origin[0]), float(grid.origin[1])
    info.origin.orientation.w = 1.0
    message.data = grid.data.ravel().tolist()
    return message
