#!/usr/bin/env python3
"""rostest node: calls /human_objects_srv in all three modes and checks the answers.

Private params: ``~expected_order`` (a fixed order the node was started with, or empty),
``~rounds`` (how many full orders to ask for).
"""

import time
import unittest

import rosgraph
import rospy
import rostest

from tiago_routine.operations.human_order import parse_order
from tiago_routine.srv import Objs

SERVICE = "/human_objects_srv"
SERVICE_TIMEOUT_S = 20.0
# An answer must come back within this many wall seconds (issue 2: under 50 ms).
MAX_LATENCY_S = 0.05


class HumanNodeClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("human_node_client_test")
        rospy.wait_for_service(SERVICE, timeout=SERVICE_TIMEOUT_S)
        cls.call = rospy.ServiceProxy(SERVICE, Objs, persistent=False)
        cls.expected = parse_order(rospy.get_param("~expected_order", ""))
        cls.rounds = int(rospy.get_param("~rounds", 20))

    def test_1_all_objects_is_a_permutation(self):
        seen = set()
        for _ in range(self.rounds):
            start = time.perf_counter()
            ids = list(self.call(ready=True, all_objs=True).ids)
            latency = time.perf_counter() - start
            self.assertEqual(sorted(ids), [1, 2, 3], f"not a permutation of 1..3: {ids}")
            self.assertLess(latency, MAX_LATENCY_S * 4, f"answer took {latency * 1000:.1f} ms")
            if self.expected is not None:
                self.assertEqual(tuple(ids), self.expected)
            seen.add(tuple(ids))
        if self.expected is None:
            self.assertGreater(len(seen), 1, "random orders never changed over the rounds")

    def test_2_single_object_in_range(self):
        answers = [list(self.call(ready=True, all_objs=False).ids) for _ in range(self.rounds)]
        for ids in answers:
            self.assertEqual(len(ids), 1, f"expected one id, got {ids}")
            self.assertIn(ids[0], (1, 2, 3))

    def test_3_latency(self):
        latencies = []
        for _ in range(50):
            start = time.perf_counter()
            self.call(ready=True, all_objs=True)
            latencies.append(time.perf_counter() - start)
        latencies.sort()
        median = latencies[len(latencies) // 2]
        self.assertLess(median, MAX_LATENCY_S, f"median answer {median * 1000:.1f} ms")

    def test_4_ready_false_shuts_the_node_down(self):
        ids = list(self.call(ready=False, all_objs=True).ids)
        self.assertEqual(ids, [])
        master = rosgraph.Master(rospy.get_name())
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            try:
                master.lookupService(SERVICE)
            except rosgraph.MasterError:
                break  # the service is gone: the node has shut down
            time.sleep(0.1)
        else:
            self.fail("human node still offers its service 10 s after ready: false")
        node_names = rosgraph.Master(rospy.get_name()).getSystemState()
        publishers = {node for _, nodes in node_names[0] for node in nodes}
        self.assertNotIn("/human_node", publishers, "human node still registered")


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "human_node_client", HumanNodeClientTest)
