#!/usr/bin/env python3
"""rostest node: Node C with Node B, the tag detector and the bridge. For each object: the
robot teleported to a pick pose, Node B's detections, a pick (lifted, nothing else moved
> 5 mm, no contact with the table or the obstacles); then teleported in front of the delivery
table of its colour, a place (upright, within 5 cm of the table's centre). Bad goals abort
with their reason at once.

Private params: ``~seed`` (the scenario's; "" = default), ``~objects`` (ids, in order).
"""

import math
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib.action_client import CommState
from actionlib_msgs.msg import GoalStatus
from cases import skip_unless_selected
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sim_bridge.scenario import load_room, load_scenario
from test_support.oracles import delivery_approach, pick_approach, pick_view_ids
from tiago_routine.adapters.ros_clients import wait_for_result
from tiago_routine.msg import (
    ModelState,
    ObjectManipulationAction,
    ObjectManipulationGoal,
    PickUpObject,
)
from tiago_routine.srv import DetectedObjects, GetContacts, GetModelState, SetModelState

TIMEOUT = 60.0
GOAL_TIMEOUT = 300.0  # wall s per pick or place
MOVED_TOLERANCE = 0.005
PLACE_TOLERANCE = 0.05
TILT_TOLERANCE = math.radians(5.0)
PREEMPT_ROUNDS = 20  # goal, cancel mid-motion, a new goal at once
PREEMPT_DELAYS = (0.0, 0.2, 0.5, 1.0)  # sim s from the first motion's feedback to the cancel
NAMES = {1: "blue_hexagon", 2: "green_triangle", 3: "red_cube"}
COLOURS = {1: "blue", 2: "green", 3: "red"}
BODIES = (*NAMES.values(), "gold_obstacle_4", "gold_obstacle_5", "gold_obstacle_6",
          "gold_obstacle_7")  # fmt: skip


def quaternion_yaw(yaw):
    return math.cos(yaw / 2), math.sin(yaw / 2)


class ManipulationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("manipulation_client_test")
        for service in ("/detected_objects", "/sim/set_model_state", "/sim/get_model_state"):
            rospy.wait_for_service(service, timeout=TIMEOUT)
        cls.detect = rospy.ServiceProxy("/detected_objects", DetectedObjects)
        cls.truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        cls.set_state = rospy.ServiceProxy("/sim/set_model_state", SetModelState)
        cls.contacts = rospy.ServiceProxy("/sim/get_contacts", GetContacts)
        cls.client = actionlib.SimpleActionClient("/object_manipulation", ObjectManipulationAction)
        assert cls.client.wait_for_server(rospy.Duration(TIMEOUT)), "no /object_manipulation"
        seed = rospy.get_param("~seed", "")
        cls.scenario = load_scenario(seed=None if seed in ("", None) else int(seed))
        cls.room = load_room()
        cls.order = [int(i) for i in rospy.get_param("~objects", [3, 1, 2])]
        rospy.ServiceProxy("/sim/reset", Trigger)()

    def setUp(self):
        skip_unless_selected(self)

    # --- helpers ------------------------------------------------------------------------------
    def teleport(self, x, y, yaw):
        state = ModelState(model_name="tiago")
        state.pose.position.x, state.pose.position.y = x, y
        state.pose.orientation.w, state.pose.orientation.z = quaternion_yaw(yaw)
        self.assertTrue(self.set_state(state).success)
        rospy.sleep(0.5)

    def pose(self, name):
        pose = self.truth(model_name=name, relative_entity_name="world").pose
        return pose

    def position(self, name):
        p = self.pose(name).position
        return np.array([p.x, p.y, p.z])

    def pick_pose(self, tag_id):
        return pick_approach(self.scenario, self.room, tag_id)

    def detect_for_pick(self, tag_id):
        """Node B's detections at a pick-up pose, asked as Node A asks (the head sweeps until
        the target and the tags near it are found, not for every id in the catalogue)."""
        return self.detect(is_ready=True, expected_ids=pick_view_ids(self.scenario, tag_id))

    def delivery_pose(self, colour):
        table = next(t for t in self.scenario.delivery_tables if t.colour == colour)
        return (table.x, table.y), delivery_approach(self.scenario, self.room, colour)

    def run_goal(self, goal):
        self.client.send_goal(goal)
        finished = wait_for_result(self.client, GOAL_TIMEOUT)
        if not finished:
            self.client.cancel_goal()
        self.assertTrue(finished, "no result in time")
        return self.client.get_result(), self.client.get_goal_status_text()

    def log_detection_errors(self, response):
        """Node B's error per body (for a failure's diagnosis; Node B's own test bounds it)."""
        robot = self.pose("tiago")
        yaw = 2 * math.atan2(robot.orientation.z, robot.orientation.w)
        origin = np.array([robot.position.x, robot.position.y])
        rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        bodies = [(o.object_id, o.object_position) for o in response.objects]
        bodies += [(o.obstacle_id, o.obstacle_position) for o in response.obstacles]
        errors = {}
        for tag_id, pose in bodies:
            seen = origin + rotation @ np.array([pose.position.x, pose.position.y])
            name = NAMES.get(tag_id, f"gold_obstacle_{tag_id}")
            truth = self.pose(name)
            q, t = pose.orientation, truth.orientation
            seen_yaw = yaw + math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y**2 + q.z**2))
            true_yaw = math.atan2(2 * (t.w * t.z + t.x * t.y), 1 - 2 * (t.y**2 + t.z**2))
            yaw_error = math.degrees(math.remainder(seen_yaw - true_yaw, math.tau))
            xy = float(np.linalg.norm(seen - self.position(name)[:2])) * 1000
            errors[tag_id] = (round(xy, 1), round(yaw_error, 1))
        rospy.loginfo("manipulation test: Node B errors (mm, yaw deg) %s", errors)

    def touches(self):
        response = self.contacts(clear=True)
        return sorted(set(zip(response.robot_bodies, response.other_bodies, strict=True)))

    # --- tests --------------------------------------------------------------------------------
    def test_1_bad_goals_abort_with_their_reason(self):
        goal = ObjectManipulationGoal(modality=True)
        goal.target_object = PickUpObject(object_id=3)
        goal.target_object.object_position.orientation.w = 1.0
        began = time.monotonic()
        result, text = self.run_goal(goal)  # the target is not among the goal's objects
        self.assertFalse(result.is_succeeded)
        self.assertIn("not among the goal's objects", text)
        goal.objects = [PickUpObject(object_id=9)]
        result, text = self.run_goal(goal)
        self.assertIn("unknown id 9", text)
        goal.objects = [PickUpObject(object_id=3)]  # zero quaternion
        result, text = self.run_goal(goal)
        self.assertIn("unit quaternion", text)
        result, text = self.run_goal(ObjectManipulationGoal(modality=False))
        self.assertFalse(result.is_succeeded)
        self.assertIn("nothing is held", text)
        self.assertLess(time.monotonic() - began, 5.0)
        # Out of reach: 1.6 m ahead.
        far = PickUpObject(object_id=3)
        far.object_position.position.x, far.object_position.position.z = 1.6, 0.8
        far.object_position.orientation.w = 1.0
        goal = ObjectManipulationGoal(modality=True, objects=[far], target_object=far)
        result, text = self.run_goal(goal)
        self.assertFalse(result.is_succeeded)
        self.assertIn("no grasp of red_cube can be planned", text)

    def test_2_pick_and_place_every_object(self):
        for tag_id in self.order:
            name = NAMES[tag_id]
            self.teleport(*self.pick_pose(tag_id))
            response = self.detect_for_pick(tag_id)
            ids = [o.object_id for o in response.objects]
            self.assertIn(tag_id, ids, f"Node B did not find {name}: {response.message}")
            self.log_detection_errors(response)
            before = {b: self.position(b) for b in BODIES}
            self.touches()
            goal = ObjectManipulationGoal(modality=True, objects=response.objects)
            goal.header.frame_id = "base_footprint"
            goal.obstacles = response.obstacles
            goal.target_object = next(o for o in response.objects if o.object_id == tag_id)
            result, text = self.run_goal(goal)
            self.assertTrue(result.is_succeeded, f"pick {name}: {text}; contacts {self.touches()}")
            after = {b: self.position(b) for b in BODIES}
            # Carried at home: off its spot, beside the robot, above the floor (at home the
            # hexagon happens to ride at its resting height, so height alone cannot tell).
            robot = self.position("tiago")
            self.assertGreater(np.linalg.norm(after[name] - before[name]), 0.1, f"{name} not taken")
            carried = float(np.hypot(*(after[name][:2] - robot[:2])))
            self.assertLess(carried, 0.45, f"{name} is {carried:.2f} m from the robot: dropped")
            self.assertGreater(after[name][2], 0.6, f"{name} fell")
            for body in BODIES:
                if body != name:
                    moved = float(np.linalg.norm(after[body] - before[body]))
                    self.assertLess(
                        moved, MOVED_TOLERANCE, f"picking {name} moved {body} {moved * 1000:.1f} mm"
                    )
            touched = [(r, o) for r, o in self.touches() if o != name]
            self.assertEqual(touched, [], f"picking {name} the robot touched {touched}")

            centre, stand = self.delivery_pose(COLOURS[tag_id])
            self.teleport(*stand)
            self.touches()
            carried = float(np.hypot(*(self.position(name)[:2] - self.position("tiago")[:2])))
            self.assertLess(
                carried, 0.45, f"{name} {carried:.2f} m from the robot after the teleport"
            )
            goal = ObjectManipulationGoal(modality=False)
            goal.target_object.object_id = tag_id
            result, text = self.run_goal(goal)
            self.assertTrue(result.is_succeeded, f"place {name}: {text}")
            rospy.sleep(1.0)
            pose = self.pose(name)
            q = pose.orientation
            tilt = math.acos(min(1.0, abs(1 - 2 * (q.x**2 + q.y**2))))
            offset = math.hypot(pose.position.x - centre[0], pose.position.y - centre[1])
            rospy.loginfo("manipulation test: %s placed %.1f mm from the centre, tilt %.1f deg",
                          name, offset * 1000, math.degrees(tilt))  # fmt: skip
            log = self.contacts(clear=False)
            touched = list(zip(log.robot_bodies, log.other_bodies, log.first_times, strict=True))
            self.assertLess(
                offset,
                PLACE_TOLERANCE,
                f"{name} placed {offset:.3f} m off, at {np.round(self.position(name), 3)}; "
                f"contacts (robot body, other, first sim s) {touched}",
            )
            self.assertLess(tilt, TILT_TOLERANCE, f"{name} tilted {math.degrees(tilt):.1f} deg")
            self.assertGreater(pose.position.z, self.room.delivery_table["height"], f"{name} fell")
            touched = [(r, o) for r, o in self.touches() if o != name]
            self.assertEqual(touched, [], f"placing {name} the robot touched {touched}")

    def first_pick_goal(self) -> ObjectManipulationGoal:
        """The scene reset, the robot at the first object's pick pose: a pick goal from what
        Node B detects there."""
        rospy.ServiceProxy("/sim/reset", Trigger)()
        tag_id = self.order[0]
        self.teleport(*self.pick_pose(tag_id))
        response = self.detect_for_pick(tag_id)
        target = [o for o in response.objects if o.object_id == tag_id]
        self.assertTrue(target, response.message)
        goal = ObjectManipulationGoal(modality=True, objects=response.objects)
        goal.obstacles, goal.target_object = response.obstacles, target[0]
        return goal

    def test_3_preemption_stops_the_arm_and_releases(self):
        goal = self.first_pick_goal()
        moving = []
        self.client.send_goal(goal, feedback_cb=lambda f: moving.append(f.status))
        deadline = time.monotonic() + GOAL_TIMEOUT
        while not any(s.startswith("moving above") for s in moving):
            self.assertLess(time.monotonic(), deadline, f"never moved: {moving}")
            rospy.sleep(0.05)
        rospy.sleep(0.5)
        self.client.cancel_goal()
        self.assertTrue(wait_for_result(self.client, 10.0))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        stopped = rospy.Time.now()
        rospy.sleep(0.5)
        state = rospy.wait_for_message("/joint_states", JointState, timeout=5.0)
        speeds = dict(zip(state.name, state.velocity, strict=True))
        arm = [abs(speeds[f"arm_{i}_joint"]) for i in range(1, 8)]
        self.assertLess(max(arm), 0.05, f"the arm still moves 0.5 s after the preemption: {arm}")
        rospy.loginfo("manipulation test: preempted at %.2f s sim", stopped.to_sec())
        # Nothing was attached: a new place has nothing to put down.
        _, text = self.run_goal(ObjectManipulationGoal(modality=False))
        self.assertIn("nothing is held", text)

    def test_4_a_goal_sent_right_after_a_cancel_gets_its_result(self):
        """The sequence a client makes when it gives up on a pick and asks for something else:
        both goals end, each with its own terminal state, every time (goal handles of one
        ActionClient, so neither result can hide the other)."""
        pick = self.first_pick_goal()
        client = actionlib.ActionClient("/object_manipulation", ObjectManipulationAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(TIMEOUT)))
        for round_ in range(PREEMPT_ROUNDS):
            moving = threading.Event()

            def on_feedback(_handle, feedback, moving=moving):
                if feedback.status.startswith("moving"):
                    moving.set()

            first = client.send_goal(pick, feedback_cb=on_feedback)
            deadline = time.monotonic() + TIMEOUT
            while not moving.is_set():
                self.assertLess(time.monotonic(), deadline, f"round {round_}: never moved")
                self.assertNotEqual(first.get_comm_state(), CommState.DONE,
                                    f"round {round_}: {first.get_goal_status_text()}")  # fmt: skip
                time.sleep(0.01)
            rospy.sleep(PREEMPT_DELAYS[round_ % len(PREEMPT_DELAYS)])
            first.cancel()
            second = client.send_goal(ObjectManipulationGoal(modality=False))
            deadline = time.monotonic() + TIMEOUT
            while not first.get_comm_state() == second.get_comm_state() == CommState.DONE:
                self.assertLess(
                    time.monotonic(),
                    deadline,
                    f"round {round_}: no result: pick {CommState.to_string(first.get_comm_state())}"
                    f", place {CommState.to_string(second.get_comm_state())}",
                )
                time.sleep(0.01)
            self.assertEqual(first.get_goal_status(), GoalStatus.PREEMPTED,
                             f"round {round_}: pick: {first.get_goal_status_text()}")  # fmt: skip
            self.assertEqual(second.get_goal_status(), GoalStatus.ABORTED, f"round {round_}")
            self.assertIn("nothing is held", second.get_goal_status_text())
        rospy.loginfo("manipulation test: %d preempted picks, each followed by a place goal",
                      PREEMPT_ROUNDS)  # fmt: skip


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "manipulation_client", ManipulationTest)
