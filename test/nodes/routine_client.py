#!/usr/bin/env python3
"""rostest node: the whole routine. Waits for Node A's last status while watching the ground
truth, then asserts that every object stands upright on the delivery table of its colour,
that they arrived there in the human node's order, and (extra part) that the tables Node A
found are within 5 cm of the true ones, that no obstacle was pushed 5 cm or more, and that the
robot touched nothing but the objects it picked, with its fingers (the simulator's contact
log). With
``~expected_faults``, that the fault injector injected that many faults; with
``~expected_statuses`` (regular expressions), that Node A said each of them."""

import json
import math
import re
import time
import unittest
from pathlib import Path

import rospy
import rostest
from std_msgs.msg import String

from sim_bridge.routine_report import judge, obstacle_positions, true_poses
from sim_bridge.scenario import load_room, load_scenario
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.operations.human_order import HumanOrder
from tiago_routine.operations.manipulation_planner import FINGER_LINKS
from tiago_routine.srv import GetContacts, GetModelState

TABLE_TOLERANCE = 0.05  # m between a detected delivery table and the true one
PUSH_TOLERANCE = 0.05  # m an obstacle may be nudged (a knocked one moves far more)
POLL_S = 1.0  # wall s between ground-truth samples


class RoutineTest(unittest.TestCase):
    def test_the_routine_delivers_every_object_in_order(self):
        rospy.init_node("routine_client_test")
        timeout = float(rospy.get_param("~timeout", 2400.0))  # wall s: a hang guard
        seed = str(rospy.get_param("~seed", "") or "")
        human_seed = int(rospy.get_param("~human_seed"))
        extra = bool(rospy.get_param("~extra_points_flag", True))
        report_path = Path(rospy.get_param("~report"))
        scenario = load_scenario(rospy.get_param("~scenario", None), int(seed) if seed else None)
        room, catalog = load_room(), load_catalog()
        expected = HumanOrder(catalog.pickable_ids, seed=human_seed).all_objects()
        statuses = []
        rospy.Subscriber("/node_a/status", String, lambda m: statuses.append(m.data))
        rospy.wait_for_service("/sim/get_model_state", timeout=60.0)
        truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)

        def poses():
            return true_poses(truth, catalog)

        obstacles_before = obstacle_positions(truth, catalog)
        arrivals = []
        began_sim, began_wall = rospy.get_time(), time.monotonic()
        deadline = time.monotonic() + timeout
        while not (statuses and statuses[-1].startswith(("finished", "failed"))):
            self.assertLess(time.monotonic(), deadline, f"no end of the routine: {statuses[-3:]}")
            for verdict in judge(scenario, room, catalog, poses()):
                if verdict["on_table"] and verdict["id"] not in arrivals:
                    arrivals.append(verdict["id"])
            time.sleep(POLL_S)
        rospy.sleep(1.0)  # the last object settles
        verdicts = judge(scenario, room, catalog, poses())
        for verdict in verdicts:
            if verdict["on_table"] and verdict["id"] not in arrivals:
                arrivals.append(verdict["id"])
            rospy.loginfo("routine test: %s", verdict)
        rospy.loginfo("routine test: last status %r; arrivals %s", statuses[-1], arrivals)
        rospy.loginfo("routine test: %.1f s sim, %.1f s wall", rospy.get_time() - began_sim,
                      time.monotonic() - began_wall)  # fmt: skip
        log = rospy.ServiceProxy("/sim/get_contacts", GetContacts)(clear=False)
        touched = list(zip(log.robot_bodies, log.other_bodies, log.first_times, strict=True))
        rospy.loginfo("routine test: robot contacts (body, other, first s) %s", touched)
        self.assertTrue(statuses[-1].startswith("finished"), statuses[-1])
        wrong = [v for v in verdicts if not v["correct"]]
        self.assertEqual(wrong, [], f"not upright on the table of their colour: {wrong}")
        self.assertEqual(arrivals, expected, "not delivered in the human node's order")
        account = json.loads(report_path.read_text())
        self.assertEqual(account["order"], expected)
        if extra:
            self.assertEqual(account["tables_source"], "extra part")
            for table in scenario.delivery_tables:
                x, y = account["tables"][table.colour]
                error = math.hypot(x - table.x, y - table.y)
                self.assertLess(error, TABLE_TOLERANCE, f"{table.colour} table {error:.3f} m off")
        rospy.loginfo("routine test: phases %s", account["phases"])
        faults = int(rospy.get_param("~expected_faults", 0))
        if faults:  # test/routine/routine_faults.test: the faults really happened
            injected = rospy.get_param("/fault_injector/injected", [])
            rospy.loginfo("routine test: faults injected %s", injected)
            self.assertEqual(len(injected), faults, f"faults injected: {injected}")
        for pattern in rospy.get_param("~expected_statuses", []):
            self.assertTrue(any(re.search(pattern, s) for s in statuses), f"no {pattern!r}")
        for name, after in obstacle_positions(truth, catalog).items():
            pushed = math.dist(after, obstacles_before[name])
            self.assertLess(pushed, PUSH_TOLERANCE, f"{name} pushed {pushed:.3f} m")
        picked = {catalog[i].name for i in catalog.pickable_ids}
        stray = [
            (body, other, round(t, 1))
            for body, other, t in touched
            if not (body in FINGER_LINKS and other in picked)
        ]
        self.assertEqual(stray, [], "the robot touched (body, other, first sim s)")


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "routine_client", RoutineTest)
