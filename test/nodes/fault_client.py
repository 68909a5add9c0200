#!/usr/bin/env python3
"""rostest node: faults Node A's proxies must survive, on the bridge with Node B, the tag
detector and Node C (each respawned by its launch), at the red cube's pick-up pose.

1. The camera's frames stop for 5 s of sim time while Node B looks: the detection waits
   them out and finds the cube.
2. Node B killed mid-request: the call is made again once the respawned Node B serves, and
   answers.
3. The first grasp slips (the scenario's fault: the link attacher does not hold): the pick
   fails with the reason, the cube is back on the table, nothing is recorded as held; the
   pick again lifts it (ground truth).
4. Node C killed while it carries the cube: the respawned one goes on holding it and puts it
   upright on the red table.
5. Node C killed while the arm moves to pick the hexagon: the goal ends at once with the
   reason (not after its time-out); as Node A would, the test detects again and picks with
   the respawned Node C (up to Node A's pick attempts), which lifts it.
The calls go through ``tiago_routine.adapters.ros_clients``, as Node A's do.
"""

import math
import threading
import time
import unittest

import actionlib
import numpy as np
import rosnode
import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from node_pids import node_pid as pid
from std_srvs.srv import SetBool

from sim_bridge.scenario import load_room, load_scenario
from test_support.oracles import delivery_approach, pick_approach
from tiago_routine.adapters.ros_clients import (
    SERVER_LOST_S,
    call_service,
    run_goal,
    wait_for_action_server,
)
from tiago_routine.msg import (
    ModelState,
    ObjectManipulationAction,
    ObjectManipulationActionFeedback,
    ObjectManipulationGoal,
)
from tiago_routine.srv import DetectedObjects, GetModelState, SetModelState
from tiago_routine.util.paths import config_file

NODE_B, NODE_C = "/node_b_service_server", "/node_c_action_server"
TARGET, TARGET_NAME, TARGET_COLOUR = 3, "red_cube", "red"
SECOND, SECOND_NAME = 1, "blue_hexagon"  # picked in the last test
OUTAGE_S = 5.0  # sim s without camera frames
START_S = 60.0  # wall s for a (re)started server
CALL_S = 120.0  # wall s for one detection
GOAL_S = 300.0  # wall s for one pick or place
NOTICE_S = SERVER_LOST_S + 3.0  # wall s within which a dead server must end the goal
PLACE_TOLERANCE = 0.05  # m from the table's centre
PICK_ATTEMPTS = yaml.safe_load(config_file("routine.yaml").read_text())["recovery"]["pick_attempts"]
TILT_TOLERANCE = math.radians(5.0)


def kill(node: str) -> int:
    """Kill ``node`` (its launch respawns it); returns the killed process's pid."""
    before = pid(node)
    assert before is not None, f"{node} is not running"
    rosnode.kill_nodes([node])
    return before


class FaultTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fault_client")
        for service in ("/detected_objects", "/sim/set_model_state", "/sim/set_camera"):
            rospy.wait_for_service(service, timeout=START_S)
        cls.truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        cls.set_camera = rospy.ServiceProxy("/sim/set_camera", SetBool)
        cls.manipulation = actionlib.SimpleActionClient(
            "/object_manipulation", ObjectManipulationAction
        )
        assert cls.manipulation.wait_for_server(rospy.Duration(START_S)), "no Node C"
        cls.scenario, cls.room = load_scenario("slipping"), load_room()
        cls.set_state = rospy.ServiceProxy("/sim/set_model_state", SetModelState)
        cls.teleport(*pick_approach(cls.scenario, cls.room, TARGET))

    # --- helpers ------------------------------------------------------------------------------
    @classmethod
    def teleport(cls, x: float, y: float, yaw: float) -> None:
        state = ModelState(model_name="tiago")
        state.pose.position.x, state.pose.position.y = x, y
        state.pose.orientation.z, state.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        assert cls.set_state(state).success
        rospy.sleep(0.5)

    def position(self, name: str) -> np.ndarray:
        p = self.truth(model_name=name, relative_entity_name="world").pose.position
        return np.array([p.x, p.y, p.z])

    def detect(self):
        return call_service(
            "/detected_objects",
            DetectedObjects,
            {"is_ready": True, "expected_ids": [TARGET]},
            CALL_S,
            START_S,
        )

    def pick_goal(self, tag_id: int = TARGET) -> ObjectManipulationGoal:
        response = call_service(
            "/detected_objects", DetectedObjects, {"is_ready": True}, CALL_S, START_S
        )
        target = [o for o in response.objects if o.object_id == tag_id]
        self.assertTrue(target, f"Node B did not find id {tag_id}: {response.message}")
        goal = ObjectManipulationGoal(modality=True, objects=response.objects)
        goal.header.frame_id = "base_footprint"
        goal.obstacles, goal.target_object = response.obstacles, target[0]
        return goal

    def wait_respawned(self, node: str, killed: int) -> None:
        deadline = time.monotonic() + START_S
        while pid(node) in (None, killed):
            self.assertLess(time.monotonic(), deadline, f"{node} was not respawned")
            time.sleep(0.2)

    # --- tests --------------------------------------------------------------------------------
    def test_1_detection_waits_out_a_camera_outage(self):
        self.assertTrue(self.set_camera(False).success)
        began = rospy.Time.now()

        def camera_back() -> None:
            rospy.sleep(OUTAGE_S)
            self.set_camera(True)

        threading.Thread(target=camera_back, daemon=True).start()
        response = self.detect()
        took = (rospy.Time.now() - began).to_sec()
        rospy.loginfo("faults: detection through a %.0f s outage took %.1f s sim", OUTAGE_S, took)
        self.assertIn(TARGET, [o.object_id for o in response.objects], response.message)
        self.assertGreaterEqual(took, OUTAGE_S, "answered before the camera came back")

    def test_2_node_b_killed_mid_request_answers_once_respawned(self):
        answer: dict = {}

        def ask() -> None:
            try:
                answer["response"] = self.detect()
            except Exception as error:  # reported below
                answer["error"] = error

        asking = threading.Thread(target=ask)
        asking.start()
        time.sleep(1.0)  # Node B is sweeping its head
        killed = kill(NODE_B)
        asking.join(CALL_S + START_S)
        self.assertNotEqual(pid(NODE_B), killed, "Node B was not killed")
        self.assertNotIn("error", answer, f"the detection failed: {answer.get('error')}")
        response = answer["response"]
        self.assertIn(TARGET, [o.object_id for o in response.objects], response.message)

    def test_3_a_slipping_grasp_fails_and_the_pick_again_holds(self):
        resting = self.position(TARGET_NAME)
        state, text = run_goal(self.manipulation, self.pick_goal(), GOAL_S, START_S)
        rospy.loginfo("faults: the slipping pick: %s", text)
        self.assertEqual(state, GoalStatus.ABORTED, text)
        self.assertIn("slipped", text)
        dropped = self.position(TARGET_NAME)
        self.assertLess(
            abs(dropped[2] - resting[2]), 0.01, f"the cube is not on the table: {dropped}"
        )
        self.assertFalse(rospy.has_param(f"{NODE_C}/held"), "a slipped object recorded as held")
        state, text = run_goal(self.manipulation, self.pick_goal(), GOAL_S, START_S)
        self.assertEqual(state, GoalStatus.SUCCEEDED, text)
        carried = self.position(TARGET_NAME)  # at home, beside the robot
        self.assertGreater(np.linalg.norm(carried - dropped), 0.1, "the cube was not taken")
        self.assertGreater(carried[2], resting[2] + 0.02, "the cube was not lifted")

    def test_4_node_c_killed_while_carrying_then_places(self):
        self.assertTrue(rospy.has_param(f"{NODE_C}/held"), "Node C does not record what it holds")
        killed = kill(NODE_C)
        self.wait_respawned(NODE_C, killed)
        self.teleport(*delivery_approach(self.scenario, self.room, TARGET_COLOUR))
        goal = ObjectManipulationGoal(modality=False)
        goal.target_object.object_id = TARGET
        status, text = run_goal(self.manipulation, goal, GOAL_S, START_S)
        self.assertEqual(status, GoalStatus.SUCCEEDED, text)
        rospy.sleep(1.0)
        table = next(t for t in self.scenario.delivery_tables if t.colour == TARGET_COLOUR)
        pose = self.truth(model_name=TARGET_NAME, relative_entity_name="world").pose
        q = pose.orientation
        tilt = math.acos(min(1.0, abs(1 - 2 * (q.x**2 + q.y**2))))
        offset = math.hypot(pose.position.x - table.x, pose.position.y - table.y)
        rospy.loginfo("faults: placed after the restart %.1f mm off", offset * 1000)
        self.assertLess(offset, PLACE_TOLERANCE)
        self.assertLess(tilt, TILT_TOLERANCE)
        self.assertFalse(rospy.has_param(f"{NODE_C}/held"), "still recorded as held")

    def test_5_node_c_killed_mid_pick_then_the_pick_again(self):
        self.teleport(*pick_approach(self.scenario, self.room, SECOND))
        goal = self.pick_goal(SECOND)
        resting = self.position(SECOND_NAME)
        statuses: list[str] = []
        outcome: dict = {}
        sub = rospy.Subscriber(
            "/object_manipulation/feedback",
            ObjectManipulationActionFeedback,
            lambda message: statuses.append(message.feedback.status),
        )

        def pick() -> None:
            outcome["result"] = run_goal(self.manipulation, goal, GOAL_S, START_S)
            outcome["at"] = time.monotonic()

        picking = threading.Thread(target=pick)
        picking.start()
        deadline = time.monotonic() + GOAL_S
        while not any(s.startswith("moving") for s in statuses):  # the arm on its way
            self.assertLess(time.monotonic(), deadline, f"the arm never moved: {statuses}")
            time.sleep(0.05)
        sub.unregister()
        killed, at = kill(NODE_C), time.monotonic()
        picking.join(GOAL_S)
        state, text = outcome["result"]
        rospy.loginfo("faults: the killed pick ended in %.1f s: %s", outcome["at"] - at, text)
        self.assertEqual(state, GoalStatus.ABORTED, text)
        self.assertIn("went away", text)
        self.assertLess(outcome["at"] - at, NOTICE_S, "the dead server was noticed late")
        self.wait_respawned(NODE_C, killed)
        moved = np.linalg.norm(self.position(SECOND_NAME) - resting)
        rospy.loginfo("faults: the killed pick moved the hexagon %.1f mm", moved * 1000)
        # As Node A: once Node C serves again (its arm tucked), detect again and pick, up to
        # its pick attempts.
        self.assertTrue(wait_for_action_server(self.manipulation, START_S), "no Node C again")
        # It backed out along the route its predecessor recorded: home, the record gone.
        self.assertFalse(rospy.has_param(f"{NODE_C}/route"), "the route is still recorded")
        for attempt in range(1, PICK_ATTEMPTS + 1):
            state, text = run_goal(self.manipulation, self.pick_goal(SECOND), GOAL_S, START_S)
            rospy.loginfo("faults: the pick again, attempt %d: %s", attempt, text)
            if state == GoalStatus.SUCCEEDED:
                break
        self.assertEqual(state, GoalStatus.SUCCEEDED, text)
        self.assertTrue(self.manipulation.get_result().is_succeeded, text)
        lifted = self.position(SECOND_NAME)
        self.assertGreater(np.linalg.norm(lifted - resting), 0.1, "the hexagon was not taken")
        self.assertGreater(lifted[2], 0.6, "the hexagon fell")


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "fault_client", FaultTest)
