"""move_base: ``/move_base`` (move_base_msgs/MoveBaseAction) on our costmap, global planner and
local controller (operations.costmap, global_planner, local_planner).

The costmap's obstacle layers come from ``/scan`` (always) and, while a goal is active, from
the depth camera (adapters.costmap_sensors). A goal is refused with
its reason at once when it is malformed, outside the map, inside a wall or in collision, or
unreachable; during the drive (operations.drive_supervisor's rules) the plan is refreshed every
``global_planner.replan_period``, and when the robot is blocked for ``recovery.stuck_time``
(or makes no progress for ``recovery.stall_factor`` times that) it runs
recoveries in turn (replan, rotate in place, move away and clear the obstacle layers; blocked,
no rotation), aborting with the reason after ``recovery.max_recoveries``; blocked near a goal
the costmap now has in collision, it aborts at once. A cancel stops the base at once; a new
goal replaces the active one without a stop (as move_base's: the base drives on at its speed,
ramping from it to the new plan's), so a caller can pass through a waypoint. The plan is
published on ``~plan`` (nav_msgs/Path) for inspection; its users' topics and services
(``/move_base_simple/goal``, the costmaps, ``~make_plan``) live in adapters.move_base_topics.
"""

from __future__ import annotations

import math
import time

import actionlib
import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Twist
from move_base_msgs.msg import (
    MoveBaseAction,
    MoveBaseFeedback,
    MoveBaseResult,
)
from nav_msgs.msg import Path

from tiago_routine.adapters.action_servers import publish_status_in_wall_time
from tiago_routine.adapters.costmap_sensors import CostmapSensors
from tiago_routine.adapters.direct_publisher import direct_publisher
from tiago_routine.adapters.move_base_topics import MoveBaseTopics, path_message
from tiago_routine.adapters.tf_lookup import TF_ERRORS
from tiago_routine.operations.costmap import Costmap, CostmapSettings
from tiago_routine.operations.drive_supervisor import Arrival, DriveSettings, DriveSupervisor
from tiago_routine.operations.global_planner import (
    GoalInCollisionError,
    PlanningError,
    goal_collision,
    plan,
    worth_switching,
)
from tiago_routine.operations.local_planner import (
    LocalPlanner,
    LocalPlannerSettings,
    escape_motion,
    recovery_kind,
    wrap,
)
from tiago_routine.util.conversions import from_transform, set_pose, yaw_of
from tiago_routine.util.names import (
    BASE_FRAME,
    CMD_VEL_TOPIC,
    MAP_FRAME,
    ODOM_FRAME,
)
from tiago_routine.util.navigation_config import load_navigation_config
from tiago_routine.util.planar import compose
from tiago_routine.util.pose_checks import navigation_goal_problem

FRESH_POSE_TIMEOUT = 3.0  # s (wall) waiting for a pose stamped after the settling
ESCAPE_SPEED = 0.1  # m/s, a recovery's drive away from an obstacle
ESCAPE_ANGULAR = 0.5  # rad/s, its turn first
HANDOVER_S = 0.5  # s (sim): a goal replacing another this soon ramps from the base's speed
# s (sim): the base is driven only on odometry at most this old (the bridge's is at 50 Hz;
# 0.2-0.3 s a few times a run on a loaded machine; the stop rule looks 0.6 s of travel ahead)
MAX_POSE_AGE = 0.3


