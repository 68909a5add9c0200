"""NodeCActionServer: ``/object_manipulation`` (ObjectManipulation.action), the original's
Node C. Pick (modality true): the target among the goal's objects, with the objects and
obstacles as the planning scene; place (modality false): the held object onto the delivery
table ahead (found in the laser scan). Feedback names each step; ``is_succeeded`` is true only
on a verified pick or place; a failure aborts with the reason in the status text and the log,
and leaves nothing attached. Preemption stops the arm where it is.

A respawned Node C goes on with what the killed one held (``~held``, written on every change)
when the fingers still close on it, and releases it otherwise.

Parameters: ``~seed`` (IK's random seeds). The planning group, grasp and timing settings are
config/manipulation.yaml; the robot model is ``/robot_description_mjcf``.
"""

from __future__ import annotations

import threading
import time

import actionlib
import rospy
import yaml

from tiago_routine.adapters.action_servers import publish_status_in_wall_time
from tiago_routine.adapters.arm_controller import ArmController
from tiago_routine.errors import Preempted, TiagoRoutineError
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.msg import (
    ObjectManipulationAction,
    ObjectManipulationFeedback,
    ObjectManipulationResult,
)
from tiago_routine.operations.arm_route import Held, Motion
from tiago_routine.operations.grasps import Pose
from tiago_routine.operations.manipulation_scene import Detection
from tiago_routine.operations.manipulation_settings import ManipulationConfig
from tiago_routine.operations.objects_manipulator import ObjectsManipulator
from tiago_routine.util.names import BASE_FRAME
from tiago_routine.util.paths import config_file
from tiago_routine.util.pose_checks import pose_problem

ACTION = "/object_manipulation"
DESCRIPTION_TIMEOUT = 30.0  # wall s for /robot_description_mjcf
HELD_PARAM = "~held"  # what the gripper holds, kept across restarts (Held.as_dict)
ROUTE_PARAM = "~route"  # the motions since the arm left home, kept across restarts (Motion.as_dict)
MAX_DETECTION_M = 5.0  # a detection further from the base than this is not one Node B made


class GoalError(TiagoRoutineError):
    """A malformed goal: refused before anything moves."""


def _pose(message) -> Pose:
    p, q = message.position, message.orientation
    problem = pose_problem((p.x, p.y, p.z), (q.x, q.y, q.z, q.w), max_distance=MAX_DETECTION_M)
    if problem:
        raise GoalError(problem)
    return Pose.from_quaternion([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])


def detections_of(goal, catalog) -> list[Detection]:
    """The goal's objects and obstacles as detections; raises GoalError on bad entries."""
    found = []
    entries = [(o.object_id, o.object_position) for o in goal.objects]
    entries += [(o.obstacle_id, o.obstacle_position) for o in goal.obstacles]
    for tag_id, pose in entries:
        if tag_id not in catalog:
            raise GoalError(f"unknown id {tag_id} in the goal (known: {list(catalog.ids)})")
        try:
            found.append(Detection(int(tag_id), _pose(pose)))
        except GoalError as error:
            raise GoalError(f"id {tag_id}: {error}") from None
    ids = [d.id for d in found]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise GoalError(f"ids {duplicates} appear more than once in the goal")
    return found


