#!/usr/bin/env python3
"""rostest node: /tag_detections from the bridge's camera, against the simulator's truth."""

import math
import unittest

import actionlib
import numpy as np
import rospy
import rostest
import tf2_ros
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectoryPoint
from transforms import matrix_from

from tiago_routine.adapters.ros_clients import wait_for_result
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.msg import (
    AprilTagDetectionArray,
    FollowJointTrajectoryAction,
    FollowJointTrajectoryGoal,
    ModelState,
)
from tiago_routine.srv import GetModelState, SetModelState

TIMEOUT = 30.0
TF_CACHE_S = 120.0  # sim s of transforms the test keeps
TAG_TOLERANCE = 0.006  # m; PnP alone is up to ~10 mm off in range, depth-corrected < 5 mm


class TagDetectorTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("tag_detector_client_test")
        rospy.wait_for_service("/sim/set_model_state", timeout=TIMEOUT)
        cls.truth = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        # a loaded detector's latest detection may be many sim seconds old at a high RTF
        cls.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(TF_CACHE_S))
        cls.listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.catalog = load_catalog()
        rospy.ServiceProxy("/sim/reset", Trigger)()
        state = ModelState(model_name="tiago")
        state.pose.position.x, state.pose.position.y = 7.8, -2.0
        state.pose.orientation.w = math.cos(-math.pi / 4)
        state.pose.orientation.z = math.sin(-math.pi / 4)
        assert rospy.ServiceProxy("/sim/set_model_state", SetModelState)(state).success
        head = actionlib.SimpleActionClient(
            "/head_controller/follow_joint_trajectory", FollowJointTrajectoryAction
        )
        assert head.wait_for_server(rospy.Duration(TIMEOUT))
        goal = FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = ["head_1_joint", "head_2_joint"]
        goal.trajectory.points = [
            JointTrajectoryPoint(positions=[0.0, -0.65], time_from_start=rospy.Duration(1.0))
        ]
        head.send_goal(goal)
        assert wait_for_result(head, TIMEOUT)
        rospy.sleep(1.0)
        cls.settled = rospy.Time.now()  # detections before this saw the head moving

    def pose_of(self, name):
        response = self.truth(model_name=name, relative_entity_name="world")
        p, q = response.pose.position, response.pose.orientation
        return matrix_from((p.x, p.y, p.z), (q.w, q.x, q.y, q.z))

    def test_detections_are_where_the_tags_are(self):
        array = None
        for _ in range(20):
            array = rospy.wait_for_message(
                "/tag_detections", AprilTagDetectionArray, timeout=TIMEOUT
            )
            if array.header.stamp >= self.settled and len(array.detections) >= 2:
                break
        self.assertEqual(array.header.frame_id, "xtion_rgb_optical_frame")
        ids = {d.id[0] for d in array.detections}
        self.assertTrue({4, 7} <= ids, f"obstacles 4 and 7 face the robot; saw {ids}")
        camera = self.tf_buffer.lookup_transform(
            "base_footprint", "xtion_rgb_optical_frame", array.header.stamp, rospy.Duration(5.0)
        )
        t, r = camera.transform.translation, camera.transform.rotation
        world_from_camera = self.pose_of("tiago") @ matrix_from(
            (t.x, t.y, t.z), (r.w, r.x, r.y, r.z)
        )
        for detection in array.detections:
            tag_id = detection.id[0]
            self.assertAlmostEqual(detection.size[0], self.catalog[tag_id].tag_size)
            self.assertEqual(detection.pose.header.stamp, array.header.stamp)
            p = detection.pose.pose.pose.position
            seen = world_from_camera @ np.array([p.x, p.y, p.z, 1.0])
            position, quaternion = self.catalog.tag_pose(tag_id)
            true = self.pose_of(self.catalog[tag_id].name) @ matrix_from(position, quaternion)
            error = np.linalg.norm(seen[:3] - true[:3, 3])
            self.assertLess(error, TAG_TOLERANCE, f"tag {tag_id} off by {error * 1000:.1f} mm")

    def test_annotated_image_while_subscribed(self):
        image = rospy.wait_for_message("/tag_detections_image", Image, timeout=TIMEOUT)
        self.assertEqual(image.encoding, "rgb8")
        self.assertEqual(len(image.data), image.width * image.height * 3)


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "tag_detector_client", TagDetectorTest)
