#!/usr/bin/env python3
"""rostest node: the sim_bridge's ROS interface against the simulator's ground truth.

Runs against ``sim.launch`` with enable_sim_control true and noise off. Each test teleports the
robot where it needs it, so their order does not matter.
"""

import glob
import math
import os
import signal
import subprocess
import time
import unittest
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import actionlib
import cv2
import mujoco
import numpy as np
import rosbag
import rosgraph
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from node_pids import node_pid
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState, LaserScan
from std_srvs.srv import Empty, Trigger
from trajectory_msgs.msg import JointTrajectoryPoint
from transforms import matrix_from

from sim_bridge.tags import tag_dictionary
from tiago_routine.adapters.ros_clients import wait_for_result
from tiago_routine.adapters.tiago_head_controller import TiagoHeadController
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.msg import (
    FollowJointTrajectoryAction,
    FollowJointTrajectoryActionGoal,
    FollowJointTrajectoryGoal,
    ModelState,
)
from tiago_routine.msg import FollowJointTrajectoryResult as Result
from tiago_routine.srv import Attach, GetModelState, SetModelState

TIMEOUT = 30.0
ARM = [f"arm_{i}_joint" for i in range(1, 8)]
HOME = [0.20, -1.34, -0.20, 1.94, -1.57, 1.37, 0.0]
UNFOLD = [0.21, -0.2, -2.2, 1.15, -1.57, 0.2, 0.0]
OPEN_FLOOR = (8.4, -1.3, 0.0)  # clear floor; the divider is 1.2 m east, the cone 1 m west