class NodeCActionServer:
    def __init__(self) -> None:
        config = yaml.safe_load(config_file("manipulation.yaml").read_text())
        room = yaml.safe_load(config_file("room.yaml").read_text())
        self.catalog = load_catalog()
        description = self._description()
        group, gripper, timing = config["group"], config["gripper"], config["timing"]
        self.arm = ArmController(
            controllers=group["controllers"],
            gripper_controller=gripper["controller"],
            gripper_joints=gripper["joints"],
            attach_link=gripper["attach_link"],
            base_frame=group["base_frame"],
            goal_time_margin=float(timing["goal_time_margin"]),
            joint_tolerance=float(timing["joint_tolerance"]),
        )
        self.server = actionlib.SimpleActionServer(
            ACTION, ObjectManipulationAction, execute_cb=self.execute, auto_start=False
        )
        self.arm.set_preempt_check(self.server.is_preempt_requested)
        self.manipulator = ObjectsManipulator(
            description,
            self.catalog,
            ManipulationConfig.from_config(config, room),
            self.arm,
            feedback=self.publish_feedback,
            seed=int(rospy.get_param("~seed", 0)),
            on_held=self._record_held,
            on_route=self._record_route,
        )
        self._resume()
        self._busy = threading.Lock()
        self.server.start()
        publish_status_in_wall_time(self.server)

    @staticmethod
    def _record_held(held: Held | None) -> None:
        """What is held lives on the parameter server, where a respawned Node C finds it."""
        if held is None:
            if rospy.has_param(HELD_PARAM):
                rospy.delete_param(HELD_PARAM)
        else:
            rospy.set_param(HELD_PARAM, held.as_dict())

    @staticmethod
    def _record_route(route: list[Motion]) -> None:
        if route:
            rospy.set_param(ROUTE_PARAM, [motion.as_dict() for motion in route])
        elif rospy.has_param(ROUTE_PARAM):
            rospy.delete_param(ROUTE_PARAM)

    def _resume(self) -> None:
        """After a restart: go on holding what the previous run held, if it is still there;
        with nothing held, tuck an arm left away from home (back the way it came, recorded)."""
        recorded_route = rospy.get_param(ROUTE_PARAM, [])
        try:
            self.manipulator.route = [Motion.from_dict(motion) for motion in recorded_route]
        except (KeyError, TypeError, ValueError) as error:
            rospy.logerr("node_c: unreadable %s: %s", ROUTE_PARAM, error)
            self.manipulator.route = []
        recorded = rospy.get_param(HELD_PARAM, None)
        if recorded:
            try:
                held = Held.from_dict(recorded, self.catalog)
            except (KeyError, TypeError, ValueError) as error:
                rospy.logerr("node_c: unreadable %s %r: %s", HELD_PARAM, recorded, error)
                rospy.delete_param(HELD_PARAM)
            else:
                rospy.logwarn("node_c: restarted: %s", self.manipulator.resume(held))
        if self.manipulator.held is None:
            try:
                rospy.loginfo("node_c: %s", self.manipulator.tuck())
            except TiagoRoutineError as error:
                rospy.logwarn("node_c: could not tuck the arm: %s", error)

    @staticmethod
    def _description() -> str:
        deadline = time.monotonic() + DESCRIPTION_TIMEOUT  # wall: sim time may not run yet
        while not rospy.is_shutdown():
            description = rospy.get_param("/robot_description_mjcf", "")
            if description:
                return description
            if time.monotonic() > deadline:
                break
            time.sleep(0.5)
        raise TiagoRoutineError("no /robot_description_mjcf on the parameter server")

    def publish_feedback(self, status: str) -> None:
        feedback = ObjectManipulationFeedback()
        feedback.header.stamp = rospy.Time.now()
        feedback.status = status
        if self.server.is_active():  # not while tucking at start-up
            self.server.publish_feedback(feedback)
        rospy.loginfo("node_c: %s", status)

    def _result(self, succeeded: bool) -> ObjectManipulationResult:
        result = ObjectManipulationResult()
        result.header.stamp = rospy.Time.now()
        result.header.frame_id = BASE_FRAME
        result.is_succeeded = succeeded
        return result

    def execute(self, goal) -> None:
        with self._busy:
            try:
                self._run(goal)
            except Preempted as error:
                self.manipulator.release_held()
                rospy.logwarn("node_c: %s", error)
                self.server.set_preempted(self._result(False), str(error))
            except Exception as error:  # a bug too ends the goal with its reason
                reason = str(error)
                if rospy.is_shutdown():  # the cause, not the symptom (topics gone)
                    reason = f"Node C shut down mid-goal ({reason})"
                elif not isinstance(error, TiagoRoutineError):
                    rospy.logerr("node_c: internal error", exc_info=True)
                    reason = f"internal error: {error!r}"
                self.publish_feedback(f"failed: {reason}")
                rospy.logerr("node_c: failed: %s", reason)
                self.server.set_aborted(self._result(False), reason)
            else:
                self.server.set_succeeded(self._result(True), "done")

    def _run(self, goal) -> None:
        frame = goal.header.frame_id
        if frame not in ("", BASE_FRAME):
            raise GoalError(f"goal frame {frame!r}: poses must be in {BASE_FRAME}")
        target = goal.target_object.object_id
        if goal.modality:
            detections = detections_of(goal, self.catalog)
            if target not in [o.object_id for o in goal.objects]:
                raise GoalError(
                    f"target id {target} is not among the goal's objects "
                    f"{[o.object_id for o in goal.objects]}"
                )
            held = self.manipulator.pick(target, detections)
            rospy.loginfo(
                "node_c: picked %s (%s); planning %s s; arm %.1f s",
                held.spec.name,
                held.grasp,
                [round(t, 3) for t in self.manipulator.figures.planning_times],
                self.manipulator.figures.arm_time,
            )
        else:
            held = self.manipulator.held
            if held is not None and target not in (0, held.spec.id):
                raise GoalError(
                    f"holding {held.spec.name} (id {held.spec.id}), asked to place id {target}"
                )
            self.manipulator.place()
            rospy.loginfo(
                "node_c: placed; planning %s s; arm %.1f s",
                [round(t, 3) for t in self.manipulator.figures.planning_times],
                self.manipulator.figures.arm_time,
            )


def main() -> None:
    rospy.init_node("node_c_action_server")
    NodeCActionServer()
    rospy.loginfo("node_c: %s ready", ACTION)
    rospy.spin()


if __name__ == "__main__":
    main()
