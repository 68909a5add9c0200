"""map_server: ``/map`` and ``/map_metadata`` (latched), the walls of config/room.yaml
rasterized at ``~resolution`` (as the original's static map, which held walls only), and
``/localization_map``, the same walls at ``~localization_resolution`` for scan matching."""

from __future__ import annotations

import rospy
from nav_msgs.msg import MapMetaData, OccupancyGrid

from tiago_routine.models.occupancy_grid import grid_message, load_map
from tiago_routine.util.navigation_config import load_navigation_config


def main() -> None:
    rospy.init_node("map_server")
    config = load_navigation_config()["map"]
    padding = float(config["padding"])
    stamp = rospy.Time.now()
    for topic, key in (("/map", "resolution"), ("/localization_map", "localization_resolution")):
        grid = load_map(float(rospy.get_param(f"~{key}", config[key])), padding)
        message = grid_message(grid, stamp)
        if topic == "/map":
            metadata = rospy.Publisher("/map_metadata", MapMetaData, queue_size=1, latch=True)
            metadata.publish(message.info)
        rospy.Publisher(topic, OccupancyGrid, queue_size=1, latch=True).publish(message)
        rospy.loginfo(
            "map_server: %s %dx%d at %.3f m (walls only)",
            topic, grid.width, grid.height, grid.resolution,
        )  # fmt: skip
    rospy.spin()
