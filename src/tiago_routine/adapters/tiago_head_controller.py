"""TiagoHeadController: moves TIAGo's head through its trajectory controller (the original's
TiagoHeadController), with a look-at on the robot's own kinematics.

``move`` sends pan and tilt to ``/head_controller/follow_joint_trajectory`` and waits for the
result with a timeout (or not, with ``wait=False``; a head already there is not moved);
``look_at`` turns a point in any tf frame into pan and tilt with
HeadPointing. Failures raise HeadControllerError with the reason.
"""

from __future__ import annotations

import threading

import numpy as np
import rospy
import tf2_geometry_msgs  # noqa: F401 - registers PointStamped with tf2
import tf2_ros
import yaml
from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectoryPoint

from tiago_routine.adapters.ros_clients import (
    SimpleActionClient,
    wait_for_action_server,
    wait_for_result,
)
from tiago_routine.adapters.tf_lookup import TF_ERRORS
from tiago_routine.errors import TiagoRoutineError
from tiago_routine.msg import FollowJointTrajectoryAction, FollowJointTrajectoryGoal
from tiago_routine.util.names import HEAD_JOINTS, TORSO_FRAME
from tiago_routine.util.paths import config_file

PAN, TILT = HEAD_JOINTS
ACTION = "/head_controller/follow_joint_trajectory"
JOINT_STATES = "/joint_states"
# rad/s used to time a move (the joints allow 3.0). At 1.0, with the detector's 0.5 s settle,
# a six-view sweep took 10.0 s sim; at 2.0 and 0.25 s, 7.1 s with the same error (1.9 mm mean:
# bench_node_b --seeds 3 --camera-sync; each frame is placed by tf at its image's stamp)
HEAD_SPEED = 2.0
MIN_DURATION = 0.3  # s
# rad: a head this near the target is not moved (a goal costs MIN_DURATION): the head
# controller's goal tolerance, where its moves end
AT_TARGET = float(
    yaml.safe_load(config_file("controllers.yaml").read_text())["controllers"]["head_controller"][
        "goal_tolerance"
    ]
)


class HeadControllerError(TiagoRoutineError):
    """The head could not be moved: no controller, a refused goal, or a time-out."""


class TiagoHeadController:
    """Client of the head controller; times out every wait (sim time)."""

    def __init__(
        self, tf_buffer: tf2_ros.Buffer | None = None, server_timeout: float = 30.0
    ) -> None:
        self._client = SimpleActionClient(ACTION, FollowJointTrajectoryAction)
        if not wait_for_action_server(self._client, server_timeout):
            raise HeadControllerError(f"no head controller at {ACTION} after {server_timeout} s")
        self._tf = tf_buffer
        self._pointing = None
        self._latest: tuple[float, float] | None = None
        self._fresh = threading.Event()
        # One subscription for the controller's life: a wait_for_message per move paid the
        # connection each time.
        self._joints = rospy.Subscriber(JOINT_STATES, JointState, self._on_joints, queue_size=1)

    def _on_joints(self, state: JointState) -> None:
        try:
            self._latest = (
                state.position[state.name.index(PAN)],
                state.position[state.name.index(TILT)],
            )
        except ValueError:
            return
        self._fresh.set()

    def move(
        self,
        pan: float,
        tilt: float,
        timeout: float = 10.0,
        current: tuple[float, float] | None = None,
        wait: bool = True,
    ) -> None:
        """Move the head to (pan, tilt) and, with ``wait``, until the controller reports
        success. The move is timed by its distance from ``current`` (default: the next
        /joint_states); none is sent when the head is already there."""
        if current is None:  # the first state waits for the subscription to connect
            current = self.current(1.0 if self._latest is not None else timeout)
        distance = max(abs(pan - current[0]), abs(tilt - current[1])) if current else 1.0
        if distance <= AT_TARGET:
            return
        goal = FollowJointTrajectoryGoal()
        goal.trajectory.joint_names = [PAN, TILT]
        goal.trajectory.points = [
            JointTrajectoryPoint(
                positions=[pan, tilt],
                time_from_start=rospy.Duration(max(MIN_DURATION, distance / HEAD_SPEED)),
            )
        ]
        self._client.send_goal(goal)
        if not wait:
            return
        if not wait_for_result(self._client, timeout):
            self._client.cancel_goal()
            raise HeadControllerError(
                f"head did not reach pan {pan:.2f}, tilt {tilt:.2f} within {timeout} s"
            )
        result = self._client.get_result()
        if result is None or result.error_code != 0:
            reason = result.error_string if result else self._client.get_goal_status_text()
            raise HeadControllerError(
                f"head move to pan {pan:.2f}, tilt {tilt:.2f} failed: {reason}"
            )

    def current(self, timeout: float = 1.0) -> tuple[float, float] | None:
        """(pan, tilt) from the next /joint_states message, or None if none came within
        ``timeout`` wall s."""
        self._fresh.clear()
        if not self._fresh.wait(timeout):
            return None
        return self._latest

    def look_at(
        self, point: PointStamped, timeout: float = 10.0, tolerance: float | None = None
    ) -> tuple[float, float]:
        """Point the camera at ``point`` (any tf frame), aiming within ``tolerance`` (rad;
        default HeadPointing's); returns the pan and tilt used."""
        if self._tf is None:
            raise HeadControllerError("look_at needs a tf buffer")
        try:
            local = self._tf.transform(point, TORSO_FRAME, rospy.Duration(1.0))
        except TF_ERRORS as error:
            raise HeadControllerError(
                f"cannot express the target in {TORSO_FRAME}: {error}"
            ) from error
        pan, tilt = self._head_pointing().look_at(
            np.array([local.point.x, local.point.y, local.point.z]), tolerance
        )
        self.move(pan, tilt, timeout)
        return pan, tilt

    def _head_pointing(self):
        """HeadPointing on the robot's MJCF, made at the first look-at: MuJoCo and scipy's
        optimizer cost a node that never looks at a point (Node B) half a second to import."""
        if self._pointing is None:
            import mujoco

            from tiago_routine.operations.head_pointing import HeadPointing

            description = rospy.get_param("/robot_description_mjcf", None)
            if not description:
                raise HeadControllerError("no /robot_description_mjcf on the parameter server")
            self._pointing = HeadPointing(mujoco.MjModel.from_xml_string(description))
        return self._pointing
