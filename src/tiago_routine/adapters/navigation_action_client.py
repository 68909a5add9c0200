"""NavigationActionClient (the original's): Node A's proxy of the navigation server
(``/navigation``) and of move_base's plans (``/move_base/make_plan``).

A goal is sent and waited for (time-bounded); a waypoint's goal with a ``passed`` rule is left
running once the robot has passed it (the next goal replaces it without a stop), and
``arrive`` waits for such a goal to end before anything but the next goal happens."""

from __future__ import annotations

import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.srv import GetPlan

from tiago_routine.adapters.ros_clients import (
    PASSING,
    ServiceLostError,
    SimpleActionClient,
    call_service,
    run_goal,
    wait_goal,
)
from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup
from tiago_routine.msg import NavigationAction, NavigationGoal
from tiago_routine.operations.routine_services import Passed, StepError
from tiago_routine.util.conversions import from_transform, set_pose
from tiago_routine.util.names import BASE_FRAME, MAP_FRAME

NAVIGATION_ACTION = "/navigation"
PLAN_SERVICE = "/move_base/make_plan"  # move_base's plans, asked without driving them


class NavigationActionClient:
    """``timeouts``: config/routine.yaml's (navigation, plan, start; s)."""

    def __init__(self, tf: tf2_ros.Buffer, timeouts: dict) -> None:
        self.tf = tf
        self.timeouts = timeouts
        self.client = SimpleActionClient(NAVIGATION_ACTION, NavigationAction)
        self.passing: str | None = None  # the waypoint whose goal was left running
        self.arrived: rospy.Time | None = None  # when the last goal succeeded (none since)

    def navigate(
        self, x: float, y: float, yaw: float, label: str, passed: Passed | None = None
    ) -> None:
        """To (x, y, yaw) in the map; with ``passed``, on once the rule holds for the robot's
        pose. Raises StepError with the server's reason."""
        goal = NavigationGoal()
        goal.header.frame_id, goal.header.stamp = MAP_FRAME, rospy.Time.now()
        set_pose(goal.target_pose, (x, y, yaw))
        rospy.loginfo("node_a: navigating %s %s (%.2f, %.2f, %.0f deg)",
                      "past" if passed else "to", label, x, y,
                      yaw * 57.2958)  # fmt: skip
        self.passing = None  # the goal sent now replaces one left running
        self.arrived = None
        until = (lambda: self._robot_passed(passed)) if passed else None
        state, text = run_goal(
            self.client,
            goal,
            float(self.timeouts["navigation"]),
            float(self.timeouts["start"]),
            until,
        )
        if state == GoalStatus.ACTIVE and text == PASSING:
            self.passing = f"{label} ({x:.2f}, {y:.2f})"
        elif state != GoalStatus.SUCCEEDED:
            raise StepError(f"navigation to {label} ({x:.2f}, {y:.2f}): {text}")
        else:
            self.arrived = rospy.Time.now()

    def arrive(self) -> None:
        """Before anything but the next goal: wait for a waypoint's goal left running to end
        (the robot stops there)."""
        if self.passing is None:
            return
        label, self.passing = self.passing, None
        state, text = wait_goal(self.client, float(self.timeouts["navigation"]))
        if state != GoalStatus.SUCCEEDED:
            raise StepError(f"navigation to {label}: {text}")
        self.arrived = rospy.Time.now()

    def turn_to(self, yaw: float) -> None:
        """Turn on the spot (the extra part, to face a table behind)."""
        where = self.where()
        if where is None:
            raise StepError(f"no transform {MAP_FRAME} -> {BASE_FRAME} to turn on the spot")
        self.navigate(where[0], where[1], yaw, "facing a table")

    def where(self) -> tuple[float, float, float] | None:
        """The robot's map pose, None while localization has none."""
        try:
            return from_transform(lookup(self.tf, MAP_FRAME, BASE_FRAME, rospy.Time(0), 2.0))
        except TF_ERRORS:
            return None

    def plan_to(self, x: float, y: float) -> list[tuple[float, float]] | None:
        """move_base's plan from where the robot is to (x, y) on its costmap, as (x, y)
        points; None when there is none or move_base does not answer in time (the routine
        then takes the crossing poses)."""
        goal = PoseStamped()
        goal.header.frame_id, goal.header.stamp = MAP_FRAME, rospy.Time.now()
        set_pose(goal.pose, (x, y, 0.0))
        timeout = float(self.timeouts["plan"])
        request = {"start": PoseStamped(), "goal": goal, "tolerance": 0.0}
        try:
            plan = call_service(PLAN_SERVICE, GetPlan, request, timeout, timeout).plan
        except ServiceLostError as error:
            rospy.logwarn("node_a: %s", error)
            return None
        return [(p.pose.position.x, p.pose.position.y) for p in plan.poses] or None

    def _robot_passed(self, passed: Passed) -> bool:
        try:
            pose = from_transform(lookup(self.tf, MAP_FRAME, BASE_FRAME, rospy.Time(0), 0.1))
        except TF_ERRORS:
            return False
        return passed(*pose)
