"""One controller's FollowJointTrajectory action server and command topic on the simulation
(ros_control's joint_trajectory_controller role): control_msgs' error codes and reasons."""

from __future__ import annotations

from typing import TYPE_CHECKING

import actionlib
import rospy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from sim_bridge.ros_messages import sim_stamp
from sim_bridge.simulation import PREEMPTED, TrajectoryHandle
from sim_bridge.trajectory import TrajectoryPoint
from tiago_routine.adapters.action_servers import publish_status_in_wall_time
from tiago_routine.msg import (
    FollowJointTrajectoryAction,
    FollowJointTrajectoryFeedback,
    FollowJointTrajectoryResult,
)

if TYPE_CHECKING:
    from sim_bridge.ros_bridge import SimBridge

FEEDBACK_PERIOD_S = 0.05  # wall seconds between action feedback messages


class ControllerServer:
    """One controller's FollowJointTrajectory action server and command topic."""

    def __init__(self, bridge: SimBridge, name: str) -> None:
        self.bridge = bridge
        self.name = name
        self.server = actionlib.SimpleActionServer(
            f"/{name}/follow_joint_trajectory",
            FollowJointTrajectoryAction,
            execute_cb=self.execute,
            auto_start=False,
        )
        self.server.start()
        publish_status_in_wall_time(self.server)
        rospy.Subscriber(f"/{name}/command", JointTrajectory, self.command, queue_size=1)

    def _start(self, trajectory: JointTrajectory, goal=None) -> TrajectoryHandle | object:
        points = [
            TrajectoryPoint(tuple(p.positions), tuple(p.velocities), p.time_from_start.to_sec())
            for p in trajectory.points
        ]
        path = {t.name: t.position for t in (goal.path_tolerance if goal else []) if t.position > 0}
        final = {
            t.name: t.position for t in (goal.goal_tolerance if goal else []) if t.position > 0
        }
        goal_time = goal.goal_time_tolerance.to_sec() if goal else 0.0
        return self.bridge.sim.start_trajectory(
            self.name, list(trajectory.joint_names), points, path, final, goal_time
        )

    def command(self, trajectory: JointTrajectory) -> None:
        started = self._start(trajectory)
        if not isinstance(started, TrajectoryHandle):
            rospy.logerr("%s/command: %s", self.name, started.message)

    def execute(self, goal) -> None:
        started = self._start(goal.trajectory, goal)
        result = FollowJointTrajectoryResult()
        if not isinstance(started, TrajectoryHandle):
            result.error_code, result.error_string = started.code, started.message
            rospy.logwarn("%s: goal refused: %s", self.name, started.message)
            self.server.set_aborted(result, started.message)
            return
        handle = started
        while not handle.done.wait(FEEDBACK_PERIOD_S):
            if self.server.is_preempt_requested() or rospy.is_shutdown():
                self.bridge.sim.cancel(self.name)
                break
            self._feedback(handle)
        outcome = handle.outcome
        if outcome is PREEMPTED or outcome is None:
            result.error_string = "preempted"
            self.server.set_preempted(result, "preempted")
            return
        result.error_code, result.error_string = outcome.code, outcome.message
        if outcome.ok:
            self.server.set_succeeded(result, outcome.message)
        else:
            rospy.logwarn("%s: %s", self.name, outcome.message)
            self.server.set_aborted(result, outcome.message)

    def _feedback(self, handle: TrajectoryHandle) -> None:
        if handle.actual is None or handle.desired is None:
            return
        feedback = FollowJointTrajectoryFeedback()
        feedback.header.stamp = sim_stamp(self.bridge.sim.time)
        feedback.joint_names = list(handle.trajectory.spec.joints)
        feedback.desired = JointTrajectoryPoint(positions=handle.desired.tolist())
        feedback.actual = JointTrajectoryPoint(
            positions=handle.actual.tolist(), velocities=handle.velocity.tolist()
        )
        feedback.error = JointTrajectoryPoint(positions=(handle.desired - handle.actual).tolist())
        self.server.publish_feedback(feedback)