class MoveBase:
    def __init__(self) -> None:
        config = load_navigation_config()
        self.config = config
        self.costmap_settings = CostmapSettings.from_config(config)
        self.local_settings = LocalPlannerSettings.from_config(config)
        self.recovery = config["recovery"]
        self.drive_settings = DriveSettings.from_config(config)
        self.cost_scale = float(config["costmap"]["cost_scale"])
        self.replan_hysteresis = float(config["global_planner"]["replan_hysteresis"])
        self.rate = float(config["local_planner"]["rate"])
        self.arrival_settle = float(config["local_planner"]["arrival_settle"])
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.sensors = CostmapSensors(config, self.costmap_settings, self.tf_buffer)
        self.lock = self.sensors.lock
        self.handover: tuple[tuple[float, float], rospy.Time] | None = None  # (v, w), when
        # Written from the control loop itself: the bridge's physics waits for each command
        # while the base drives (~base_sync), and a queued publisher's thread hop delays it.
        self.cmd_pub = direct_publisher(CMD_VEL_TOPIC, Twist)
        self.plan_pub = rospy.Publisher("~plan", Path, queue_size=1, latch=True)
        self.server = actionlib.SimpleActionServer(
            "/move_base", MoveBaseAction, execute_cb=self.execute, auto_start=False
        )
        # Brake the moment a cancel arrives, not at the control loop's next turn.
        self.server.register_preempt_callback(self._on_preempt)
        self.server.start()
        publish_status_in_wall_time(self.server)
        self.topics = MoveBaseTopics(
            lambda: self.costmap,
            self._robot_xy,
            self.lock,
            MAP_FRAME,
            float(config["costmap"]["publish_rate"]),
            float(config["costmap"]["local_window"]),
            self.cost_scale,
        )

    # --- the robot's pose ----------------------------------------------------------------------
    @property
    def costmap(self) -> Costmap | None:
        return self.sensors.costmap

    def _robot_xy(self) -> tuple[float, float] | None:
        located = self._robot_pose()
        return None if located is None else located[0][:2]

    def _robot_pose(self) -> tuple[tuple, float] | None:
        """map -> base_footprint for control, and its age (sim s): the latest odometry through
        the latest localization correction (map -> odom, slowly varying). The chain looked up
        as one froze at localization's latest stamp: 1.5 s behind on a loaded machine, the
        base drove on a stale pose into the pick-up table."""
        try:
            correction = self.tf_buffer.lookup_transform(MAP_FRAME, ODOM_FRAME, rospy.Time(0))
            odometry = self.tf_buffer.lookup_transform(ODOM_FRAME, BASE_FRAME, rospy.Time(0))
        except TF_ERRORS:
            return None
        age = (rospy.Time.now() - odometry.header.stamp).to_sec()
        return compose(from_transform(correction), from_transform(odometry)), age

    def _pose(self, frame: str, stamp: rospy.Time) -> tuple | None:
        return self.sensors.pose(frame, stamp)

    # --- the action --------------------------------------------------------------------------
    def _stop(self) -> None:
        self.cmd_pub.publish(Twist())

    def _on_preempt(self) -> None:
        if not self.server.is_new_goal_available():  # a cancel, not a goal replacing this one
            self._stop()

    def _refuse(self, reason: str) -> None:
        rospy.logwarn("move_base: goal aborted: %s", reason)
        self._stop()
        self.server.set_aborted(MoveBaseResult(), reason)

    def _plan(self, start, goal, current: np.ndarray | None = None) -> np.ndarray | None:
        """A plan from start to goal (published on /plan); with ``current`` (the rest of the
        plan being followed), None unless the new one is worth switching to."""
        with self.lock:
            self.costmap.clear_around(start[0], start[1], self.costmap_settings.robot_radius)
            self.costmap.update()
            path = plan(self.costmap, start[:2], goal[:2], self.cost_scale)
            if current is not None and not worth_switching(
                self.costmap, current, path, self.cost_scale, self.replan_hysteresis
            ):
                return None
        self.plan_pub.publish(path_message(path, MAP_FRAME))
        return path

    def execute(self, goal) -> None:
        target = goal.target_pose
        p, q = target.pose.position, target.pose.orientation
        problem = navigation_goal_problem(
            target.header.frame_id, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)
        )
        if problem:
            return self._refuse(problem)
        if self.costmap is None:
            return self._refuse("no map received on /map")
        goal_pose = (p.x, p.y, yaw_of(q))
        start = self._pose(BASE_FRAME, rospy.Time(0))
        if start is None:
            return self._refuse("no transform map -> base_footprint (localization down?)")
        try:
            path = self._plan(start, goal_pose)
        except PlanningError as error:
            if error.static:
                return self._refuse(str(error))
            # As move_base's conservative then aggressive resets: marks may be stale (a person
            # who walked away, a table seen from a bad pose). The laser's go first (it re-marks
            # what it sees at once); the camera's only if that is not enough: the goal is
            # refused only if the map alone blocks it.
            path = None
            for camera in (False, True):
                rospy.logwarn(
                    "move_base: %s; clearing the %s and replanning",
                    error, "camera's marks too" if camera else "laser's marks",
                )  # fmt: skip
                with self.lock:
                    self.costmap.clear_obstacles(camera=camera)
                try:
                    path = self._plan(start, goal_pose)
                    break
                except PlanningError as retry:
                    error = retry
            if path is None:
                return self._refuse(str(error))
        rospy.loginfo(
            "move_base: goal (%.2f, %.2f, %.0f deg), plan of %d waypoints",
            goal_pose[0],
            goal_pose[1],
            math.degrees(goal_pose[2]),
            len(path),
        )
        self.sensors.driving(True)
        replaced = False
        try:
            replaced = self._drive(goal_pose, path)
        except rospy.ROSTimeMovedBackwardsException:
            self._refuse("sim time moved back: the simulator restarted")
        finally:
            if not replaced:
                self._stop()
                self.sensors.driving(False)

    def _drive(self, goal_pose: tuple, path: np.ndarray) -> bool:
        """Follow ``path`` to ``goal_pose`` and end the goal, as the DriveSupervisor's rules
        decide; True when a new goal replaced it (the base is left driving: the next goal
        ramps from ``self.handover``)."""
        local = LocalPlanner(self.local_settings)
        local.set_plan(path, goal_pose[2])
        handover, self.handover = self.handover, None
        if handover is not None and (rospy.Time.now() - handover[1]).to_sec() < HANDOVER_S:
            local.reset_velocity(handover[0])
        rate = rospy.Rate(self.rate)
        started = rospy.Time.now()
        supervisor = DriveSupervisor(self.drive_settings, started.to_sec())
        feedback = MoveBaseFeedback()
        while not rospy.is_shutdown():
            if self.server.is_preempt_requested():
                if self.server.is_new_goal_available():
                    self.handover = (local.velocity, rospy.Time.now())
                    rospy.loginfo(
                        "move_base: replaced by a new goal after %.1f s: %s",
                        (rospy.Time.now() - started).to_sec(), supervisor.times(),
                    )  # fmt: skip
                    self.server.set_preempted(MoveBaseResult(), "replaced by a new goal")
                    return True
                self._stop()
                rospy.loginfo("move_base: preempted")
                self.server.set_preempted(MoveBaseResult(), "preempted")
                return False
            now = rospy.Time.now()
            t = now.to_sec()
            located = self._robot_pose()
            if located is None:
                return self._refuse("lost the transform map -> base_footprint")
            pose, age = located
            if age > MAX_POSE_AGE:  # odometry late (a loaded machine): never drive blind
                self._stop()
                local.reset_velocity()
                rospy.logwarn_throttle(
                    2.0, "move_base: odometry %.2f s old; stopped until it is fresh", age
                )
                rate.sleep()
                continue
            if reason := supervisor.timed_out(t):
                return self._refuse(reason)
            distance = math.hypot(goal_pose[0] - pose[0], goal_pose[1] - pose[1])
            supervisor.progress(
                t, local.remaining() if distance > local.settings.xy_tolerance else 0.0
            )
            if supervisor.newly_blocked(t):
                # In the last 0.4 m no refresh looks at the goal: check it here.
                with self.lock:
                    self.costmap.update()
                    collision = goal_collision(self.costmap, goal_pose[:2])
                if collision:
                    return self._refuse(f"{collision} (blocked on the way)")
            if due := supervisor.recovery_due(t):
                why, blocked = due
                if reason := supervisor.start_recovery(distance):
                    return self._refuse(reason)
                attempt = supervisor.recoveries
                try:
                    path = self._recover(attempt, pose, goal_pose, why, blocked)
                except PlanningError as error:
                    return self._refuse(f"recovery {attempt} could not replan: {error}")
                local.set_plan(path, goal_pose[2])
                local.reset_velocity()
                supervisor.recovered(rospy.Time.now().to_sec())
                continue
            if supervisor.replan_due(t, distance):
                try:
                    path = self._plan(pose, goal_pose, local.ahead(pose[0], pose[1]))
                    if path is not None:
                        local.set_plan(path, goal_pose[2])
                    supervisor.replanned(t, None if path is None else local.remaining())
                except PlanningError as error:
                    if supervisor.replan_failed(t, isinstance(error, GoalInCollisionError)):
                        return self._refuse(
                            f"{error} (on {supervisor.collisions_in_a_row} replans in a row)"
                        )
                    rospy.logwarn_throttle(2.0, "move_base: replanning failed: %s", error)
            with self.lock:
                clearance = self.costmap.local_clearance(pose[0], pose[1])
                unmapped = self.costmap.unmapped_clearance(pose[0], pose[1])
            dt = supervisor.command_period(t)
            command = local.command(pose, clearance, dt, unmapped)
            supervisor.commanded(command.state, dt)
            yaw_error = abs(wrap(goal_pose[2] - pose[2]))
            arrival = supervisor.arrival(command.state, distance, yaw_error)
            if arrival is Arrival.SETTLE:
                self._stop()
                self._wait_for_fresh_pose(rospy.Time.now() + rospy.Duration(self.arrival_settle))
                continue
            if arrival is Arrival.ARRIVED:
                self._stop()
                rospy.loginfo(
                    "move_base: goal reached (%.3f m, %.1f deg) in %.1f s: %s",
                    distance, math.degrees(yaw_error), t - started.to_sec(), supervisor.times(),
                )  # fmt: skip
                self.server.set_succeeded(MoveBaseResult(), "goal reached")
                return False
            if command.state == "blocked":
                rospy.logwarn_throttle(
                    2.0,
                    "move_base: blocked by an obstacle ahead at (%.2f, %.2f, %.0f deg), "
                    "%.2f m clear; waiting",
                    pose[0], pose[1], math.degrees(pose[2]),
                    float(clearance(np.array([pose[0]]), np.array([pose[1]]))[0]),
                )  # fmt: skip
            if self.server.is_preempt_requested():
                continue  # the loop's head stops and answers; never drive after a cancel
            twist = Twist()
            twist.linear.x, twist.angular.z = command.linear, command.angular
            self.cmd_pub.publish(twist)
            feedback.base_position.header.frame_id = MAP_FRAME
            feedback.base_position.header.stamp = now
            set_pose(feedback.base_position.pose, pose)
            self.server.publish_feedback(feedback)
            rate.sleep()
        return False

    def _wait_for_fresh_pose(self, since: rospy.Time) -> None:
        """Until the pose (tf) is stamped ``since`` or later: the robot has stood still that
        long in what move_base sees (at most FRESH_POSE_TIMEOUT wall s)."""
        deadline = time.monotonic() + FRESH_POSE_TIMEOUT
        while time.monotonic() < deadline and not rospy.is_shutdown():
            try:
                stamp = self.tf_buffer.lookup_transform(MAP_FRAME, BASE_FRAME, rospy.Time(0))
            except TF_ERRORS:
                stamp = None
            if stamp is not None and stamp.header.stamp >= since:
                return
            time.sleep(0.01)

    def _recover(
        self, attempt: int, pose: tuple, goal_pose: tuple, why: str, blocked: bool
    ) -> np.ndarray:
        """Recovery ``attempt`` for ``why`` (``blocked``: by an obstacle ahead), logged with
        where (recovery_kind: replan; rotate in place; move away from the nearest obstacle, or
        back up, and clear the obstacle layers); returns a fresh plan."""
        self._stop()
        where = f"at ({pose[0]:.2f}, {pose[1]:.2f}, {math.degrees(pose[2]):.0f} deg), {why}"
        kind = recovery_kind(attempt, blocked)
        if kind == "replan":
            rospy.logwarn("move_base: recovery 1 %s: replanning on the current costmap", where)
        elif kind == "rotate":
            rospy.logwarn("move_base: recovery 2 %s: rotating in place", where)
            self._timed(
                0.0,
                self.local_settings.max_angular * 0.6,
                float(self.recovery["rotate_angle"]) / (self.local_settings.max_angular * 0.6),
            )
        else:
            distance = float(self.recovery["backup_distance"])
            with self.lock:
                clearance = self.costmap.local_clearance(pose[0], pose[1])
            escape = escape_motion(pose, clearance, distance)
            turn, drive = escape or (0.0, -distance)  # nowhere clearer: straight back
            rospy.logwarn(
                "move_base: recovery %d %s: %s (turning %.0f deg, then %.2f m)",
                attempt, where, "moving away from the nearest obstacle" if escape else "backing up",
                math.degrees(turn), drive,
            )  # fmt: skip
            if abs(turn) > 1e-3:
                self._timed(0.0, math.copysign(ESCAPE_ANGULAR, turn), abs(turn) / ESCAPE_ANGULAR)
            self._timed(math.copysign(ESCAPE_SPEED, drive), 0.0, abs(drive) / ESCAPE_SPEED)
            with self.lock:
                self.costmap.clear_obstacles(camera=False)  # the table top stays known
        pose = self._pose(BASE_FRAME, rospy.Time(0)) or pose
        return self._plan(pose, goal_pose)

    def _timed(self, linear: float, angular: float, duration: float) -> None:
        """Drive a fixed twist for ``duration`` sim s (preemption stops it)."""
        end = rospy.Time.now() + rospy.Duration(duration)
        rate = rospy.Rate(self.rate)
        twist = Twist()
        twist.linear.x, twist.angular.z = linear, angular
        while rospy.Time.now() < end and not rospy.is_shutdown():
            if self.server.is_preempt_requested():
                break
            self.cmd_pub.publish(twist)
            rate.sleep()
        self._stop()


def main() -> None:
    rospy.init_node("move_base")
    MoveBase()
    rospy.loginfo("move_base: /move_base ready")
    rospy.spin()
