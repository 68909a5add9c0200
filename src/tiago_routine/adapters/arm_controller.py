"""ArmController: the ObjectsManipulator's ArmInterface over ROS — the bridge's (or the real
robot's) FollowJointTrajectory controllers, ``/joint_states``, the link attacher, ``/scan`` and
the head (its controller) and its camera's depth frames.

Every wait is bounded: a trajectory by its duration plus a margin, the gripper by its move
time, services by a timeout; each failure raises ArmControllerError with the reason. After a
trajectory the joints are checked against its last point ("the arm got there")."""

from __future__ import annotations

import threading
import time

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Point, PointStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectoryPoint

from tiago_routine.adapters.depth_camera import DepthCamera, DepthCameraError
from tiago_routine.adapters.ros_clients import (
    SimpleActionClient,
    wait_for_action_server,
    wait_for_result,
)
from tiago_routine.adapters.scan_obstacles import ScanStream
from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup
from tiago_routine.adapters.tiago_head_controller import HeadControllerError, TiagoHeadController
from tiago_routine.errors import Preempted, TiagoRoutineError
from tiago_routine.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal
from tiago_routine.operations.head_pointing import HeadPointingError
from tiago_routine.operations.trajectory_timing import TimedTrajectory
from tiago_routine.srv import Attach, AttachRequest
from tiago_routine.util.conversions import from_transform
from tiago_routine.util.depth_image import DepthFrame
from tiago_routine.util.planar import scan_points, transform_points

ROBOT_MODEL = "tiago"  # the robot's model name for the link attacher
SERVICE_TIMEOUT = 5.0  # wall s
STATE_TIMEOUT = 2.0  # wall s for a fresh /joint_states or /scan
HEADING_TIMEOUT = 0.5  # wall s for map -> base (localization's)
# wall s a controller's result may take to arrive once the trajectory's time (sim) and the
# goal margin are over: the controller judges the goal's time itself; this wait is only for a
# result in flight (at a high real-time factor on a loaded machine the sim outruns it)
RESULT_GRACE = 2.0


class ArmControllerError(TiagoRoutineError):
    """A controller, service or topic failed or did not answer in time."""


