"""map_server: ``/map`` and ``/map_metadata`` (latched), the walls of config/room.yaml
rasterized at ``~resolution`` (as the original's static map, which held walls only)."""

from __future__ import annotations

import rospy
from nav_msgs.msg import MapMetaData, OccupancyGrid

from tiago_routine.models.occupancy_grid import load_map
from tiago_routine.util.navigation_config import load_navigation_config


def grid_message(grid, stamp) -> OccupancyGrid:
    message = OccupancyGrid()
    message.header.frame_id = "map"
    message.header.stamp = stamp
    info = message.info
    info.map_load_time = stamp
    info.resolution = grid.resolution
    info.width, info.height = grid.width, grid.height
    info.origin.position.x, info.origin.position.y = float(grid.origin[0]), float(grid.origin[1])
    info.origin.orientation.w = 1.0
    message.data = grid.data.ravel().tolist()
    return message


def main() -> None:
    rospy.init_node("map_server")
    config = load_navigation_config()["map"]
    grid = load_map(
        float(rospy.get_param("~resolution", config["resolution"])), float(config["padding"])
    )
    message = grid_message(grid, rospy.Time.now())
    rospy.Publisher("/map_metadata", MapMetaData, queue_size=1, latch=True).publish(message.info)
    rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True).publish(message)
    rospy.loginfo(
        "map_server: /map %dx%d at %.3f m (walls only)", grid.width, grid.height, grid.resolution
    )
    rospy.spin()
