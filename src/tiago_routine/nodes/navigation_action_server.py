"""NavigationActionServer (the original's): ``/navigation`` (Navigation.action) drives to the
goal through ``/move_base``, then runs ObstaclesDetector on ``/scan`` and returns the centres
(map frame) of the movable obstacles it sees. Feedback statuses as the original's: "moving",
"arrived", "detection started", "detection finished", "failed: <why>". While driving it tilts
the head down (``navigation_server.head_tilt_while_driving``) so that move_base's depth layer
sees the pick-up table's top near the robot. A new goal replaces the active one without a stop
(move_base drives on to it): a caller passes a waypoint by sending the next goal there; a
cancel stops the base."""

from __future__ import annotations

import time

import actionlib
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import OccupancyGrid

from tiago_routine.adapters.action_servers import publish_status_in_wall_time
from tiago_routine.adapters.ros_clients import (
    WALL_SLACK,
    SimpleActionClient,
    goal_done,
    wait_for_action_server,
    wait_for_result,
)
from tiago_routine.adapters.scan_obstacles import ScanStream, scan_circles
from tiago_routine.adapters.tiago_head_controller import TiagoHeadController
from tiago_routine.errors import SimRestartedError, TiagoRoutineError
from tiago_routine.models.occupancy_grid import grid_from_message
from tiago_routine.msg import NavigationAction, NavigationFeedback, NavigationResult
from tiago_routine.operations.obstacles_detector import ObstaclesSettings
from tiago_routine.operations.scan_matcher import ScanMatcher
from tiago_routine.util.names import MAP_FRAME
from tiago_routine.util.navigation_config import load_navigation_config
from tiago_routine.util.pose_checks import navigation_goal_problem

SERVER_TIMEOUT = 30.0  # s (wall) for /move_base at start-up


class NavigationActionServer:
    def __init__(self) -> None:
        config = load_navigation_config()
        self.settings = ObstaclesSettings.from_config(config)
        self.goal_timeout = float(config["recovery"]["goal_timeout"]) + 10.0
        self.drive_tilt = float(config["navigation_server"]["head_tilt_while_driving"])
        self.head: TiagoHeadController | None = None
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.walls: ScanMatcher | None = None
        rospy.Subscriber("/map", OccupancyGrid, self.on_map, queue_size=1)
        self.scans = ScanStream(self.settings.scans)
        self.move_base = SimpleActionClient("/move_base", MoveBaseAction)
        self.server = actionlib.SimpleActionServer(
            "/navigation", NavigationAction, execute_cb=self.execute, auto_start=False
        )
        self.server.start()
        publish_status_in_wall_time(self.server)

    def on_map(self, message: OccupancyGrid) -> None:
        self.walls = ScanMatcher(grid_from_message(message))  # its field: distance to walls

    def _feedback(self, status: str) -> None:
        feedback = NavigationFeedback(status=status)
        feedback.header.stamp = rospy.Time.now()
        self.server.publish_feedback(feedback)

    def _fail(self, reason: str) -> None:
        rospy.logwarn("navigation: %s", reason)
        self._feedback(f"failed: {reason}")
        result = NavigationResult()
        result.header.stamp = rospy.Time.now()
        self.server.set_aborted(result, reason)

    def execute(self, goal) -> None:
        p, q = goal.target_pose.position, goal.target_pose.orientation
        problem = navigation_goal_problem(
            goal.header.frame_id, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)
        )
        if problem:  # refused before the head moves
            self._cancel_replaced()
            return self._fail(problem)
        if not wait_for_action_server(self.move_base, SERVER_TIMEOUT):
            return self._fail("no /move_base server")
        move = MoveBaseGoal()
        move.target_pose.header.frame_id = goal.header.frame_id or MAP_FRAME
        move.target_pose.header.stamp = rospy.Time.now()
        move.target_pose.pose = goal.target_pose
        self._feedback("moving")
        self._look_down()
        self.move_base.send_goal(move)
        deadline_sim = rospy.Time.now() + rospy.Duration(self.goal_timeout)
        deadline_wall = time.monotonic() + WALL_SLACK * self.goal_timeout  # sim time may stop
        try:
            while not wait_for_result(self.move_base, 0.1):
                if self.server.is_preempt_requested():
                    if self.server.is_new_goal_available():  # move_base drives on to it
                        self.server.set_preempted(NavigationResult(), "replaced by a new goal")
                        return
                    self.move_base.cancel_goal()
                    wait_for_result(self.move_base, 2.0)
                    self.server.set_preempted(NavigationResult(), "preempted")
                    return
                if rospy.is_shutdown():
                    return
                if rospy.Time.now() > deadline_sim or time.monotonic() > deadline_wall:
                    self.move_base.cancel_goal()
                    return self._fail(f"move_base: no result within {self.goal_timeout:.0f} s")
        except SimRestartedError as error:
            self.move_base.cancel_goal()
            return self._fail(str(error))
        state = self.move_base.get_state()
        if state != GoalStatus.SUCCEEDED:
            return self._fail(f"move_base: {self.move_base.get_goal_status_text() or state}")
        self._feedback("arrived")
        self._feedback("detection started")
        try:
            circles = self.detect()
        except RuntimeError as error:
            return self._fail(str(error))
        result = NavigationResult()
        result.header.frame_id, result.header.stamp = MAP_FRAME, rospy.Time.now()
        for circle in circles:
            pose = Pose()
            pose.position.x, pose.position.y = circle.x, circle.y
            pose.orientation.w = 1.0
            result.obstacle_positions.append(pose)
        self._feedback("detection finished")
        rospy.loginfo(
            "navigation: arrived; %d obstacles %s",
            len(circles),
            [(round(c.x, 2), round(c.y, 2), round(c.radius, 2)) for c in circles],
        )
        self.server.set_succeeded(result, f"arrived; {len(circles)} obstacles")

    def _cancel_replaced(self) -> None:
        """Stop a move_base goal left driving for a goal that replaced it and was refused."""
        if self.move_base.gh is not None and not goal_done(self.move_base):
            self.move_base.cancel_goal()

    def _look_down(self) -> None:
        """Head to the driving tilt, not waiting (the depth layer takes each frame at its own
        stamp's head pose, so the base need not stand until the head is down: ~0.5 s a
        goal); navigation goes on (warned) if the head cannot move."""
        try:
            if self.head is None:
                self.head = TiagoHeadController(self.tf_buffer, server_timeout=5.0)
            self.head.move(0.0, self.drive_tilt, wait=False)
        except TiagoRoutineError as error:
            rospy.logwarn("navigation: the head stays where it is: %s", error)

    def detect(self) -> list:
        """ObstaclesDetector: circles over ``scans`` scans since the base stopped, merged."""
        if self.walls is None:
            raise RuntimeError("no map received on /map")
        return scan_circles(
            self.tf_buffer, self.walls.distance, self.settings, self.scans, rospy.Time.now()
        )


def main() -> None:
    rospy.init_node("navigation_action_server")
    NavigationActionServer()
    rospy.loginfo("navigation: /navigation ready")
    rospy.spin()