class ArmController:
    def __init__(
        self,
        controllers: dict[str, list[str]],
        gripper_controller: str,
        gripper_joints: list[str],
        attach_link: str,
        base_frame: str = "base_footprint",
        goal_time_margin: float = 2.0,
        joint_tolerance: float = 0.03,
        server_timeout: float = 30.0,
    ) -> None:
        self.controllers = {name: tuple(joints) for name, joints in controllers.items()}
        self.gripper_controller = gripper_controller
        self.gripper_joints = tuple(gripper_joints)
        self.attach_link = attach_link
        self.base_frame = base_frame
        self.goal_time_margin = goal_time_margin
        self.joint_tolerance = joint_tolerance
        self._clients = {}
        for name in [*self.controllers, gripper_controller]:
            client = SimpleActionClient(
                f"/{name}/follow_joint_trajectory", FollowJointTrajectoryAction
            )
            if not wait_for_action_server(client, server_timeout):
                raise ArmControllerError(f"no controller at /{name}/follow_joint_trajectory")
            self._clients[name] = client
        self._attach = rospy.ServiceProxy("/link_attacher_node/attach", Attach)
        self._detach = rospy.ServiceProxy("/link_attacher_node/detach", Attach)
        self._lock = threading.Lock()
        self._state: dict[str, float] = {}
        self._state_event = threading.Event()
        self._preempt = lambda: False
        self._running = None  # (controllers, duration, joints, last point) of execute's
        self._gripper_moving = None  # the duration of a move_gripper not waited for yet
        self.tf_buffer = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        rospy.Subscriber("/joint_states", JointState, self._on_state, queue_size=1)
        self._scans = ScanStream(keep=1)
        self._camera = DepthCamera(self.tf_buffer)
        self._head: TiagoHeadController | None = None  # connected at the first look
        self._head_timeout = server_timeout

    def set_preempt_check(self, check) -> None:
        self._preempt = check

    def preempted(self) -> bool:
        return bool(self._preempt())

    # --- topics ------------------------------------------------------------------------------
    def _on_state(self, message: JointState) -> None:
        with self._lock:
            self._state.update(zip(message.name, message.position, strict=False))
        self._state_event.set()

    def joint_positions(self, names) -> np.ndarray:
        self._state_event.clear()
        if not self._state_event.wait(STATE_TIMEOUT):
            raise ArmControllerError(f"no /joint_states within {STATE_TIMEOUT} s")
        with self._lock:
            missing = [n for n in names if n not in self._state]
            if missing:
                raise ArmControllerError(f"/joint_states lacks {missing}")
            return np.array([self._state[n] for n in names])

    def scan_points(self) -> np.ndarray:
        """The next scan's points in the base frame (scan order; misses dropped)."""
        try:
            scan = self._scans.next_scans(1, rospy.Time.now(), STATE_TIMEOUT)[0]
        except RuntimeError as error:
            raise ArmControllerError(str(error)) from error
        try:
            laser = from_transform(
                lookup(self.tf_buffer, self.base_frame, scan.header.frame_id, rospy.Time(0), 1.0)
            )
        except TF_ERRORS as error:
            raise ArmControllerError(
                f"no {self.base_frame} -> {scan.header.frame_id}: {error}"
            ) from error
        points = scan_points(scan.ranges, scan.angle_min, scan.angle_increment)
        points = points[np.isfinite(points).all(axis=1)]
        return transform_points(laser, points)

    def heading_in(self, frame: str) -> float | None:
        """The base's yaw in ``frame`` (the map: localization's); None without the transform:
        at once when tf has no such frame (nothing publishes it: no localization runs), after
        HEADING_TIMEOUT when it has one that lags."""
        latest = rospy.Time(0)
        try:
            transform = self.tf_buffer.lookup_transform(frame, self.base_frame, latest)
            return from_transform(transform)[2]
        except tf2_ros.LookupException:
            return None
        except TF_ERRORS:
            pass  # the frame exists and lags: wait for it
        try:
            return from_transform(
                lookup(self.tf_buffer, frame, self.base_frame, latest, HEADING_TIMEOUT)
            )[2]
        except TF_ERRORS:
            return None

    def depth_frame(self, stride: int) -> DepthFrame:
        """A fresh depth frame in the base frame."""
        try:
            return self._camera.frame(self.base_frame, stride)
        except DepthCameraError as error:
            raise ArmControllerError(str(error)) from error

    def look_at(self, point: np.ndarray) -> None:
        """The camera at ``point`` (the base frame), waited for (its controller's client,
        bounded)."""
        target = PointStamped()
        target.header.frame_id, target.header.stamp = self.base_frame, rospy.Time(0)
        target.point = Point(*map(float, point))
        try:
            if self._head is None:
                self._head = TiagoHeadController(self.tf_buffer, server_timeout=self._head_timeout)
            self._head.look_at(target)
        except (HeadControllerError, HeadPointingError) as error:
            raise ArmControllerError(str(error)) from error

    # --- controllers -------------------------------------------------------------------------
    def _send(self, controller: str, names, times, positions, velocities) -> None:
        goal = FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = list(names)
        goal.trajectory.points = [
            JointTrajectoryPoint(
                positions=p.tolist(),
                velocities=v.tolist(),
                time_from_start=rospy.Duration.from_sec(float(t)),
            )
            for t, p, v in zip(times, positions, velocities, strict=True)
        ]
        self._clients[controller].send_goal(goal)

    def _wait(self, controllers, duration: float) -> None:
        deadline = rospy.Time.now() + rospy.Duration.from_sec(duration + self.goal_time_margin)
        overdue_since = None  # wall s when the sim deadline passed
        for name in controllers:
            client = self._clients[name]
            while not wait_for_result(client, 0.05):
                if overdue_since is None and rospy.Time.now() > deadline:
                    overdue_since = time.monotonic()
                overdue = (
                    overdue_since is not None and time.monotonic() - overdue_since > RESULT_GRACE
                )
                if self.preempted() or overdue or rospy.is_shutdown():
                    for other in controllers:
                        self._clients[other].cancel_goal()
                    if self.preempted():
                        raise Preempted("preempted: the arm stopped where it was")
                    raise ArmControllerError(
                        f"{name} did not finish within "
                        f"{duration + self.goal_time_margin:.1f} s sim "
                        f"(and {RESULT_GRACE:.0f} s wall for its result)"
                    )
            result = client.get_result()
            if result is None or result.error_code != 0:
                reason = result.error_string if result else client.get_goal_status_text()
                raise ArmControllerError(f"{name} failed: {reason}")

    def execute(self, joints, trajectory: TimedTrajectory, wait: bool = True) -> None:
        """Run ``trajectory`` on the controllers that own ``joints`` together, then (now, or
        in ``wait_execution`` without ``wait``) check that every joint is within
        ``joint_tolerance`` of the last point."""
        joints = tuple(joints)
        used = []
        for name, owned in self.controllers.items():
            index = [joints.index(j) for j in owned if j in joints]
            if not index:
                continue
            names = [joints[i] for i in index]
            # The controller starts from where the joints are: the t = 0 point is dropped.
            self._send(
                name,
                names,
                trajectory.times[1:],
                trajectory.positions[1:, index],
                trajectory.velocities[1:, index],
            )
            used.append(name)
        self._running = (used, trajectory.duration, joints, trajectory.positions[-1])
        if wait:
            self.wait_execution()

    def wait_execution(self) -> None:
        """Until the trajectory ``execute`` left running has ended (at most its duration and
        the goal time margin from now), and the arm is where it ends."""
        if self._running is None:
            return
        used, duration, joints, end = self._running
        self._running = None
        self._wait(used, duration)
        reached = self.joint_positions(joints)
        error = np.abs(reached - end)
        if np.any(error > self.joint_tolerance):
            worst = int(np.argmax(error))
            raise ArmControllerError(
                f"the arm did not get there: {joints[worst]} is {error[worst]:.3f} off"
            )

    def move_gripper(
        self, position: float, duration: float, wait: bool = True
    ) -> np.ndarray | None:
        """Both fingers to ``position`` (m each) in ``duration`` s. With ``wait``, returns
        where they stopped (a closing gripper stalls on what it holds); without,
        ``wait_gripper`` does, and the arm may move meanwhile."""
        count = len(self.gripper_joints)
        self._send(
            self.gripper_controller,
            self.gripper_joints,
            [duration],
            np.full((1, count), position),
            np.zeros((1, count)),
        )
        self._gripper_moving = duration
        return self.wait_gripper() if wait else None

    def wait_gripper(self) -> np.ndarray:
        """Until the last ``move_gripper`` has ended (at once when it was waited for);
        where the fingers stopped."""
        if self._gripper_moving is not None:
            duration, self._gripper_moving = self._gripper_moving, None
            self._wait([self.gripper_controller], duration)
            rospy.sleep(0.2)  # the fingers settle on the object
        return self.joint_positions(self.gripper_joints)

    # --- attacher ----------------------------------------------------------------------------
    def _call(self, proxy, verb: str, object_name: str) -> None:
        request = AttachRequest(ROBOT_MODEL, self.attach_link, object_name, "link")
        try:
            proxy.wait_for_service(SERVICE_TIMEOUT)
            response = proxy(request)
        except (rospy.ROSException, rospy.ServiceException) as error:
            raise ArmControllerError(f"{verb} {object_name}: {error}") from error
        if not response.ok:
            raise ArmControllerError(f"{verb} {object_name} refused")

    def attach(self, object_name: str) -> None:
        self._call(self._attach, "attach", object_name)

    def detach(self, object_name: str) -> None:
        self._call(self._detach, "detach", object_name)
