"""config/navigation.yaml, read once (one source for every navigation number)."""

from __future__ import annotations

import functools

import numpy as np
import yaml

from tiago_routine.models.occupancy_grid import OCCUPIED, OccupancyGrid
from tiago_routine.util.paths import config_file


@functools.cache
def load_navigation_config() -> dict:
    return yaml.safe_load(config_file("navigation.yaml").read_text())


def grid_from_message(message) -> OccupancyGrid:
    """An OccupancyGrid (ours) from a nav_msgs/OccupancyGrid (unknown cells count as walls)."""
    data = np.array(message.data, np.int8).reshape(message.info.height, message.info.width)
    data = np.where(data < 0, OCCUPIED, data).astype(np.int8)
    origin = message.info.origin.position
    return OccupancyGrid(data, message.info.resolution, (origin.x, origin.y))
