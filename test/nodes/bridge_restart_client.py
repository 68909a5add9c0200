#!/usr/bin/env python3
"""rostest node: the simulator bridge killed while the robot drives (the launch respawns it:
the world and sim time start again). The goal in flight ends with a reason instead of
hanging; then every server serves again on the restarted simulator: a detection answers,
a bad manipulation goal is refused with its reason, and a navigation goal reaches its pose
(ground truth). No other node died."""

import math
import threading
import time
import unittest

import actionlib
import rosnode
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from nav_msgs.msg import Odometry
from node_pids import node_pids
from rosgraph_msgs.msg import Clock

from tiago_routine.adapters.ros_clients import call_service, run_goal
from tiago_routine.msg import (
    NavigationAction,
    NavigationActionFeedback,
    NavigationGoal,
    ObjectManipulationAction,
    ObjectManipulationGoal,
)
from tiago_routine.srv import DetectedObjects
from tiago_routine.util.conversions import set_pose

BRIDGE = "/sim_bridge"
START_S = 60.0  # wall s for a (re)started server
ENDED_S = 15.0  # wall s within which the goal in flight must end once the bridge is gone
GOAL_S = 200.0  # wall s for a navigation goal
FAR = (4.0, 0.0, 0.0)  # east along the corridor: driving there when the bridge dies
NEAR = (1.0, 0.0, 0.0)  # after the restart (the robot is back at the start)
XY_TOLERANCE = 0.10  # m: localization had to follow the world's reset
UNDER_WAY = 0.5  # m driven towards FAR when the bridge is killed


def position(odometry: Odometry) -> tuple[float, float]:
    p = odometry.pose.pose.position
    return p.x, p.y


def navigation_goal(x: float, y: float, yaw: float) -> NavigationGoal:
    goal = NavigationGoal()
    goal.header.frame_id = "map"
    set_pose(goal.target_pose, (x, y, yaw))
    return goal


class BridgeRestartTest(unittest.TestCase):
    def test_a_restarted_bridge_ends_the_goal_and_everything_serves_again(self):
        rospy.init_node("bridge_restart_client")
        navigation = actionlib.SimpleActionClient("/navigation", NavigationAction)
        manipulation = actionlib.SimpleActionClient(
            "/object_manipulation", ObjectManipulationAction
        )
        for client in (navigation, manipulation):
            self.assertTrue(client.wait_for_server(rospy.Duration(START_S)))
        rospy.wait_for_service("/detected_objects", timeout=START_S)
        before = node_pids()

        statuses: list[str] = []
        rospy.Subscriber(
            "/navigation/feedback",
            NavigationActionFeedback,
            lambda message: statuses.append(message.feedback.status),
        )
        outcome: dict = {}

        def drive() -> None:
            outcome["result"] = run_goal(navigation, navigation_goal(*FAR), GOAL_S, START_S)
            outcome["at"] = time.monotonic()

        driving = threading.Thread(target=drive)
        driving.start()
        deadline = time.monotonic() + START_S
        while "moving" not in statuses:
            self.assertLess(time.monotonic(), deadline, f"never moved: {statuses}")
            time.sleep(0.05)
        # Under way, by distance (sim time runs at what the machine gives: a wall-time wait
        # found the robot arrived on a fast day), well short of the goal.
        odometry: list = []
        watch = rospy.Subscriber(
            "/mobile_base_controller/odom", Odometry, odometry.append, queue_size=100
        )
        while not odometry or math.dist(position(odometry[0]), position(odometry[-1])) < UNDER_WAY:
            self.assertLess(time.monotonic(), deadline, "the robot never got under way")
            time.sleep(0.01)
        watch.unregister()
        rosnode.kill_nodes([BRIDGE])
        killed_at = time.monotonic()
        driving.join(ENDED_S + START_S)
        self.assertIn("result", outcome, "the navigation goal never ended")
        state, text = outcome["result"]
        rospy.loginfo(
            "bridge restart: the goal in flight ended %.1f s after the kill: %s",
            outcome["at"] - killed_at,
            text,
        )
        self.assertEqual(state, GoalStatus.ABORTED, text)
        self.assertTrue(text, "no reason")
        self.assertLess(outcome["at"] - killed_at, ENDED_S, text)

        # The restarted simulator: its clock runs again, from the start.
        clock = rospy.wait_for_message("/clock", Clock, timeout=START_S)
        rospy.loginfo("bridge restart: sim time again at %.2f s", clock.clock.to_sec())

        response = call_service(
            "/detected_objects", DetectedObjects, {"is_ready": True}, START_S, START_S
        )
        rospy.loginfo("bridge restart: Node B answers: %r", response.message)
        self.assertEqual(response.objects, [], "tags seen from the start room")
        self.assertTrue(response.message)

        state, text = run_goal(
            manipulation, ObjectManipulationGoal(modality=False), START_S, START_S
        )
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("nothing is held", text)

        state, text = run_goal(navigation, navigation_goal(*NEAR), GOAL_S, START_S)
        self.assertEqual(state, GoalStatus.SUCCEEDED, text)
        truth = rospy.wait_for_message("/sim/base_pose_ground_truth", Odometry, timeout=10.0)
        p = truth.pose.pose.position
        error = math.hypot(p.x - NEAR[0], p.y - NEAR[1])
        rospy.loginfo("bridge restart: then navigation reached %.3f m from its goal", error)
        self.assertLess(error, XY_TOLERANCE)

        after = node_pids()
        for node, pid in before.items():
            if node != BRIDGE:
                self.assertEqual(after.get(node), pid, f"{node} died or restarted")
        self.assertNotEqual(after.get(BRIDGE), before[BRIDGE], "the bridge was not restarted")


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "bridge_restart_client", BridgeRestartTest)
