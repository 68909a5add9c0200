"""move_base's topics for its users, beside its action: ``/move_base_simple/goal`` (rviz's
"2D Nav Goal", taken as an action goal on move_base's own server, so its result comes on
``/move_base/result`` like any other) and the costmap on ``~global_costmap/costmap`` (the whole
map) and ``~local_costmap/costmap`` (a square round the robot), nav_msgs/OccupancyGrid in
costmap_2d's values, published at a rate while subscribed."""

from __future__ import annotations

import threading
from collections.abc import Callable

import rospy
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseActionGoal
from nav_msgs.msg import OccupancyGrid

from tiago_routine.models.occupancy_grid import grid_message
from tiago_routine.operations.costmap import Costmap


class MoveBaseTopics:
    """Wires the topics; ``costmap`` and ``robot_xy`` give move_base's current costmap (None
    before the map) and the robot's map position (None while unknown), read under ``lock``."""

    def __init__(
        self,
        costmap: Callable[[], Costmap | None],
        robot_xy: Callable[[], tuple[float, float] | None],
        lock: threading.Lock,
        frame: str,
        rate: float,
        local_window: float,
    ) -> None:
        self._costmap, self._robot_xy, self._lock = costmap, robot_xy, lock
        self._frame, self._local_window = frame, local_window
        self._goal_pub = rospy.Publisher("/move_base/goal", MoveBaseActionGoal, queue_size=1)
        rospy.Subscriber("/move_base_simple/goal", PoseStamped, self._on_simple_goal, queue_size=1)
        self._costmap_pubs = {
            name: rospy.Publisher(f"~{name}/costmap", OccupancyGrid, queue_size=1)
            for name in ("global_costmap", "local_costmap")
        }
        rospy.Timer(rospy.Duration(1.0 / rate), self._publish_costmaps)

    def _on_simple_goal(self, target: PoseStamped) -> None:
        goal = MoveBaseActionGoal()
        goal.header.stamp = rospy.Time.now()
        goal.goal.target_pose = target
        rospy.loginfo("move_base: a goal on /move_base_simple/goal")
        self._goal_pub.publish(goal)

    def _publish_costmaps(self, _event=None) -> None:
        wanted = {n: pub for n, pub in self._costmap_pubs.items() if pub.get_num_connections()}
        costmap = self._costmap()
        if not wanted or costmap is None:
            return
        robot = self._robot_xy() if "local_costmap" in wanted else None
        stamp = rospy.Time.now()
        with self._lock:
            costmap.update()
            grids = {"global_costmap": costmap.occupancy()} if "global_costmap" in wanted else {}
            if robot is not None:
                grids["local_costmap"] = costmap.occupancy(robot, self._local_window)
        for name, grid in grids.items():
            wanted[name].publish(grid_message(grid, stamp, self._frame))
