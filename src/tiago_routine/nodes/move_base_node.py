"""move_base: ``/move_base`` (move_base_msgs/MoveBaseAction) on our costmap, global planner and
local controller (operations.costmap, global_planner, local_planner).

The costmap's obstacle layers come from ``/scan`` (always) and, while a goal is active, from
the depth camera (points between ``costmap.camera_height_band`` above the floor, projected
down: the pick-up table's top, which the laser's plane passes under). A goal is refused with
its reason at once when it is malformed, outside the map, inside a wall or in collision, or
unreachable; during the drive the plan is refreshed every REPLAN_PERIOD, and when the robot is
blocked for ``recovery.stuck_time`` (or makes no progress for STALL_FACTOR times that) it runs
recoveries in turn (replan, rotate in place, move away and clear the obstacle layers; blocked,
no rotation), aborting with the reason after ``recovery.max_recoveries``; blocked near a goal
the costmap now has in collision, it aborts at once. A cancel stops the base at once; a new
goal replaces the active one without a stop (as move_base's: the base drives on at its speed,
ramping from it to the new plan's), so a caller can pass through a waypoint. The plan is
published on ``~plan`` (nav_msgs/Path) for inspection; ``~make_plan`` (nav_msgs/GetPlan)
answers with a plan on the current costmap without driving it, as move_base's; its users'
topics (``/move_base_simple/goal``, the costmaps) live in adapters.move_base_topics.
"""

from __future__ import annotations

import math
import threading
import time

import actionlib
import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist
from move_base_msgs.msg import (
    MoveBaseAction,
    MoveBaseFeedback,
    MoveBaseResult,
)
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan, GetPlanResponse
from sensor_msgs.msg import CameraInfo, Image, LaserScan

from tiago_routine.adapters.action_servers import keep_status_through_clock_jumps
from tiago_routine.adapters.move_base_topics import MoveBaseTopics
from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup, transform_points3d
from tiago_routine.models.occupancy_grid import grid_from_message
from tiago_routine.operations.costmap import Costmap, CostmapSettings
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
from tiago_routine.util.depth_image import binned_camera_matrix, depth_points
from tiago_routine.util.names import (
    BASE_FRAME,
    CMD_VEL_TOPIC,
    DECIMATED_DEPTH_INFO_TOPIC,
    DECIMATED_DEPTH_TOPIC,
    MAP_FRAME,
    ODOM_FRAME,
    SCAN_TOPIC,
)
from tiago_routine.util.navigation_config import load_navigation_config
from tiago_routine.util.planar import (
    compose,
    from_transform,
    scan_points,
    set_pose,
    transform_points,
    yaw_of,
)
from tiago_routine.util.pose_checks import navigation_goal_problem

REPLAN_PERIOD = 2.0  # s (sim)
SELF_FILTER = 0.1  # m beyond the robot's radius: camera points this near are the robot itself
TF_TIMEOUT = 0.3  # s (wall)
# A depth frame counts only if the camera turned less than HEAD_STEADY_ANGLE (rad) on the
# robot in the HEAD_STEADY_WINDOW (s sim) before it (see MoveBase._camera_turning)
HEAD_STEADY_WINDOW = 0.1
HEAD_STEADY_ANGLE = 0.005
# tolerances an arrival checked after the settling may be off (the pose's lag under load moved
# it 1-2 deg past the 1 deg tolerance: a turn back and another settling, 0.5-1 s a goal)
ARRIVAL_SLACK = 1.5  # the truth stays within the navigation tests' 5 cm and 3 deg
FRESH_POSE_TIMEOUT = 3.0  # s (wall) waiting for a pose stamped after the settling
ESCAPE_SPEED = 0.1  # m/s, a recovery's drive away from an obstacle
ESCAPE_ANGULAR = 0.5  # rad/s, its turn first
STALL_FACTOR = 3  # no distance progress for this many stuck_times (while not blocked): stuck
# replans in a row that find the goal in collision abort it, as it would have been refused at
# the start: the drive on to be blocked there and refused by recovery 1 cost a routine ~5 s
# (bench seeds 5 and 9: a delivery table beside the observation spot)
COLLISION_REPLANS = 2
HANDOVER_S = 0.5  # s (sim): a goal replacing another this soon ramps from the base's speed
# s (sim): the local planner ramps over the sim time since its last command, at most this
# (the base's cmd_vel timeout). A loop late by 0.2 s then braked at one nominal period's ramp
# (a goal overrun by 0.35 m); catching up, several commands at one sim instant ramped one
# period each (the commands ran ahead of the base: 0.02 m/s asked, 0.32 driven).
MAX_CONTROL_PERIOD = 0.25
# s (sim): the base is driven only on odometry at most this old (the bridge's is at 50 Hz;
# 0.2-0.3 s a few times a run on a loaded machine; the stop rule looks 0.6 s of travel ahead)
MAX_POSE_AGE = 0.3