def renderer_pids(parent: int) -> list[int]:
    """The bridge's camera render processes (its spawned children; not the resource tracker)."""
    found = []
    for process in Path("/proc").glob("[0-9]*"):
        try:
            fields = (process / "stat").read_text().rsplit(")", 1)[1].split()
            cmdline = (process / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == parent and b"spawn_main" in cmdline:
            found.append(int(process.name))
    return found


def quat_yaw(yaw):
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


class SimBridgeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_bridge_client_test")
        for service in (
            "/sim/get_model_state",
            "/sim/set_model_state",
            "/link_attacher_node/attach",
            "/link_attacher_node/detach",
        ):
            rospy.wait_for_service(service, timeout=TIMEOUT)
        cls.get_state = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        cls.set_state = rospy.ServiceProxy("/sim/set_model_state", SetModelState)
        cls.attach = rospy.ServiceProxy("/link_attacher_node/attach", Attach)
        cls.detach = rospy.ServiceProxy("/link_attacher_node/detach", Attach)
        cls.cmd_vel = rospy.Publisher("/mobile_base_controller/cmd_vel", Twist, queue_size=1)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.clients = {}
        for name in ("arm", "torso", "head", "gripper"):
            client = actionlib.SimpleActionClient(
                f"/{name}_controller/follow_joint_trajectory", FollowJointTrajectoryAction
            )
            assert client.wait_for_server(rospy.Duration(TIMEOUT)), name
            cls.clients[name] = client
        cls.catalog = load_catalog()
        cls.reset = rospy.ServiceProxy("/sim/reset", Trigger)
        cls.pause = rospy.ServiceProxy("/sim/pause", Empty)
        cls.unpause = rospy.ServiceProxy("/sim/unpause", Empty)

    def setUp(self):
        """Every test starts from the scenario's start state (sim time keeps running)."""
        self.unpause()
        response = self.reset()
        self.assertTrue(response.success, response.message)
        rospy.sleep(0.2)

    # --- helpers ------------------------------------------------------------------------------
    def teleport(self, name, x, y, z=0.0, yaw=0.0, settle=True, quaternion=None):
        state = ModelState(model_name=name)
        state.pose.position.x, state.pose.position.y, state.pose.position.z = x, y, z
        w, qx, qy, qz = quaternion if quaternion is not None else quat_yaw(yaw)
        orientation = state.pose.orientation
        orientation.w, orientation.x, orientation.y, orientation.z = w, qx, qy, qz
        response = self.set_state(state)
        self.assertTrue(response.success, response.status_message)
        if settle:  # (sim time stands still while paused)
            rospy.sleep(0.1)

    def truth(self, name):
        response = self.get_state(model_name=name, relative_entity_name="world")
        self.assertTrue(response.success, response.status_message)
        p, q = response.pose.position, response.pose.orientation
        return np.array([p.x, p.y, p.z]), (q.w, q.x, q.y, q.z), response.twist

    def joints(self):
        message = rospy.wait_for_message("/joint_states", JointState, timeout=TIMEOUT)
        return dict(zip(message.name, message.position, strict=True))

    def move(self, controller, names, positions, duration=2.0, **goal_fields):
        goal = FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = names
        goal.trajectory.points = [
            JointTrajectoryPoint(positions=positions, time_from_start=rospy.Duration(duration))
        ]
        for key, value in goal_fields.items():
            setattr(goal, key, value)
        client = self.clients[controller]
        client.send_goal(goal)
        self.assertTrue(wait_for_result(client, duration + TIMEOUT), f"{controller}: no result")
        return client.get_result()

    def drive(self, linear, angular, seconds):
        rate = rospy.Rate(20)
        end = rospy.Time.now() + rospy.Duration(seconds)
        while rospy.Time.now() < end:
            self.cmd_vel.publish(
                Twist(
                    linear=type(Twist().linear)(x=linear), angular=type(Twist().angular)(z=angular)
                )
            )
            rate.sleep()

    def transform_now(self, target, source):
        """target <- source now: at the sim's present stamp, waited for in wall s (tf's own
        timeout is sim time, which at a high real-time factor runs out before a loaded
        listener has caught up; the latest transform may predate what just moved)."""
        stamp, deadline = rospy.Time.now(), time.monotonic() + TIMEOUT
        while not self.tf_buffer.can_transform(target, source, stamp):
            self.assertLess(time.monotonic(), deadline, f"no {target} -> {source} at {stamp}")
            time.sleep(0.01)
        return self.tf_buffer.lookup_transform(target, source, stamp)

    def base_in_odom(self):
        """odom -> base_footprint now."""
        transform = self.transform_now("odom", "base_footprint")
        t, r = transform.transform.translation, transform.transform.rotation
        return np.array([t.x, t.y]), 2 * math.atan2(r.z, r.w)

    # --- tests ----------------------------------------------------------------------------------
    def test_clock_advances_and_stamps_are_sim_time(self):
        first = rospy.wait_for_message("/clock", Clock, timeout=TIMEOUT).clock
        rospy.sleep(0.5)
        second = rospy.wait_for_message("/clock", Clock, timeout=TIMEOUT).clock
        self.assertGreaterEqual((second - first).to_sec(), 0.5)
        scan = rospy.wait_for_message("/scan", LaserScan, timeout=TIMEOUT)
        self.assertLess(abs((scan.header.stamp - rospy.Time.now()).to_sec()), 1.0)

    def test_cmd_vel_drives_the_base_odometry_follows_and_the_timeout_stops_it(self):
        self.teleport("tiago", *OPEN_FLOOR[:2], yaw=OPEN_FLOOR[2])
        start_truth, _, _ = self.truth("tiago")
        start_odom, _ = self.base_in_odom()
        self.drive(0.5, 0.0, 2.0)
        rospy.sleep(1.0)  # no command: 0.25 s timeout, then the ramp down to a stop
        end_truth, _, twist = self.truth("tiago")
        end_odom, _ = self.base_in_odom()
        self.assertLess(math.hypot(twist.linear.x, twist.linear.y), 0.01)
        travelled = np.linalg.norm(end_truth[:2] - start_truth[:2])
        self.assertGreater(travelled, 0.7)
        odom_travelled = np.linalg.norm(end_odom - start_odom)
        self.assertLess(abs(odom_travelled - travelled), 0.01 * travelled + 0.01)
        odom = rospy.wait_for_message("/mobile_base_controller/odom", Odometry, timeout=TIMEOUT)
        self.assertEqual(odom.child_frame_id, "base_footprint")
        position = odom.pose.pose.position
        self.assertLess(np.linalg.norm(np.array([position.x, position.y]) - end_odom), 0.01)

    def test_physics_waits_for_the_next_cmd_vel_while_the_base_drives(self):
        """~base_sync (on by default): a controller that falls silent mid-drive holds physics
        at most 0.1 s sim past its last command for ~base_sync_timeout wall (this launch: 2 s,
        so a test process starved for a second still sees the hold); then physics goes on and
        the cmd_vel timeout stops the base. Without it the sim ran on at its full rate. Sim
        time is read from the bridge's odometry stamps (the test's own clock may lag)."""
        self.teleport("tiago", *OPEN_FLOOR[:2], yaw=OPEN_FLOOR[2])
        odometry = []
        subscriber = rospy.Subscriber(
            "/mobile_base_controller/odom", Odometry, odometry.append, queue_size=100
        )
        self.cmd_vel.publish(Twist(linear=type(Twist().linear)(x=0.3)))
        deadline = time.monotonic() + TIMEOUT
        while not odometry or abs(odometry[-1].twist.twist.linear.x) < 0.01:
            self.assertLess(time.monotonic(), deadline, "the command never moved the base")
            time.sleep(0.01)
        moving = odometry[-1].header.stamp  # the command came before
        time.sleep(0.5)  # wall, well within the bridge's wait
        held = (odometry[-1].header.stamp - moving).to_sec()
        self.assertLess(held, 0.15, "physics ran on without a command")
        while (odometry[-1].header.stamp - moving).to_sec() < 1.0:
            self.assertLess(time.monotonic(), deadline, "physics stays stopped")
            time.sleep(0.05)
        subscriber.unregister()
        self.assertLess(abs(odometry[-1].twist.twist.linear.x), 0.01, "the timeout stops the base")

    def test_every_controller_reaches_its_goal(self):
        self.teleport("tiago", *OPEN_FLOOR[:2], yaw=OPEN_FLOOR[2])
        cases = [
            ("arm", ARM, UNFOLD, 0.02),
            ("torso", ["torso_lift_joint"], [0.30], 0.01),
            ("head", ["head_1_joint", "head_2_joint"], [0.5, -0.65], 0.02),
            (
                "gripper",
                ["gripper_right_finger_joint", "gripper_left_finger_joint"],
                [0.01, 0.01],
                0.002,
            ),
        ]
        for controller, names, positions, tolerance in cases:
            result = self.move(controller, names, positions)
            self.assertEqual(result.error_code, Result.SUCCESSFUL, result.error_string)
            state = self.joints()
            for name, value in zip(names, positions, strict=True):
                self.assertLess(abs(state[name] - value), tolerance, f"{controller}: {name}")
        self.move("arm", ARM, HOME)
        self.move("torso", ["torso_lift_joint"], [0.15])
        self.move(
            "gripper", ["gripper_right_finger_joint", "gripper_left_finger_joint"], [0.044, 0.044]
        )

    def test_the_head_controller_waits_or_not_and_leaves_a_head_already_there(self):
        head = TiagoHeadController(self.tf_buffer, server_timeout=TIMEOUT)
        goals = []
        watch = rospy.Subscriber(
            "/head_controller/follow_joint_trajectory/goal",
            FollowJointTrajectoryActionGoal,
            goals.append,
        )
        rospy.sleep(0.5)  # the subscription connects
        head.move(0.4, -0.5)
        state = self.joints()
        self.assertLess(abs(state["head_1_joint"] - 0.4), 0.02)
        self.assertLess(abs(state["head_2_joint"] + 0.5), 0.02)
        sent = len(goals)
        head.move(0.4, -0.5)  # already there: no goal, no wait
        rospy.sleep(0.3)
        self.assertEqual(len(goals), sent)
        began = rospy.Time.now()
        head.move(-1.2, -0.5, wait=False)  # 1.6 rad at 1 rad/s
        self.assertGreater(abs(self.joints()["head_1_joint"] + 1.2), 0.2)
        while abs(self.joints()["head_1_joint"] + 1.2) > 0.02:
            self.assertLess((rospy.Time.now() - began).to_sec(), 5.0, "the head never arrived")
        head.move(0.0, -0.65)
        watch.unregister()

    def test_bad_goals_are_refused_with_the_right_code_and_nothing_moves(self):
        before = self.joints()
        bad = [
            (["arm_1_joint", "wheel_joint", *ARM[2:]], [HOME], [1.0], Result.INVALID_JOINTS),
            (ARM[:6], [HOME[:6]], [1.0], Result.INVALID_JOINTS),
            (ARM, [[9.0, *HOME[1:]]], [1.0], Result.INVALID_GOAL),
            (ARM, [[math.nan, *HOME[1:]]], [1.0], Result.INVALID_GOAL),
            (ARM, [HOME, UNFOLD], [2.0, 1.0], Result.INVALID_GOAL),
            (ARM, [], [], Result.INVALID_GOAL),
        ]
        for names, points, times, code in bad:
            goal = FollowJointTrajectoryGoal()
            goal.trajectory.joint_names = names
            goal.trajectory.points = [
                JointTrajectoryPoint(positions=p, time_from_start=rospy.Duration(t))
                for p, t in zip(points, times, strict=True)
            ]
            client = self.clients["arm"]
            client.send_goal(goal)
            self.assertTrue(wait_for_result(client, TIMEOUT))
            result = client.get_result()
            self.assertEqual(result.error_code, code, f"{names} {points}: {result.error_string}")
            self.assertTrue(result.error_string)
        rospy.sleep(0.5)
        after = self.joints()
        for name in ARM:
            self.assertLess(abs(after[name] - before[name]), 0.01, f"{name} moved")

    def test_home_pose_puts_the_grasping_frame_where_the_facts_say(self):
        self.move("torso", ["torso_lift_joint"], [0.15])
        self.move("arm", ARM, HOME)
        rospy.sleep(0.5)
        t = self.transform_now("base_footprint", "gripper_grasping_frame").transform.translation
        self.assertLess(np.linalg.norm(np.array([t.x, t.y, t.z]) - (0.142, 0.168, 0.760)), 0.015)

    def test_attach_then_drive_carries_the_object_and_detach_releases_it(self):
        self.teleport("tiago", *OPEN_FLOOR[:2], yaw=OPEN_FLOOR[2])
        self.move("arm", ARM, UNFOLD)
        grasp = self.transform_now("base_footprint", "gripper_grasping_frame")
        g, r = grasp.transform.translation, grasp.transform.rotation
        frame = matrix_from((g.x, g.y, g.z), (r.w, r.x, r.y, r.z))
        # Between the open pads, 6 cm along the approach (the frame's x), its faces parallel to
        # the pads (the robot faces +x, so base_footprint and world axes agree): no contact.
        x, y, z = (frame @ np.array([0.06, 0.0, 0.0, 1.0]))[:3] + np.array([*OPEN_FLOOR[:2], 0.0])
        self.pause()
        self.teleport("red_cube", x, y, z, settle=False, quaternion=(r.w, r.x, r.y, r.z))
        self.assertFalse(self.attach("tiago", "gripper_link", "purple_ball", "link").ok)
        self.assertTrue(self.attach("tiago", "gripper_link", "red_cube", "red_cube").ok)
        cube_before, _, _ = self.truth("red_cube")
        robot_before, _, _ = self.truth("tiago")
        self.unpause()
        self.drive(-0.2, 0.0, 2.5)  # backwards, west: the unfolded arm reaches east
        rospy.sleep(1.0)
        self.pause()  # both poses at one sim instant, however slow the calls
        robot_after, _, _ = self.truth("tiago")
        cube_after, _, _ = self.truth("red_cube")
        self.unpause()
        moved = robot_after - robot_before
        self.assertLess(moved[0], -0.35)
        self.assertLess(
            np.linalg.norm((cube_after - cube_before) - moved),
            0.02,
            "the attached cube did not move with the robot",
        )
        self.assertTrue(self.detach("tiago", "gripper_link", "red_cube", "red_cube").ok)
        self.move("arm", ARM, HOME)  # the gripper leaves; released, the cube falls
        rospy.sleep(1.0)
        cube_dropped, _, _ = self.truth("red_cube")
        self.assertLess(cube_dropped[2], 0.1, "the detached cube did not fall to the floor")

    def test_camera_info_matches_the_image_and_a_tag_projects_where_it_is_seen(self):
        self.teleport("tiago", 7.55, -2.0, yaw=-math.pi / 2)
        self.move("head", ["head_1_joint", "head_2_joint"], [0.0, -0.65])
        rospy.sleep(1.0)
        images, infos = {}, {}
        subscribers = [
            rospy.Subscriber(
                "/xtion/rgb/image_raw", Image, lambda m: images.setdefault(m.header.stamp, m)
            ),
            rospy.Subscriber(
                "/xtion/rgb/camera_info", CameraInfo, lambda m: infos.setdefault(m.header.stamp, m)
            ),
        ]
        # wall s: subscribing is a handshake in wall time, and the bridge renders only then
        deadline = time.monotonic() + TIMEOUT
        while not (set(images) & set(infos)) and time.monotonic() < deadline:
            time.sleep(0.05)
        for subscriber in subscribers:
            subscriber.unregister()
        common = sorted(set(images) & set(infos))
        self.assertTrue(common, "no image and camera_info with the same stamp")
        image, info = images[common[-1]], infos[common[-1]]
        self.assertEqual(image.header.frame_id, "xtion_rgb_optical_frame")
        self.assertEqual((info.width, info.height), (image.width, image.height))
        self.assertAlmostEqual(info.K[0], 522.19, delta=0.05)
        depth = rospy.wait_for_message("/xtion/depth_registered/image_raw", Image, timeout=TIMEOUT)
        self.assertEqual(depth.encoding, "32FC1")
        pixels = np.frombuffer(image.data, np.uint8).reshape(image.height, image.width, 3)
        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        detector = cv2.aruco.ArucoDetector(tag_dictionary(), parameters)
        corners, ids, _ = detector.detectMarkers(cv2.cvtColor(pixels, cv2.COLOR_RGB2GRAY))
        self.assertIsNotNone(ids)
        found = dict(zip(ids.ravel().tolist(), corners, strict=True))
        self.assertIn(4, found)
        # Ground truth: the obstacle's pose, its tag's placement, the camera pose (tf + truth).
        cube_position, cube_quaternion, _ = self.truth("gold_obstacle_4")
        plate_position, _ = self.catalog.tag_pose(4)
        world_from_cube = matrix_from(cube_position, cube_quaternion)
        tag_centre = world_from_cube @ np.array([*plate_position, 1.0])
        robot_position, robot_quaternion, _ = self.truth("tiago")
        camera = self.tf_buffer.lookup_transform(
            "base_footprint", "xtion_rgb_optical_frame", image.header.stamp, rospy.Duration(5.0)
        )
        t, r = camera.transform.translation, camera.transform.rotation
        world_from_camera = matrix_from(robot_position, robot_quaternion) @ matrix_from(
            (t.x, t.y, t.z), (r.w, r.x, r.y, r.z)
        )
        point = np.linalg.inv(world_from_camera) @ tag_centre
        u, v, w = np.array(info.K).reshape(3, 3) @ point[:3]
        seen = found[4][0].mean(axis=0)
        self.assertLess(
            np.hypot(u / w - seen[0], v / w - seen[1]),
            1.0,
            f"projected ({u / w:.1f}, {v / w:.1f}) vs seen {seen}",
        )

    def test_a_camera_renderer_that_dies_is_started_again(self):
        """The render process crashed once at start in many runs (heap corruption in the GL
        stack): the bridge starts it again, at start as while running, as a respawned driver."""
        bridge = node_pid("/sim_bridge")
        self.assertIsNotNone(bridge)
        before = renderer_pids(bridge)
        self.assertEqual(len(before), 1, before)
        os.kill(before[0], signal.SIGKILL)
        killed = rospy.Time.now()
        # wall s: the new process starts in wall time (the spawn, MuJoCo, the EGL context)
        deadline = time.monotonic() + TIMEOUT
        stamps = []
        subscriber = rospy.Subscriber(
            "/xtion/depth_registered/image_raw", Image, lambda m: stamps.append(m.header.stamp)
        )
        while not any(s > killed for s in stamps) and time.monotonic() < deadline:
            time.sleep(0.05)
        subscriber.unregister()
        self.assertTrue(any(s > killed for s in stamps), "no depth frame after the crash")
        after = renderer_pids(bridge)
        self.assertEqual(len(after), 1, after)
        self.assertNotEqual(after, before)

    def test_scan_range_to_a_known_wall(self):
        self.teleport("tiago", 0.0, 0.0, yaw=0.0)
        rospy.sleep(0.3)
        scan = rospy.wait_for_message("/scan", LaserScan, timeout=TIMEOUT)
        self.assertEqual(len(scan.ranges), 666)
        self.assertEqual(scan.header.frame_id, "base_laser_link")
        left = round((math.pi / 2 - scan.angle_min) / scan.angle_increment)
        angle = scan.angle_min + left * scan.angle_increment
        # The start room's north wall: centre-line y 1.68, 0.15 thick; the laser at x 0.202.
        expected = (1.68 - 0.075) / math.sin(angle)
        self.assertLess(abs(scan.ranges[left] - expected), 0.02)

    def test_set_model_state_teleports_the_robot_and_tf_follows(self):
        self.teleport("tiago", 2.0, 0.0, yaw=0.0)
        before, _ = self.base_in_odom()
        self.teleport("tiago", 3.0, 0.1, yaw=0.0)
        rospy.sleep(0.3)
        after, _ = self.base_in_odom()
        truth, _, _ = self.truth("tiago")
        self.assertLess(abs(truth[0] - 3.0) + abs(truth[1] - 0.1), 0.01)
        self.assertLess(np.linalg.norm((after - before) - (1.0, 0.1)), 0.02)

    def test_robot_state_publisher_gives_every_link_where_mujoco_has_it(self):
        """The links' tf comes from robot_state_publisher (URDF on /robot_description, joint
        positions from /joint_states); at one paused instant it matches the MJCF's forward
        kinematics at the same joint positions, frame by frame, within 1 mm."""
        publishers = dict(rosgraph.Master(rospy.get_name()).getSystemState()[0])
        self.assertEqual(publishers.get("/tf_static"), ["/robot_state_publisher"])
        self.assertIn("/robot_state_publisher", publishers.get("/tf", []))
        urdf = ElementTree.fromstring(rospy.get_param("/robot_description"))
        links = [link.get("name") for link in urdf.findall("link")]
        model = mujoco.MjModel.from_xml_string(rospy.get_param("/robot_description_mjcf"))
        self.move("torso", ["torso_lift_joint"], [0.25])
        self.move("arm", ARM, UNFOLD)
        self.move("head", ["head_1_joint", "head_2_joint"], [0.4, -0.5])
        states = {}
        subscriber = rospy.Subscriber(
            "/joint_states", JointState, lambda s: states.setdefault(s.header.stamp, s)
        )
        rospy.sleep(0.3)
        self.pause()
        try:
            time.sleep(0.5)  # wall: the last joint state and its tf arrive
            # robot_state_publisher publishes at its publish_frequency, not every joint state:
            # compare at the last instant it published
            published = self.tf_buffer.lookup_transform(
                "base_footprint", "torso_lift_link", rospy.Time(0)
            )
            state = states[published.header.stamp]
            data = mujoco.MjData(model)
            for name, position in zip(state.name, state.position, strict=True):
                data.qpos[model.jnt_qposadr[model.joint(name).id]] = position
            mujoco.mj_kinematics(model, data)
            root = model.body("base_footprint").id
            root_rotation = data.xmat[root].reshape(3, 3)
            for link in links:
                deadline = time.monotonic() + TIMEOUT
                while not self.tf_buffer.can_transform("base_footprint", link, state.header.stamp):
                    self.assertLess(time.monotonic(), deadline, f"no tf of {link}")
                    time.sleep(0.01)
                t = self.tf_buffer.lookup_transform(
                    "base_footprint", link, state.header.stamp
                ).transform.translation
                body = model.body(link).id
                expected = root_rotation.T @ (data.xpos[body] - data.xpos[root])
                error = np.linalg.norm(np.array([t.x, t.y, t.z]) - expected)
                self.assertLess(error, 1e-3, f"{link}: {error * 1000:.2f} mm from MuJoCo's")
        finally:
            subscriber.unregister()
            self.unpause()

    def test_a_drive_recorded_by_record_launch_reads_back_from_the_bag(self):
        """record.launch (the routine's record:=true) records the stack's topics: stopped, its
        bag lists them (`rosbag info`) and holds the drive's odometry (rosbag's Python API)."""
        self.teleport("tiago", *OPEN_FLOOR[:2], yaw=OPEN_FLOOR[2])
        start, _ = self.base_in_odom()
        self.drive(0.3, 0.0, 1.5)
        end, _ = self.base_in_odom()
        self.assertGreater(end[0] - start[0], 0.2, "the base did not drive")
        rospy.sleep(0.5)  # the last odometry reaches the recorder
        subprocess.run(["rosnode", "kill", "/record"], check=True, capture_output=True)
        prefix = rospy.get_param("~bag_prefix")
        deadline = time.monotonic() + TIMEOUT
        while not (bags := glob.glob(f"{prefix}_*.bag")):
            self.assertLess(time.monotonic(), deadline, f"no closed bag {prefix}_*.bag")
            time.sleep(0.1)
        try:
            with rosbag.Bag(bags[0]) as bag:
                topics = bag.get_type_and_topic_info().topics
                for topic in ("/clock", "/tf", "/tf_static", "/scan", "/joint_states"):
                    self.assertGreater(
                        topics[topic].message_count if topic in topics else 0, 0, topic
                    )
                xs = [
                    message.pose.pose.position.x
                    for _, message, _ in bag.read_messages(["/mobile_base_controller/odom"])
                ]
        finally:
            for path in glob.glob(f"{prefix}_*"):
                os.remove(path)
        self.assertTrue(any(abs(x - start[0]) < 0.01 for x in xs), "the drive's start is missing")
        self.assertTrue(any(abs(x - end[0]) < 0.02 for x in xs), "the drive's end is missing")


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "sim_bridge_client", SimBridgeTest)
