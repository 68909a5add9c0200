#!/usr/bin/env python3
"""rostest node: /detected_objects from each side of the pick-up table vs ground truth.

Private params: ``~expect_camera`` (false: the camera is off, Node B must say so),
``~tolerance`` (m, object centre vs ground truth; default 0.01), ``~occluded_id`` and
``~occluded_view`` (x, y, yaw in deg: a view from which that object's tag is hidden),
``~sweep_check`` (time a full sweep against one for a single id).
"""

import math
import unittest

import numpy as np
import rospy
import rostest
from cases import skip_unless_selected
from std_srvs.srv import Trigger

from tiago_routine.msg import ModelState
from tiago_routine.srv import DetectedObjects, GetModelState, SetModelState

TIMEOUT = 60.0
SIDES = ((-0.27, 0.98, -90), (0.27, 0.98, -90), (0.0, -0.98, 90), (0.98, 0.0, 180), (-0.98, 0.0, 0))
NAMES = {
    1: "blue_hexagon",
    2: "green_triangle",
    3: "red_cube",
    4: "gold_obstacle_4",
    5: "gold_obstacle_5",
    6: "gold_obstacle_6",
    7: "gold_obstacle_7",
}


def planar(position, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0, position[0]], [s, c, 0, position[1]], [0, 0, 1, 0], [0, 0, 0, 1]])


class NodeBTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("node_b_client_test")
        for service in ("/detected_objects", "/sim/set_model_state", "/sim/get_model_state"):
            rospy.wait_for_service(service, timeout=TIMEOUT)
        cls.detect = rospy.ServiceProxy("/detected_objects", DetectedObjects)
        cls.truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        cls.set_state = rospy.ServiceProxy("/sim/set_model_state", SetModelState)
        cls.expect_camera = bool(rospy.get_param("~expect_camera", True))
        cls.tolerance = float(rospy.get_param("~tolerance", 0.01))
        cls.occluded_id = rospy.get_param("~occluded_id", None)
        cls.occluded_view = rospy.get_param("~occluded_view", None)
        rospy.ServiceProxy("/sim/reset", Trigger)()

    def setUp(self):
        skip_unless_selected(self)

    def place_robot(self, x, y, yaw):
        state = ModelState(model_name="tiago")
        state.pose.position.x, state.pose.position.y = x, y
        state.pose.orientation.w, state.pose.orientation.z = math.cos(yaw / 2), math.sin(yaw / 2)
        self.assertTrue(self.set_state(state).success)
        rospy.sleep(0.3)

    def true_position(self, name):
        p = self.truth(model_name=name, relative_entity_name="world").pose.position
        return np.array([p.x, p.y, p.z])

    def test_every_body_in_view_comes_back_at_its_centre(self):
        if not self.expect_camera or self.occluded_id is not None:
            self.skipTest("camera off, or a scene made for the occlusion test")
        table_x, table_y = 7.825, -2.983  # the pick-up table (all scenarios keep it)
        returned = set()
        worst = 0.0
        for dx, dy, yaw_deg in SIDES:
            x, y, yaw = table_x + dx, table_y + dy, math.radians(yaw_deg)
            self.place_robot(x, y, yaw)
            response = self.detect(is_ready=True)
            self.assertEqual(response.header.frame_id, "base_footprint")
            base_inverse = np.linalg.inv(planar((x, y), yaw))
            bodies = [(o.object_id, o.object_position) for o in response.objects]
            bodies += [(o.obstacle_id, o.obstacle_position) for o in response.obstacles]
            for tag_id, pose in bodies:
                self.assertIn(tag_id, NAMES)
                self.assertEqual(
                    tag_id in (1, 2, 3),
                    (tag_id, pose) in [(o.object_id, o.object_position) for o in response.objects],
                )
                truth = base_inverse @ np.array([*self.true_position(NAMES[tag_id]), 1.0])
                seen = np.array([pose.position.x, pose.position.y, pose.position.z])
                error = float(np.linalg.norm(seen - truth[:3]))
                worst = max(worst, error)
                self.assertLess(
                    error,
                    self.tolerance,
                    f"id {tag_id} from side {yaw_deg}: {error * 1000:.1f} mm off",
                )
                returned.add(tag_id)
        # Every object to deliver is found from some side (each stands near an edge); the
        # obstacles need not all be (one may hide another from all five views).
        self.assertTrue({1, 2, 3} <= returned, f"objects never returned: {{1, 2, 3}} - {returned}")
        self.assertTrue(returned & {4, 5, 6, 7}, "no obstacle returned from any side")
        rospy.loginfo("node_b test: worst centre error %.1f mm", worst * 1000)

    def test_nothing_in_view_gives_empty_lists_and_a_reason(self):
        self.place_robot(0.0, 0.0, 0.0)  # the start room: no tags anywhere in view
        response = self.detect(is_ready=True)
        self.assertEqual((list(response.objects), list(response.obstacles)), ([], []))
        expected = "no tags seen" if self.expect_camera else "camera or tag_detector down"
        self.assertIn(expected, response.message)

    def test_an_occluded_tag_is_left_out_and_named(self):
        if self.occluded_id is None:
            self.skipTest("no occlusion in this scene")
        x, y, yaw = self.occluded_view
        self.place_robot(x, y, math.radians(yaw))
        response = self.detect(is_ready=True)
        returned = {o.object_id for o in response.objects}
        self.assertNotIn(self.occluded_id, returned)
        self.assertTrue(response.obstacles, "the occluding obstacle should be seen")
        self.assertIn("not found after the head sweep", response.message)
        self.assertIn(str(self.occluded_id), response.message)

    def test_asking_for_one_id_ends_the_sweep_when_it_is_seen(self):
        if not rospy.get_param("~sweep_check", False):
            self.skipTest("checked on the default scene only")
        dx, dy, yaw = SIDES[0]
        self.place_robot(7.825 + dx, -2.983 + dy, math.radians(yaw))
        began = rospy.Time.now()
        full = self.detect(is_ready=True)
        full_s = (rospy.Time.now() - began).to_sec()
        returned = [o.object_id for o in full.objects] + [o.obstacle_id for o in full.obstacles]
        self.assertTrue(returned, full.message)
        began = rospy.Time.now()
        one = self.detect(is_ready=True, expected_ids=[returned[0]])
        one_s = (rospy.Time.now() - began).to_sec()
        self.assertEqual(one.message, "")
        seen = [o.object_id for o in one.objects] + [o.obstacle_id for o in one.obstacles]
        self.assertIn(returned[0], seen)
        self.assertLess(one_s, full_s, f"one id {one_s:.1f} s, every id {full_s:.1f} s (sim)")

    def test_an_unknown_expected_id_is_refused_with_a_reason(self):
        response = self.detect(is_ready=True, expected_ids=[2, 99])
        self.assertEqual((list(response.objects), list(response.obstacles)), ([], []))
        self.assertIn("unknown expected ids [99]", response.message)

    def test_not_ready_answers_at_once(self):
        response = self.detect(is_ready=False)
        self.assertEqual(list(response.objects), [])
        self.assertIn("not ready", response.message)


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "node_b_client", NodeBTest)
