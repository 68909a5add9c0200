#!/usr/bin/env python3
"""rostest node: the bridge keeps its real-time factor and, by default, refuses sim control."""

import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from tiago_routine.msg import ModelState
from tiago_routine.srv import SetModelState


class SimBridgeRealTimeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_bridge_rtf_test")
        rospy.wait_for_service("/sim/set_model_state", timeout=30.0)
        cls.target = float(rospy.get_param("~real_time_factor"))

    def test_real_time_factor_holds(self):
        rospy.wait_for_message("/clock", Clock, timeout=30.0)
        time.sleep(1.0)  # past start-up
        first_sim, first_wall = rospy.get_time(), time.monotonic()
        time.sleep(4.0)
        rate = (rospy.get_time() - first_sim) / (time.monotonic() - first_wall)
        self.assertAlmostEqual(rate, self.target, delta=0.1 * self.target)
        diagnostics = rospy.wait_for_message("/diagnostics", DiagnosticArray, timeout=30.0)
        values = {v.key: v.value for v in diagnostics.status[0].values}
        self.assertAlmostEqual(
            float(values["real_time_factor"]), self.target, delta=0.15 * self.target
        )
        self.assertIn("gl_renderer", values)

    def test_sim_control_is_off_by_default(self):
        state = ModelState(model_name="tiago")
        state.pose.orientation.w = 1.0
        response = rospy.ServiceProxy("/sim/set_model_state", SetModelState)(state)
        self.assertFalse(response.success)
        self.assertIn("enable_sim_control", response.status_message)
        reset = rospy.ServiceProxy("/sim/reset", Trigger)()
        self.assertFalse(reset.success)


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "sim_bridge_rtf_client", SimBridgeRealTimeTest)