def _path_message(path: np.ndarray) -> Path:
    message = Path()
    message.header.frame_id, message.header.stamp = MAP_FRAME, rospy.Time.now()
    for x, y in path:
        pose = PoseStamped()
        pose.header = message.header
        set_pose(pose.pose, (x, y, 0.0))
        message.poses.append(pose)
    return message


def _times(state_time: dict[str, float]) -> str:
    return ", ".join(f"{state or 'start'} {s:.1f}" for state, s in state_time.items())


class MoveBase:
    def __init__(self) -> None:
        config = load_navigation_config()
        self.config = config
        self.costmap_settings = CostmapSettings.from_config(config)
        self.local_settings = LocalPlannerSettings.from_config(config)
        self.recovery = config["recovery"]
        self.cost_scale = float(config["costmap"]["cost_scale"])
        self.replan_hysteresis = float(config["global_planner"]["replan_hysteresis"])
        self.height_band = tuple(config["costmap"]["camera_height_band"])
        self.camera_range = float(config["costmap"]["camera_range"])
        self.camera_stride = int(config["costmap"]["camera_stride"])
        self.rate = float(config["local_planner"]["rate"])
        self.arrival_settle = float(config["local_planner"]["arrival_settle"])
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.costmap: Costmap | None = None
        self.lock = threading.Lock()
        self.camera_matrix = None
        self.depth_sub = None
        self.handover: tuple[tuple[float, float], rospy.Time] | None = None  # (v, w), when
        self.cmd_pub = rospy.Publisher(CMD_VEL_TOPIC, Twist, queue_size=1)
        self.plan_pub = rospy.Publisher("~plan", Path, queue_size=1, latch=True)
        rospy.Subscriber("/map", OccupancyGrid, self.on_map, queue_size=1)
        rospy.Subscriber(SCAN_TOPIC, LaserScan, self.on_scan, queue_size=1)
        rospy.Subscriber(DECIMATED_DEPTH_INFO_TOPIC, CameraInfo, self.on_info)
        self.server = actionlib.SimpleActionServer(
            "/move_base", MoveBaseAction, execute_cb=self.execute, auto_start=False
        )
        # Brake the moment a cancel arrives, not at the control loop's next turn.
        self.server.register_preempt_callback(self._on_preempt)
        self.server.start()
        keep_status_through_clock_jumps(self.server)
        rospy.Service("~make_plan", GetPlan, self.on_make_plan)
        self.topics = MoveBaseTopics(
            lambda: self.costmap,
            self._robot_xy,
            self.lock,
            MAP_FRAME,
            float(config["costmap"]["publish_rate"]),
            float(config["costmap"]["local_window"]),
        )

    # --- sensors -----------------------------------------------------------------------------
    def on_map(self, message: OccupancyGrid) -> None:
        with self.lock:
            self.costmap = Costmap(grid_from_message(message), self.costmap_settings)
        rospy.loginfo("move_base: costmap %dx%d", message.info.width, message.info.height)

    def _robot_xy(self) -> tuple[float, float] | None:
        pose = self._pose(BASE_FRAME, rospy.Time(0))
        return None if pose is None else (pose[0], pose[1])

    def on_info(self, info: CameraInfo) -> None:
        self.camera_matrix = binned_camera_matrix(
            info.K, info.binning_x, info.binning_y, (info.roi.x_offset, info.roi.y_offset)
        )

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
        try:
            return from_transform(lookup(self.tf_buffer, MAP_FRAME, frame, stamp, TF_TIMEOUT))
        except TF_ERRORS:
            return None

    def on_scan(self, scan: LaserScan) -> None:
        if self.costmap is None:
            return
        laser = self._pose(scan.header.frame_id, scan.header.stamp)
        if laser is None:
            return
        ranges = np.asarray(scan.ranges, float)
        no_hit = ~np.isfinite(ranges)
        ranges = np.where(no_hit, self.costmap_settings.laser_clear_range + 1.0, ranges)
        points = transform_points(laser, scan_points(ranges, scan.angle_min, scan.angle_increment))
        with self.lock:
            self.costmap.mark_laser(laser[:2], points[~no_hit], misses=points[no_hit])

    def _camera_turning(self, frame: str, stamp: rospy.Time) -> bool:
        """Whether the camera turned on the robot in the HEAD_STEADY_WINDOW before ``stamp``.
        The head's tf comes from robot_state_publisher, which keeps only the latest joint
        state: on a loaded machine it skips some, and a pose between two far-apart ones is
        interpolated; while the head turns that puts the floor above the obstacle band."""
        try:
            before, now = (
                lookup(self.tf_buffer, BASE_FRAME, frame, at, TF_TIMEOUT).transform.rotation
                for at in (stamp - rospy.Duration(HEAD_STEADY_WINDOW), stamp)
            )
        except TF_ERRORS:
            return True
        dot = abs(before.x * now.x + before.y * now.y + before.z * now.z + before.w * now.w)
        return 2.0 * math.acos(min(1.0, dot)) > HEAD_STEADY_ANGLE

    def on_depth(self, depth: Image) -> None:
        if self.costmap is None or self.camera_matrix is None or depth.encoding != "32FC1":
            return
        if self._camera_turning(depth.header.frame_id, depth.header.stamp):
            return
        try:
            transform = lookup(
                self.tf_buffer, MAP_FRAME, depth.header.frame_id, depth.header.stamp, TF_TIMEOUT
            )
        except TF_ERRORS:
            return
        image = np.frombuffer(depth.data, np.float32).reshape(depth.height, depth.width)
        points = depth_points(image, self.camera_matrix, self.camera_stride, self.camera_range)
        world = transform_points3d(transform.transform, points)
        band = (world[:, 2] > self.height_band[0]) & (world[:, 2] < self.height_band[1])
        base = self._pose(BASE_FRAME, depth.header.stamp)
        if base is not None:
            near = np.hypot(world[:, 0] - base[0], world[:, 1] - base[1])
            band &= near > self.costmap_settings.robot_radius + SELF_FILTER
        with self.lock:
            self.costmap.mark_camera(world[band, :2])

    def _camera(self, on: bool) -> None:
        if on and self.depth_sub is None:
            self.depth_sub = rospy.Subscriber(
                DECIMATED_DEPTH_TOPIC, Image, self.on_depth, queue_size=1, buff_size=2**22
            )
        elif not on and self.depth_sub is not None:
            self.depth_sub.unregister()
            self.depth_sub = None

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
        self.plan_pub.publish(_path_message(path))
        return path

    def on_make_plan(self, request) -> GetPlanResponse:
        """As move_base's ``~make_plan``: a plan on the current costmap without driving it;
        from ``start`` (the robot's pose when its frame is empty), empty when there is none
        (the reason is logged). ``tolerance`` is not used: the goal itself is planned to."""
        response = GetPlanResponse()
        response.plan.header.frame_id, response.plan.header.stamp = MAP_FRAME, rospy.Time.now()
        goal = request.goal
        if goal.header.frame_id != MAP_FRAME or request.start.header.frame_id not in (
            "",
            MAP_FRAME,
        ):
            rospy.logwarn("move_base: make_plan: start and goal must be in %s", MAP_FRAME)
            return response
        if request.start.header.frame_id:
            start = (request.start.pose.position.x, request.start.pose.position.y)
        else:
            located = self._robot_pose()
            if located is None:
                rospy.logwarn("move_base: make_plan: no robot pose")
                return response
            start = located[0][:2]
        if self.costmap is None:
            rospy.logwarn("move_base: make_plan: no map received on /map")
            return response
        try:
            with self.lock:
                self.costmap.update()
                path = plan(
                    self.costmap,
                    start,
                    (goal.pose.position.x, goal.pose.position.y),
                    self.cost_scale,
                )
        except PlanningError as error:
            rospy.logwarn("move_base: make_plan: %s", error)
            return response
        response.plan = _path_message(path)
        return response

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
        self._camera(True)
        replaced = False
        try:
            replaced = self._drive(goal_pose, path)
        except rospy.ROSTimeMovedBackwardsException:
            self._refuse("sim time moved back: the simulator restarted")
        finally:
            if not replaced:
                self._stop()
                self._camera(False)

    def _drive(self, goal_pose: tuple, path: np.ndarray) -> bool:
        """Follow ``path`` to ``goal_pose`` and end the goal; True when a new goal replaced
        it (the base is left driving: the next goal ramps from ``self.handover``)."""
        local = LocalPlanner(self.local_settings)
        local.set_plan(path, goal_pose[2])
        handover, self.handover = self.handover, None
        if handover is not None and (rospy.Time.now() - handover[1]).to_sec() < HANDOVER_S:
            local.reset_velocity(handover[0])
        rate = rospy.Rate(self.rate)
        started = rospy.Time.now()
        last_plan = last_command = started
        best_distance, best_time = math.inf, started
        recoveries = 0
        blocked_since, command_state = None, ""
        in_collision = 0  # replans in a row that found the goal in collision
        settled = False
        state_time: dict[str, float] = {}  # sim s in each controller state (for the log)
        feedback = MoveBaseFeedback()
        while not rospy.is_shutdown():
            if self.server.is_preempt_requested():
                if self.server.is_new_goal_available():
                    self.handover = (local.velocity, rospy.Time.now())
                    rospy.loginfo(
                        "move_base: replaced by a new goal after %.1f s: %s",
                        (rospy.Time.now() - started).to_sec(), _times(state_time),
                    )  # fmt: skip
                    self.server.set_preempted(MoveBaseResult(), "replaced by a new goal")
                    return True
                self._stop()
                rospy.loginfo("move_base: preempted")
                self.server.set_preempted(MoveBaseResult(), "preempted")
                return False
            now = rospy.Time.now()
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
            if (now - started).to_sec() > float(self.recovery["goal_timeout"]):
                return self._refuse(f"goal not reached within {self.recovery['goal_timeout']} s")
            distance = math.hypot(goal_pose[0] - pose[0], goal_pose[1] - pose[1])
            remaining = local.remaining() if distance > local.settings.xy_tolerance else 0.0
            if remaining < best_distance - float(self.recovery["progress_distance"]):
                best_distance, best_time = remaining, now
            if blocked_since is None and command_state == "blocked":
                blocked_since = now
                # Blocked near a goal now seen in collision: no wait or recovery can reach it
                # (in the last 0.4 m no replan looks: seeds 1 and 5 waited 8 s to be refused).
                with self.lock:
                    self.costmap.update()
                    collision = goal_collision(self.costmap, goal_pose[:2])
                if collision:
                    return self._refuse(f"{collision} (blocked on the way)")
            elif command_state != "blocked":
                blocked_since = None
            stuck_time = float(self.recovery["stuck_time"])
            blocked = blocked_since is not None and (now - blocked_since).to_sec() > stuck_time
            # Progress is along the plan (detours count); turning and aligning make none, so
            # only a long wait without it counts.
            idle = (now - best_time).to_sec() > STALL_FACTOR * stuck_time
            if blocked or idle:
                recoveries += 1
                if recoveries > int(self.recovery["max_recoveries"]):
                    return self._refuse(
                        f"no progress after {recoveries - 1} recoveries "
                        f"({distance:.2f} m from the goal)"
                    )
                why = "blocked" if blocked else f"no progress ({command_state})"
                try:
                    path = self._recover(recoveries, pose, goal_pose, why, blocked)
                except PlanningError as error:
                    return self._refuse(f"recovery {recoveries} could not replan: {error}")
                local.set_plan(path, goal_pose[2])
                local.reset_velocity()
                best_distance, best_time, last_plan = math.inf, rospy.Time.now(), rospy.Time.now()
                blocked_since, command_state = None, ""
                continue
            if (
                now - last_plan
            ).to_sec() > REPLAN_PERIOD and distance > local.settings.fine_approach_distance:
                try:
                    path = self._plan(pose, goal_pose, local.ahead(pose[0], pose[1]))
                    in_collision = 0
                    if path is not None:
                        # Progress counts along the new plan: one round the far side of an
                        # obstacle first seen now is longer, and that is no stall.
                        local.set_plan(path, goal_pose[2])
                        best_distance, best_time = local.remaining(), now
                except PlanningError as error:
                    in_collision = (
                        in_collision + 1 if isinstance(error, GoalInCollisionError) else 0
                    )
                    if in_collision >= COLLISION_REPLANS:
                        return self._refuse(f"{error} (on {in_collision} replans in a row)")
                    rospy.logwarn_throttle(2.0, "move_base: replanning failed: %s", error)
                last_plan = now
            with self.lock:
                clearance = self.costmap.local_clearance(pose[0], pose[1])
                unmapped = self.costmap.unmapped_clearance(pose[0], pose[1])
            dt = min(max(0.0, (now - last_command).to_sec()), MAX_CONTROL_PERIOD)
            last_command = now
            command = local.command(pose, clearance, dt, unmapped)
            state_time[command_state] = state_time.get(command_state, 0.0) + dt
            command_state = command.state
            arrived = command.state == "arrived" or (
                settled and self._within_slack(distance, abs(wrap(goal_pose[2] - pose[2])))
            )
            if arrived and not settled:
                # Under load the pose (tf) can lag the robot: stand still, look again.
                self._stop()
                settled = True
                self._wait_for_fresh_pose(rospy.Time.now() + rospy.Duration(self.arrival_settle))
                continue
            settled = arrived
            if arrived:
                self._stop()
                rospy.loginfo(
                    "move_base: goal reached (%.3f m, %.1f deg) in %.1f s: %s",
                    distance,
                    math.degrees(abs(wrap(goal_pose[2] - pose[2]))),
                    (now - started).to_sec(),
                    _times(state_time),
                )
                self.server.set_succeeded(MoveBaseResult(), "goal reached")
                return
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

    def _within_slack(self, distance: float, yaw_error: float) -> bool:
        """Whether a robot that stood still after arriving is still near enough: ARRIVAL_SLACK
        times the tolerances (what the pose moved while it settled is its lag, not motion)."""
        s = self.local_settings
        return distance <= ARRIVAL_SLACK * s.xy_tolerance and (
            yaw_error <= ARRIVAL_SLACK * s.yaw_tolerance
        )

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
