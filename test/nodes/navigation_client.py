#!/usr/bin/env python3
"""rostest node: /navigation from the start through the corridor to the pick poses and the
delivery approaches, against the simulator's ground truth and contact log; bad goals aborted
with their reason; ObstaclesDetector's circles against the delivery tables' true centres."""

import itertools
import math
import time
import unittest

import actionlib
import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalID, GoalStatus
from cases import skip_unless_selected
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionResult, MoveBaseGoal
from nav_msgs.msg import OccupancyGrid, Odometry
from nav_msgs.srv import GetPlan
from std_msgs.msg import String
from std_srvs.srv import Empty

from sim_bridge.scenario import load_room, load_scenario
from test_support.oracles import delivery_approach, pick_approach
from tiago_routine.adapters.ros_clients import wait_for_result
from tiago_routine.msg import NavigationAction, NavigationGoal
from tiago_routine.operations.local_planner import wrap
from tiago_routine.srv import GetContacts, GetModelState
from tiago_routine.util.paths import config_file

TIMEOUT = 60.0
GOAL_TIMEOUT = 400.0  # wall s per goal
YAW_TOLERANCE = math.radians(3.0)
XY_TOLERANCE = 0.05
REACTION_TIME = 0.2  # s sim from a stop command to the base braking, and settling at rest
BRAKE_WALL_TIME = 0.5  # wall s from a cancel to move_base's stop command
BASE = yaml.safe_load(config_file("controllers.yaml").read_text())["mobile_base_controller"]
COLOURS = {1: "blue", 2: "green", 3: "red"}
NAVIGATION = yaml.safe_load(config_file("navigation.yaml").read_text())
LOCAL_WINDOW = NAVIGATION["costmap"]["local_window"]


def route(scenario, room):
    """The pick approach of each object (red, green, blue: the default scene's green lies on
    the far side), then each delivery approach (map frame, yaw in deg). From one side of the
    pick-up table to the opposite one the route goes round its east end through two crossing
    poses, as the original's navigation tree did: driving round it, the table top's corners
    stay out of the camera's view (a known gap, README "Navigation")."""
    stops, previous = [], None
    table_x, table_y = scenario.pick_table
    half = room.table_half
    for tag_id in (3, 2, 1):
        x, y, yaw = pick_approach(scenario, room, tag_id)
        side = round(math.sin(yaw + math.pi), 3)  # +1: north side (facing -y), -1: south
        if previous is not None and side * previous < 0:
            east = table_x + half + CROSSING_OFFSET
            for sign, heading in ((previous, -90.0 * previous), (side, -90.0 * previous)):
                crossing = (east, table_y + sign * (half + CROSSING_OFFSET / 2), heading)
                stops.append(("crossing east of the table", crossing))
        stops.append((f"pick {COLOURS[tag_id]}", (x, y, math.degrees(yaw))))
        previous = side if side else previous
    for colour in ("red", "green", "blue"):
        x, y, yaw = delivery_approach(scenario, room, colour)
        stops.append((f"deliver {colour}", (x, y, math.degrees(yaw))))
    return stops


CROSSING_OFFSET = 0.65  # m beyond the table's edge: midway to the divider
# m from the waypoint where the next goal is sent: far enough that it takes over before the
# waypoint's fine approach (the last 0.4 m) however long a loaded machine takes to hand over
HANDOVER_DISTANCE = 0.8
# m either side of the waypoint where the base's speed (ground truth) counts: a stop there
# would fall in it. By place, not by time: under load the test's clock lagged the sim's, and
# a window from "now" at the switch held the first goal's ramp from rest (0.29 m/s).
PASSING_WINDOW = 0.3
# m/s the base keeps through a handover on a straight way (a stop and a turn reads ~0; a
# handover a loaded machine sends late finds the base already easing towards the waypoint)
PASSING_SPEED = 0.2


OBSTACLE_TOLERANCE = 0.03


def goal_of(x, y, yaw_deg, frame="map"):
    goal = NavigationGoal()
    goal.header.frame_id = frame
    goal.target_pose.position.x, goal.target_pose.position.y = x, y
    goal.target_pose.orientation.z = math.sin(math.radians(yaw_deg) / 2)
    goal.target_pose.orientation.w = math.cos(math.radians(yaw_deg) / 2)
    return goal


