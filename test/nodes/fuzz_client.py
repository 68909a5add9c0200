#!/usr/bin/env python3
"""rostest node: malformed requests at every server (a seeded generator), then checks that
each server answered every one in time with a reason, still serves, and that nothing moves.

Each request is broken in one way drawn at random — NaN or infinite numbers, zero quaternions,
unknown frames, names and ids, poses inside a wall or far outside the map, empty,
non-monotonic or enormous trajectories and arrays — on top of random values, so that a server
that validates only some fields is caught. Valid requests are left out on purpose: they would
make the robot move, and their behaviour has its own tests.
Private params: ``~seed`` (default 0), ``~actions`` and ``~requests`` (per server).
"""

import collections
import math
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry
from node_pids import node_pids
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectoryPoint

from tiago_routine.adapters.ros_clients import goal_done
from tiago_routine.msg import (
    FollowJointTrajectoryAction,
    FollowJointTrajectoryGoal,
    ModelState,
    NavigationAction,
    NavigationGoal,
    ObjectManipulationAction,
    ObjectManipulationGoal,
    PickUpObject,
    PickUpObstacle,
)
from tiago_routine.srv import Attach, DetectedObjects, GetModelState, SetModelState

WEIRD = (math.nan, math.inf, -math.inf, 1e308, -1e308)
ARM = [f"arm_{i}_joint" for i in range(1, 8)]
HEAD = ["head_1_joint", "head_2_joint"]
IN_A_WALL = (-0.80, 0.0)  # the start room's west wall (world.md)
ANSWER_S = {  # wall s within which each server must end a malformed goal
    "/move_base": 2.0,
    "/navigation": 4.0,
    "/object_manipulation": 4.0,
    "/arm_controller/follow_joint_trajectory": 2.0,
    "/head_controller/follow_joint_trajectory": 2.0,
}
HUGE_TRANSFER_S = 4.0  # wall s allowed beyond ANSWER_S for an enormous goal's transfer
STILL_MM = 2.0  # the base's ground-truth drift allowed over the check (mm)
STILL_JOINT_SPEED = 0.01  # rad/s
POSE_DEFECTS = ("non-finite", "zero_quaternion", "far", "wall", "half_quaternion", "tilted")
NAVIGATION_DEFECTS = (*POSE_DEFECTS, "unknown frame")
MANIPULATION_DEFECTS = ("unknown target", "nan pose", "frame", "duplicate", "place empty")
TRAJECTORY_DEFECTS = ("names", "empty", "lengths", "nan", "time", "limits", "huge")
MIN_EACH = 3  # every kind of defect is sent to each server at least this often


SERVERS = (
    ("/move_base", MoveBaseAction),
    ("/navigation", NavigationAction),
    ("/object_manipulation", ObjectManipulationAction),
)


