"""move_base's topics and services for its users, beside its action: ``/move_base_simple/goal``
(rviz's "2D Nav Goal", taken as an action goal on move_base's own server, so its result comes
on ``/move_base/result`` like any other), the costmap on ``~global_costmap/costmap`` (the
whole map) and ``~local_costmap/costmap`` (a square round the robot), nav_msgs/OccupancyGrid
in costmap_2d's values, published at a rate while subscribed, and ``~make_plan``
(nav_msgs/GetPlan): a plan on the current costmap without driving it, as move_base's."""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseActionGoal
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan, GetPlanResponse

from tiago_routine.models.occupancy_grid import grid_message
from tiago_routine.operations.costmap import Costmap
from tiago_routine.operations.global_planner import PlanningError, plan
from tiago_routine.util.conversions import set_pose


def path_message(path: np.ndarray, frame: str) -> Path:
    """nav_msgs/Path of (x, y) points in ``frame``, stamped now."""
    message = Path()
    message.header.frame_id, message.header.stamp = frame, rospy.Time.now()
    for x, y in path:
        pose = PoseStamped()
        pose.header = message.header
        set_pose(pose.pose, (x, y, 0.0))
        message.poses.append(pose)
    return message


class MoveBaseTopics:
    """Wires the topics and ``~make_plan``; ``costmap`` and ``robot_xy`` give move_base's
    current costmap (None before the map) and the robot's map position (None while unknown),
    read under ``lock``; plans cost ``cost_scale`` (the global planner's)."""

    def __init__(
        self,
        costmap: Callable[[], Costmap | None],
        robot_xy: Callable[[], tuple[float, float] | None],
        lock: threading.Lock,
        frame: str,
        rate: float,
        local_window: float,
        cost_scale: float,
    ) -> None:
        self._costmap, self._robot_xy, self._lock = costmap, robot_xy, lock
        self._frame, self._local_window, self._cost_scale = frame, local_window, cost_scale
        self._goal_pub = rospy.Publisher("/move_base/goal", MoveBaseActionGoal, queue_size=1)
        rospy.Subscriber("/move_base_simple/goal", PoseStamped, self._on_simple_goal, queue_size=1)
        self._costmap_pubs = {
            name: rospy.Publisher(f"~{name}/costmap", OccupancyGrid, queue_size=1)
            for name in ("global_costmap", "local_costmap")
        }
        rospy.Timer(rospy.Duration(1.0 / rate), self._publish_costmaps)
        rospy.Service("~make_plan", GetPlan, self._on_make_plan)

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

    def _on_make_plan(self, request) -> GetPlanResponse:
        """From ``start`` (the robot's pose when its frame is empty) to ``goal``; empty when
        there is none (the reason is logged). ``tolerance`` is not used: the goal itself is
        planned to."""
        response = GetPlanResponse()
        frame = self._frame
        response.plan.header.frame_id, response.plan.header.stamp = frame, rospy.Time.now()
        goal = request.goal
        if goal.header.frame_id != frame or request.start.header.frame_id not in ("", frame):
            rospy.logwarn("move_base: make_plan: start and goal must be in %s", frame)
            return response
        if request.start.header.frame_id:
            start = (request.start.pose.position.x, request.start.pose.position.y)
        else:
            start = self._robot_xy()
            if start is None:
                rospy.logwarn("move_base: make_plan: no robot pose")
                return response
        costmap = self._costmap()
        if costmap is None:
            rospy.logwarn("move_base: make_plan: no map received on /map")
            return response
        target = (goal.pose.position.x, goal.pose.position.y)
        try:
            with self._lock:
                costmap.update()
                path = plan(costmap, start, target, self._cost_scale)
        except PlanningError as error:
            rospy.logwarn("move_base: make_plan: %s", error)
            return response
        response.plan = path_message(path, frame)
        return response