def _distance(odometry: Odometry, point) -> float:
    p = odometry.pose.pose.position
    return math.hypot(point[0] - p.x, point[1] - p.y)


class NavigationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("navigation_client_test")
        rospy.wait_for_service("/sim/get_model_state", timeout=TIMEOUT)
        cls.truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        cls.contacts = rospy.ServiceProxy("/sim/get_contacts", GetContacts)
        cls.client = actionlib.SimpleActionClient("/navigation", NavigationAction)
        assert cls.client.wait_for_server(rospy.Duration(TIMEOUT)), "no /navigation"
        status = rospy.wait_for_message("/localization/status", String, timeout=TIMEOUT)
        assert status.data == "tracking", status.data
        seed = rospy.get_param("~seed", "")
        cls.scenario = load_scenario(seed=None if seed in ("", None) else int(seed))
        cls.room = load_room()
        if seed not in ("", None):  # the start is jittered: give it, as an operator would
            start = cls.scenario.robot
            initial = PoseWithCovarianceStamped()
            initial.header.frame_id = "map"
            initial.pose.pose.position.x, initial.pose.pose.position.y = start.x, start.y
            initial.pose.pose.orientation.z = math.sin(start.yaw / 2)
            initial.pose.pose.orientation.w = math.cos(start.yaw / 2)
            publisher = rospy.Publisher(
                "/initialpose", PoseWithCovarianceStamped, queue_size=1, latch=True
            )
            publisher.publish(initial)
            rospy.sleep(1.0)

    def setUp(self):
        skip_unless_selected(self)

    def robot(self):
        pose = self.truth(model_name="tiago", relative_entity_name="world").pose
        q = pose.orientation
        return pose.position.x, pose.position.y, math.atan2(2 * q.w * q.z, 1 - 2 * q.z * q.z)

    def navigate(self, goal):
        self.client.send_goal(goal)
        self.assertTrue(wait_for_result(self.client, GOAL_TIMEOUT), "no result")
        return self.client.get_state(), self.client.get_goal_status_text(), self.client.get_result()

    def test_1_route_through_the_corridor_to_every_pick_and_delivery_pose(self):
        self.contacts(clear=True)
        for name, (x, y, yaw) in route(self.scenario, self.room):
            state, text, _ = self.navigate(goal_of(x, y, yaw))
            self.assertEqual(state, GoalStatus.SUCCEEDED, f"{name}: {text}")
            tx, ty, tyaw = self.robot()
            error = math.hypot(tx - x, ty - y)
            yaw_error = abs(math.remainder(tyaw - math.radians(yaw), math.tau))
            rospy.loginfo(
                "navigation test: %s: %.1f mm, %.1f deg",
                name,
                error * 1000,
                math.degrees(yaw_error),
            )
            self.assertLess(error, XY_TOLERANCE, f"{name}: {error * 1000:.0f} mm off")
            self.assertLess(yaw_error, YAW_TOLERANCE, f"{name}: {math.degrees(yaw_error):.1f} deg")
            log = self.contacts(clear=True)
            touches = list(zip(log.robot_bodies, log.other_bodies, log.first_times, strict=True))
            self.assertEqual(
                touches, [], f"{name}: the robot touched (body, what, sim s) {touches}"
            )

    def test_2_obstacles_detector_finds_the_delivery_tables(self):
        x, y, yaw = delivery_approach(self.scenario, self.room, "green")
        state, text, result = self.navigate(goal_of(x, y, math.degrees(yaw)))
        self.assertEqual(state, GoalStatus.SUCCEEDED, text)
        found = [(p.position.x, p.position.y) for p in result.obstacle_positions]
        green = next(t for t in self.scenario.delivery_tables if t.colour == "green")
        truths = [(t.x, t.y) for t in self.scenario.delivery_tables] + list(self.scenario.cones)
        ahead = min((math.hypot(x - green.x, y - green.y) for x, y in found), default=math.inf)
        self.assertLess(ahead, OBSTACLE_TOLERANCE, f"the green table: {ahead:.3f} m; {found}")
        # Every circle is a table or a cone (the others may be hidden behind one another) and
        # lies within the tolerance of it.
        for x, y in found:
            nearest = min(math.hypot(x - x0, y - y0) for x0, y0 in truths)
            self.assertLess(
                nearest, OBSTACLE_TOLERANCE, f"circle ({x:.2f}, {y:.2f}): {nearest:.3f} m"
            )
        rospy.loginfo("navigation test: circles %s", [(round(x, 3), round(y, 3)) for x, y in found])

    def test_3_bad_goals_abort_at_once_with_their_reason(self):
        for goal, reason in (
            (goal_of(9.69, -1.0, 0.0), "inside a wall"),
            (goal_of(40.0, 0.0, 0.0), "outside the map"),
            (goal_of(float("nan"), 0.0, 0.0), "non-finite"),
            (goal_of(1.0, 0.0, 0.0, frame="odom"), "only 'map'"),
        ):
            start = time.monotonic()
            state, text, _ = self.navigate(goal)
            self.assertEqual(state, GoalStatus.ABORTED, text)
            self.assertIn(reason, text)
            self.assertLess(time.monotonic() - start, 2.0, f"{reason}: answered too late")

    def test_4_preemption_brakes_the_robot_at_once(self):
        """The cancel goes in with the simulation paused, so that move_base's reaction is
        timed in wall seconds (at RTF 0 a sim-time bound would scale with the machine's load:
        0.52-0.64 s against a 0.5 s bound in four runs on a loaded day) and the braking in sim
        seconds, each against its own bound."""
        move_base = actionlib.SimpleActionClient("/move_base", MoveBaseAction)
        self.assertTrue(move_base.wait_for_server(rospy.Duration(TIMEOUT)))
        pause = rospy.ServiceProxy("/sim/pause", Empty)
        unpause = rospy.ServiceProxy("/sim/unpause", Empty)
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = "map"
        goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = 8.1, -2.0
        goal.target_pose.pose.orientation.w = 1.0
        # One subscription for the whole test (wait_for_message connects anew each call,
        # which at RTF 0 costs tenths of sim seconds); stamps, not arrival times, count.
        odometry, commands = [], []
        subscribers = [
            rospy.Subscriber(
                "/mobile_base_controller/odom", Odometry, odometry.append, queue_size=100
            ),
            rospy.Subscriber(
                "/mobile_base_controller/cmd_vel",
                Twist,
                lambda twist: commands.append((time.monotonic(), twist)),
                queue_size=100,
            ),
        ]
        move_base.send_goal(goal)
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline and not (
            odometry and abs(odometry[-1].twist.twist.linear.x) > 0.2
        ):
            time.sleep(0.002)
        pause()
        try:
            time.sleep(0.2)  # the last /clock and odometry in flight
            speed = abs(odometry[-1].twist.twist.linear.x)
            turning = abs(odometry[-1].twist.twist.angular.z)
            cancelled = odometry[-1].header.stamp
            sent = time.monotonic()
            move_base.cancel_goal()
            braked = None
            while time.monotonic() < sent + BRAKE_WALL_TIME * 4 and braked is None:
                braked = next((t for t, c in list(commands) if t > sent and _is_zero(c)), None)
                time.sleep(0.005)
        finally:
            unpause()
        stopped = None
        while time.monotonic() < deadline and stopped is None:
            for odom in list(odometry):
                twist = odom.twist.twist
                still = abs(twist.linear.x) < 0.01 and abs(twist.angular.z) < 0.01
                if odom.header.stamp > cancelled and still:
                    stopped = odom.header.stamp
                    break
            time.sleep(0.01)
        for subscriber in subscribers:
            subscriber.unregister()
        after = [(round(t - sent, 3), round(c.linear.x, 3)) for t, c in commands if t > sent]
        rospy.loginfo("navigation test: commands after the cancel (wall s, m/s): %s", after[:10])
        speeds = [
            (
                round((o.header.stamp - cancelled).to_sec(), 2),
                round(o.twist.twist.linear.x, 3),
                round(o.twist.twist.angular.z, 3),
            )
            for o in odometry
            if o.header.stamp > cancelled
        ]
        rospy.loginfo("navigation test: after the cancel (sim s, m/s, rad/s): %s", speeds[:30])
        self.assertIsNotNone(braked, "move_base sent no stop for the cancel")
        rospy.loginfo("navigation test: a stop %.3f s wall after the cancel", braked - sent)
        self.assertLess(braked - sent, BRAKE_WALL_TIME)
        self.assertIsNotNone(stopped)
        # The base brakes at its acceleration limits: from `speed` and `turning` that takes the
        # longer of speed / limit and turning / limit; REACTION_TIME on top. The simulation was
        # paused from the cancel until move_base's stop was out: this is sim time only.
        braking = max(
            speed / BASE["max_linear_acceleration"], turning / BASE["max_angular_acceleration"]
        )
        taken = (stopped - cancelled).to_sec()
        rospy.loginfo(
            "navigation test: stopped %.2f s after the cancel at %.2f m/s, %.2f rad/s",
            taken,
            speed,
            turning,
        )
        self.assertLess(
            taken, braking + REACTION_TIME, f"from {speed:.2f} m/s, {turning:.2f} rad/s"
        )
        self.assertTrue(wait_for_result(move_base, 10.0))
        self.assertEqual(move_base.get_state(), GoalStatus.PREEMPTED)

    def _odometry(self):
        odometry = []
        subscriber = rospy.Subscriber(
            "/mobile_base_controller/odom", Odometry, odometry.append, queue_size=100
        )
        return odometry, subscriber

    def _east_of_the_table(self):
        """The waypoint (east side's middle) and the goal beyond it (the south-east crossing)
        on the way south past the pick-up table's east end, after a start at its north-east
        crossing (the tables's surroundings are free in every scene: test_1's route)."""
        table_x, table_y = self.scenario.pick_table
        east = table_x + self.room.table_half + CROSSING_OFFSET
        south = table_y - self.room.table_half - CROSSING_OFFSET
        state, text, _ = self.navigate(goal_of(east, table_y + 1.1, -90.0))
        self.assertEqual(state, GoalStatus.SUCCEEDED, text)
        return (east, table_y, -90.0), (east, south, -90.0)

    def _when_near(self, point, radius):
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline:
            x, y, _ = self.robot()
            if math.hypot(point[0] - x, point[1] - y) < radius:
                return
            time.sleep(0.01)
        self.fail(f"never within {radius} m of {point}")

    def test_5_a_goal_sent_while_another_drives_replaces_it_without_a_stop(self):
        """Node A passes its crossing poses this way: near the waypoint it sends the next
        goal; the base drives on at speed (a stop and a turn to the waypoint's yaw: ~3 s)."""
        waypoint, beyond = self._east_of_the_table()
        track = []
        subscriber = rospy.Subscriber(
            "/sim/base_pose_ground_truth", Odometry, track.append, queue_size=100
        )
        first = actionlib.SimpleActionClient("/navigation", NavigationAction)
        self.assertTrue(first.wait_for_server(rospy.Duration(TIMEOUT)))
        first.send_goal(goal_of(*waypoint))
        # near the waypoint by the simulator's own pose stream: no service round trip, so a
        # loaded machine hands over nearly where a quiet one does
        deadline = time.monotonic() + TIMEOUT
        while not (track and _distance(track[-1], waypoint) < HANDOVER_DISTANCE):
            self.assertLess(time.monotonic(), deadline, f"never near {waypoint}")
            time.sleep(0.002)
        self.client.send_goal(goal_of(*beyond))
        self.assertTrue(wait_for_result(first, TIMEOUT))
        self.assertEqual(first.get_state(), GoalStatus.PREEMPTED)
        self.assertIn("replaced", first.get_goal_status_text())
        self.assertTrue(wait_for_result(self.client, GOAL_TIMEOUT))
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED)
        subscriber.unregister()
        speeds = []
        for before, after in itertools.pairwise(track):
            a, b = before.pose.pose.position, after.pose.pose.position
            dt = (after.header.stamp - before.header.stamp).to_sec()
            if dt > 0 and abs(b.y - waypoint[1]) <= PASSING_WINDOW:
                speeds.append(math.hypot(b.x - a.x, b.y - a.y) / dt)
        rospy.loginfo("navigation test: speeds past the waypoint %s", speeds[::5])
        self.assertTrue(speeds)
        self.assertGreater(min(speeds), PASSING_SPEED, "the base slowed down at the handover")
        x, y, _ = self.robot()
        self.assertLess(math.hypot(x - beyond[0], y - beyond[1]), XY_TOLERANCE)

    def test_6_a_refused_goal_replacing_a_driving_one_stops_the_base(self):
        """Refused by move_base (inside a wall) or by the navigation server itself (the
        frame): either way the goal it replaced does not drive on."""
        for bad, reason in (
            (goal_of(9.69, -2.0, 0.0), "inside a wall"),
            (goal_of(8.0, -2.0, 0.0, frame="odom"), "only 'map'"),
        ):
            waypoint, _ = self._east_of_the_table()
            first = actionlib.SimpleActionClient("/navigation", NavigationAction)
            self.assertTrue(first.wait_for_server(rospy.Duration(TIMEOUT)))
            first.send_goal(goal_of(*waypoint))
            self._when_near(waypoint, 0.8)
            state, text, _ = self.navigate(bad)
            self.assertEqual(state, GoalStatus.ABORTED, text)
            self.assertIn(reason, text)
            odometry, subscriber = self._odometry()
            rospy.sleep(1.5)
            subscriber.unregister()
            self.assertTrue(odometry)
            speed = abs(odometry[-1].twist.twist.linear.x)
            self.assertLess(speed, 0.01, f"{reason}: the base drove on")
            self.assertTrue(wait_for_result(first, TIMEOUT))
            self.assertEqual(first.get_state(), GoalStatus.PREEMPTED)

    def test_7_make_plan_plans_without_driving(self):
        """move_base's ``~make_plan`` (nav_msgs/GetPlan): from the robot to a pick-up pose a
        plan ending there, none for a goal inside a wall; the base stays where it is."""
        rospy.wait_for_service("/move_base/make_plan", timeout=TIMEOUT)
        make_plan = rospy.ServiceProxy("/move_base/make_plan", GetPlan)
        before = self.robot()
        x, y, _ = pick_approach(self.scenario, self.room, 3)
        request = GetPlan._request_class()
        request.goal.header.frame_id = "map"
        request.goal.pose.position.x, request.goal.pose.position.y = x, y
        poses = make_plan(request).plan.poses
        self.assertGreater(len(poses), 1)
        first, last = poses[0].pose.position, poses[-1].pose.position
        self.assertLess(math.hypot(first.x - before[0], first.y - before[1]), 0.1)
        self.assertLess(math.hypot(last.x - x, last.y - y), 0.05)
        request.goal.pose.position.x, request.goal.pose.position.y = 9.69, -1.0  # the divider
        self.assertEqual(make_plan(request).plan.poses, [])
        after = self.robot()
        self.assertLess(math.hypot(after[0] - before[0], after[1] - before[1]), 0.005)

    def test_8_move_base_simple_goal_drives_and_move_base_cancel_stops(self):
        """As rviz and scripts drive move_base: a PoseStamped on /move_base_simple/goal is an
        action goal (its result on /move_base/result); an empty GoalID on /move_base/cancel
        (``rostopic pub /move_base/cancel actionlib_msgs/GoalID -- {}``) stops the base."""
        waypoint, beyond = self._east_of_the_table()
        results = []
        subscriber = rospy.Subscriber("/move_base/result", MoveBaseActionResult, results.append)
        simple = rospy.Publisher("/move_base_simple/goal", PoseStamped, queue_size=1, latch=True)
        cancel = rospy.Publisher("/move_base/cancel", GoalID, queue_size=1)
        rospy.sleep(1.0)  # both subscriptions connected
        try:
            simple.publish(_pose_stamped(*beyond))
            result = self._next_result(results, 0)
            self.assertEqual(result.status.status, GoalStatus.SUCCEEDED, result.status.text)
            x, y, yaw = self.robot()
            self.assertLess(math.hypot(x - beyond[0], y - beyond[1]), XY_TOLERANCE)
            self.assertLess(abs(wrap(yaw - math.radians(beyond[2]))), YAW_TOLERANCE)

            simple.publish(_pose_stamped(*waypoint))
            self._when_moving(0.2)
            cancel.publish(GoalID())
            result = self._next_result(results, 1)
            self.assertEqual(result.status.status, GoalStatus.PREEMPTED, result.status.text)
            odometry, odometry_subscriber = self._odometry()
            rospy.sleep(1.0)
            odometry_subscriber.unregister()
            self.assertLess(abs(odometry[-1].twist.twist.linear.x), 0.01, "the base drove on")
            x, y, _ = self.robot()
            self.assertGreater(math.hypot(x - waypoint[0], y - waypoint[1]), 0.3, "not stopped")
        finally:
            subscriber.unregister()

    def test_9_the_costmaps_are_on_their_topics(self):
        """/move_base/global_costmap/costmap is the whole map in costmap_2d's values (the
        map's walls 100); /move_base/local_costmap/costmap the square around the robot, whose
        centre is free for it (below 99)."""
        known = rospy.wait_for_message("/map", OccupancyGrid, timeout=TIMEOUT)
        costmap = rospy.wait_for_message(
            "/move_base/global_costmap/costmap", OccupancyGrid, timeout=TIMEOUT
        )
        self.assertEqual(costmap.header.frame_id, "map")
        self.assertEqual(
            (costmap.info.width, costmap.info.height), (known.info.width, known.info.height)
        )
        walls = [i for i, value in enumerate(known.data) if value == 100]
        self.assertTrue(walls)
        self.assertTrue(all(costmap.data[i] == 100 for i in walls), "a wall is not lethal")
        self.assertTrue(all(0 <= value <= 100 for value in costmap.data))
        local = rospy.wait_for_message(
            "/move_base/local_costmap/costmap", OccupancyGrid, timeout=TIMEOUT
        )
        x, y, _ = self.robot()
        info, full = local.info, costmap.info
        cells = int(2 * LOCAL_WINDOW / info.resolution) + 1
        col = int((x - info.origin.position.x) / info.resolution)
        row = int((y - info.origin.position.y) / info.resolution)
        offset_col = round((info.origin.position.x - full.origin.position.x) / info.resolution)
        offset_row = round((info.origin.position.y - full.origin.position.y) / info.resolution)
        # centred on the robot, but for where the map's edge clips it
        for index, size, offset, full_size in (
            (col, info.width, offset_col, full.width),
            (row, info.height, offset_row, full.height),
        ):
            self.assertLessEqual(size, cells)
            self.assertTrue(0 <= index < size, "the robot is outside its local costmap")
            clipped = offset == 0 or offset + size == full_size
            self.assertTrue(clipped or abs(index - size // 2) <= 2, "not centred on the robot")
        self.assertLess(local.data[row * info.width + col], 99, "the robot's own cell is lethal")

    def _next_result(self, results, index):
        deadline = time.monotonic() + GOAL_TIMEOUT
        while len(results) <= index:
            self.assertLess(time.monotonic(), deadline, "no result on /move_base/result")
            time.sleep(0.05)
        return results[index]

    def _when_moving(self, speed):
        odometry, subscriber = self._odometry()
        deadline = time.monotonic() + TIMEOUT
        try:
            while not (odometry and abs(odometry[-1].twist.twist.linear.x) > speed):
                self.assertLess(time.monotonic(), deadline, "the base never drove")
                time.sleep(0.005)
        finally:
            subscriber.unregister()


def _pose_stamped(x, y, yaw_deg):
    pose = PoseStamped()
    pose.header.frame_id = "map"
    pose.pose.position.x, pose.pose.position.y = x, y
    pose.pose.orientation.z = math.sin(math.radians(yaw_deg) / 2)
    pose.pose.orientation.w = math.cos(math.radians(yaw_deg) / 2)
    return pose


def _is_zero(twist) -> bool:
    return twist.linear.x == twist.linear.y == twist.angular.z == 0.0


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "navigation_client", NavigationTest)