class Breaker:
    """Random values, and one defect per request: each kind in turn, in a shuffled order each
    round (a shuffle bag), so that every kind is sent equally often."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self._bags: dict[tuple, list] = {}

    def pick(self, options):
        return options[int(self.rng.integers(len(options)))]

    def defect(self, kinds: tuple[str, ...]) -> str:
        bag = self._bags.setdefault(kinds, [])
        if not bag:
            bag.extend(self.rng.permutation(kinds).tolist())
        return bag.pop()

    def number(self, scale: float = 5.0) -> float:
        return float(self.rng.normal(0.0, scale))

    def pose(self) -> Pose:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = (self.number() for _ in range(3))
        q = self.rng.normal(size=4)
        q /= np.linalg.norm(q)
        o = pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in q)
        return pose

    def bad_pose(self) -> tuple[Pose, str]:
        """A planar pose (yaw only) broken in one way, and the way."""
        pose = self.pose()
        yaw = self.rng.uniform(-math.pi, math.pi)
        pose.orientation.x = pose.orientation.y = 0.0
        pose.orientation.z, pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        defect = self.defect(POSE_DEFECTS)
        if defect == "non-finite":  # or finite but absurd (1e308)
            field = self.pick(["x", "y", "z"])
            setattr(pose.position, field, self.pick(WEIRD))
        elif defect == "zero_quaternion":
            o = pose.orientation
            o.x = o.y = o.z = o.w = 0.0
        elif defect == "half_quaternion":
            pose.orientation.w *= 0.5
            pose.orientation.x *= 0.5
            pose.orientation.y *= 0.5
            pose.orientation.z *= 0.5
        elif defect == "tilted":  # a unit quaternion whose z axis is not vertical
            pose.orientation = self.pose().orientation
            pose.position.x, pose.position.y = self.rng.uniform(0.5, 5.0), 0.0  # the corridor
        elif defect == "far":
            pose.position.x = float(self.rng.choice([-1, 1]) * 10 ** self.rng.uniform(3, 9))
        else:
            pose.position.x, pose.position.y = IN_A_WALL
            pose.position.z = 0.0
        return pose, defect

    def navigation_goal(self, kind):
        goal = kind()
        if self.defect(("pose", "frame")) == "frame":
            frame, defect = self.pick(["nowhere", "/map/../x"]), "unknown frame"
            pose = self.pose()
        else:
            frame = self.pick(["map", ""])
            pose, defect = self.bad_pose()
        if kind is MoveBaseGoal:
            goal.target_pose.header.frame_id = frame
            goal.target_pose.pose = pose
        else:
            goal.header.frame_id = frame
            goal.target_pose = pose
        return goal, defect

    def manipulation_goal(self):
        goal = ObjectManipulationGoal(modality=bool(self.rng.integers(2)))
        goal.header.frame_id = "base_footprint"
        count = int(self.pick([0, 1, 3, 7, 2000]))
        ids = [int(i) for i in self.rng.integers(-3, 12, size=count)]
        for tag_id in ids:
            entry = PickUpObject(object_id=tag_id, object_position=self.pose())
            if tag_id >= 4 and self.rng.random() < 0.5:
                goal.obstacles.append(PickUpObstacle(tag_id, entry.object_position))
            else:
                goal.objects.append(entry)
        defect = self.defect(MANIPULATION_DEFECTS)
        if defect == "unknown target":
            goal.target_object.object_id = int(self.pick([0, -1, 11, 99, 2**31 - 1]))
            goal.modality = True
        elif defect == "nan pose":
            goal.modality = True
            pose, _ = self.bad_pose()
            pose.position.x = self.pick(WEIRD)
            goal.objects.append(
                PickUpObject(object_id=int(self.rng.integers(1, 4)), object_position=pose)
            )
            goal.target_object = goal.objects[-1]
        elif defect == "frame":
            goal.header.frame_id = self.pick(["map", "odom", "nowhere"])
        elif defect == "duplicate":
            goal.modality = True
            first = PickUpObject(object_id=2, object_position=self.pose())
            goal.objects += [first, PickUpObject(object_id=2, object_position=self.pose())]
            goal.target_object = first
        else:
            goal.modality = False  # nothing is held: place must refuse
            goal.target_object.object_id = int(self.rng.integers(0, 4))
        return goal, defect

    def trajectory_goal(self, joints):
        goal = FollowJointTrajectoryGoal()
        names = list(joints)
        defect = self.defect(TRAJECTORY_DEFECTS)
        count = int(self.rng.integers(1, 6))
        times = np.cumsum(self.rng.uniform(0.1, 1.0, size=count))
        points = [
            JointTrajectoryPoint(
                positions=[float(v) for v in self.rng.uniform(-0.1, 0.1, len(names))],
                time_from_start=rospy.Duration(float(t)),
            )
            for t in times
        ]
        if defect == "names":
            names = self.pick([[], ["nowhere_joint"], names[:1] * 2, [*names[:-1], "arm_9_joint"]])
            names = names or []
        elif defect == "empty":
            points = []
        elif defect == "lengths":
            points[-1].positions = points[-1].positions[:-1]
        elif defect == "nan":
            points[-1].positions = [self.pick(WEIRD)] * len(names)
        elif defect == "time":
            points = [*points, points[0]] if len(points) > 1 else points * 2
        elif defect == "limits":
            points[-1].positions = [1e3] * len(names)
        else:
            points = [points[0]] * 20000  # twice the controllers' bound
        goal.trajectory.joint_names = names
        goal.trajectory.points = points
        return goal, defect


class FuzzTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fuzz_client")
        cls.breaker = Breaker(int(rospy.get_param("~seed", 0)))
        cls.actions = int(rospy.get_param("~actions", 60))
        cls.requests = int(rospy.get_param("~requests", 100))
        cls.joint_speeds: dict[str, float] = {}
        cls.base: list[tuple[float, float]] = []
        for name, kind in SERVERS:  # every server up before the nodes' pids are taken
            client = actionlib.SimpleActionClient(name, kind)
            assert client.wait_for_server(rospy.Duration(120.0)), f"no {name}"
        rospy.wait_for_service("/detected_objects", timeout=120.0)
        cls.pids = node_pids()
        rospy.Subscriber("/joint_states", JointState, cls._on_joints, queue_size=5)
        rospy.Subscriber("/sim/base_pose_ground_truth", Odometry, cls._on_base, queue_size=5)

    @classmethod
    def _on_joints(cls, message: JointState) -> None:
        cls.joint_speeds = dict(zip(message.name, message.velocity, strict=False))

    @classmethod
    def _on_base(cls, message: Odometry) -> None:
        cls.base.append((message.pose.pose.position.x, message.pose.pose.position.y))

    def _client(self, name, kind):
        client = actionlib.SimpleActionClient(name, kind)
        self.assertTrue(client.wait_for_server(rospy.Duration(120.0)), f"no {name}")
        return client

    def _fuzz_action(self, name, kind, make, defects):
        client = self._client(name, kind)
        slowest = 0.0
        sent = collections.Counter()
        for index in range(self.actions):
            goal, defect = make()
            sent[defect] += 1
            began = time.monotonic()
            client.send_goal(goal)
            # goal_done, not actionlib's wait: a result that comes before send_goal has
            # returned never ends SimpleActionClient's own wait (util/ros_clients). Waited in
            # wall time: sim time runs faster here.
            while not (ended := goal_done(client)) and (
                time.monotonic() - began < ANSWER_S[name] + 2.0 + HUGE_TRANSFER_S
            ):
                time.sleep(0.005)
            took = time.monotonic() - began
            if not ended:
                client.cancel_goal()
            state, text = client.get_state(), client.get_goal_status_text()
            where = f"{name} goal {index} ({defect}): state {state}, {text!r}, {took:.2f} s"
            self.assertTrue(ended, f"no result: {where}")
            self.assertIn(state, (GoalStatus.ABORTED, GoalStatus.REJECTED), where)
            self.assertTrue(text, f"no reason: {where}")
            # A huge goal's time is rospy (de)serializing 20000 points in Python (~1 s each way
            # on an idle machine, 2.4 s once on a loaded one): only the wait above bounds it.
            if defect != "huge":
                self.assertLess(took, ANSWER_S[name], where)
                slowest = max(slowest, took)
        self.assertTrue(client.wait_for_server(rospy.Duration(5.0)), f"{name} died")
        rare = {d: sent[d] for d in defects if sent[d] < MIN_EACH}
        self.assertFalse(rare, f"{name}: defects sent fewer than {MIN_EACH} times: {rare}")
        rospy.loginfo("fuzz: %s answered %d bad goals, slowest %.2f s", name, self.actions, slowest)

    def test_1_move_base(self):
        self._fuzz_action(
            "/move_base",
            MoveBaseAction,
            lambda: self.breaker.navigation_goal(MoveBaseGoal),
            NAVIGATION_DEFECTS,
        )

    def test_2_navigation(self):
        self._fuzz_action(
            "/navigation",
            NavigationAction,
            lambda: self.breaker.navigation_goal(NavigationGoal),
            NAVIGATION_DEFECTS,
        )

    def test_3_manipulation(self):
        self._fuzz_action(
            "/object_manipulation",
            ObjectManipulationAction,
            self.breaker.manipulation_goal,
            MANIPULATION_DEFECTS,
        )

    def test_4_controllers(self):
        for name, joints in (("arm", ARM), ("head", HEAD)):
            self._fuzz_action(
                f"/{name}_controller/follow_joint_trajectory",
                FollowJointTrajectoryAction,
                lambda joints=joints: self.breaker.trajectory_goal(joints),
                TRAJECTORY_DEFECTS,
            )

    def test_5_services(self):
        b = self.breaker
        for service in ("/detected_objects", "/sim/set_model_state", "/sim/get_model_state"):
            rospy.wait_for_service(service, timeout=60.0)
        detect = rospy.ServiceProxy("/detected_objects", DetectedObjects)
        set_state = rospy.ServiceProxy("/sim/set_model_state", SetModelState)
        get_state = rospy.ServiceProxy("/sim/get_model_state", GetModelState)
        attach = rospy.ServiceProxy("/link_attacher_node/attach", Attach)
        names = ["", "nowhere", "tiago/../x", "x" * 10000, "red_cube\x00", "gold_obstacle_99"]
        for index in range(self.requests):
            unknown = [int(v) for v in b.rng.integers(8, 2**31 - 1, size=int(b.rng.integers(1, 5)))]
            response = detect(is_ready=True, expected_ids=[*unknown, 1])
            self.assertIn("unknown expected ids", response.message, index)
            self.assertFalse(detect(is_ready=False).objects)
            state = ModelState(model_name=b.pick(["tiago", "red_cube", *names]))
            state.pose, defect = b.bad_pose()
            if defect not in ("non-finite", "zero_quaternion", "far"):  # usable: a bad name
                state.model_name = b.pick(names)
            answer = set_state(state)
            self.assertFalse(answer.success, f"{state.model_name!r} {defect}")
            self.assertTrue(answer.status_message)
            truth = get_state(
                model_name=b.pick(names), relative_entity_name=b.pick(["", "nowhere"])
            )
            self.assertFalse(truth.success)
            self.assertFalse(attach(b.pick(names), "link", b.pick(names), "link").ok)
        rospy.loginfo("fuzz: services answered %d rounds of bad requests", self.requests)

    def test_6_nothing_moves_and_everyone_still_serves(self):
        for name, kind in SERVERS:
            self.assertTrue(
                actionlib.SimpleActionClient(name, kind).wait_for_server(rospy.Duration(10.0)),
                f"{name} no longer serves",
            )
        rospy.wait_for_service("/detected_objects", timeout=10.0)
        self.assertEqual(node_pids(), self.pids, "a node died (and was respawned) or left")
        start = len(self.base)
        rospy.sleep(1.0)
        self.assertGreater(len(self.base), start + 2, "no ground truth: the bridge is stuck")
        (x0, y0), (x1, y1) = self.base[start], self.base[-1]
        drift = math.hypot(x1 - x0, y1 - y0) * 1000
        self.assertLess(drift, STILL_MM, f"the base moved {drift:.1f} mm")
        moving = {n: v for n, v in self.joint_speeds.items() if abs(v) > STILL_JOINT_SPEED}
        moving = {n: v for n, v in moving.items() if "wheel" not in n}
        self.assertEqual(moving, {}, "joints still moving after the fuzz")


if __name__ == "__main__":
    rostest.rosrun("tiago_routine", "fuzz_client", FuzzTest)
