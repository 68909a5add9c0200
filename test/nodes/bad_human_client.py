#!/usr/bin/env python3
"""rostest node: plays a faulty human node for Node A — a duplicate id, then an unknown id,
then no answer at all — and asserts that Node A asks exactly ``human_attempts`` times, then
stops cleanly before anything moves, with a status and a report that name every bad answer."""

import json
import time
import unittest
from pathlib import Path

import rospy
import rostest
import yaml
from std_msgs.msg import String

from tiago_routine.srv import Objs, ObjsResponse
from tiago_routine.util.paths import config_file

ANSWERS = ([1, 1, 2], [1, 2, 9])  # then silence
TIMEOUT_S = 90.0


class BadHumanTest(unittest.TestCase):
    def test_node_a_refuses_bad_orders_and_stops_with_the_reasons(self):
        rospy.init_node("bad_human_client")
        config = yaml.safe_load(config_file("routine.yaml").read_text())
        attempts = int(config["recovery"]["human_attempts"])
        answer_timeout = float(config["timeouts"]["human"])
        requests = []

        def answer(request):
            requests.append(request)
            if len(requests) <= len(ANSWERS):
                return ObjsResponse(ids=ANSWERS[len(requests) - 1])
            time.sleep(answer_timeout + 5.0)  # no answer in time
            return ObjsResponse(ids=[1, 2, 3])

        rospy.Service("/human_objects_srv", Objs, answer)
        statuses = []
        rospy.Subscriber("/node_a/status", String, lambda m: statuses.append(m.data))
        deadline = time.monotonic() + TIMEOUT_S
        while not any(s.startswith("failed") for s in statuses):
            self.assertLess(time.monotonic(), deadline, f"Node A did not stop: {statuses}")
            time.sleep(0.2)
        last = statuses[-1]
        self.assertEqual(len(requests), attempts)
        self.assertTrue(all(r.ready and r.all_objs for r in requests))
        for reason in (
            "ask 1: ids [1] more than once in [1, 1, 2]",
            "ask 2: unknown ids [9]",
            f"ask 3: no answer within {answer_timeout:.1f} s",
        ):
            self.assertIn(reason, last)
        self.assertFalse(any(s.startswith(("ready", "order")) for s in statuses), statuses)
        account = json.loads(Path(rospy.get_param("~report")).read_text())
        self.assertEqual(account["order"], [])
        self.assertIn("no valid order from the human node", account["error"])


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "bad_human_client", BadHumanTest)
