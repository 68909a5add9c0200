"""NodeCActionClient (the original's): Node A's proxy of Node C (``/object_manipulation``).

A pick's goal carries Node B's detections and, for the objects and obstacles that view missed
but an earlier one saw, their remembered poses (put in the detection's frame), so that the
arm's planning scene has everything still on the table."""

from __future__ import annotations

import rospy
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose

from tiago_routine.adapters.ros_clients import (
    SERVER_LOST,
    SimpleActionClient,
    run_goal,
    wait_for_action_server,
)
from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.msg import (
    ObjectManipulationAction,
    ObjectManipulationGoal,
    PickUpObject,
    PickUpObstacle,
)
from tiago_routine.operations.routine_services import Detections, ServerLostError, StepError
from tiago_routine.util.conversions import set_pose3d
from tiago_routine.util.names import BASE_FRAME
from tiago_routine.util.planar import inverse, transform_pose3d

MANIPULATION_ACTION = "/object_manipulation"


class NodeCActionClient:
    """``timeouts``: config/routine.yaml's (manipulation, start; s)."""

    def __init__(self, catalog: ObjectCatalog, timeouts: dict) -> None:
        self.catalog = catalog
        self.timeouts = timeouts
        self.client = SimpleActionClient(MANIPULATION_ACTION, ObjectManipulationAction)

    def serving(self, timeout: float) -> bool:
        """Whether Node C serves (a respawned one first tucks an arm it finds out)."""
        return wait_for_action_server(self.client, timeout)

    def pick(
        self,
        target: int,
        detections: Detections,
        remembered: dict[int, tuple[tuple, tuple]],
    ) -> None:
        """Pick ``target`` among ``detections``; ``remembered``: map poses (position,
        quaternion) of the tags to add to the scene. Raises StepError with Node C's reason."""
        response = detections.raw
        goal = ObjectManipulationGoal(modality=True, objects=list(response.objects))
        goal.header.frame_id = response.header.frame_id or BASE_FRAME
        goal.obstacles = list(response.obstacles)
        goal.target_object = next(o for o in response.objects if o.object_id == target)
        to_frame = inverse(detections.frame_in_map)
        for tag_id, in_map in remembered.items():
            pose = Pose()
            set_pose3d(pose, *transform_pose3d(to_frame, *in_map))
            if self.catalog[tag_id].is_pickable:
                goal.objects.append(PickUpObject(object_id=tag_id, object_position=pose))
            else:
                goal.obstacles.append(PickUpObstacle(obstacle_id=tag_id, obstacle_position=pose))
        if remembered:
            rospy.loginfo("node_a: the planning scene also has ids %s from earlier views",
                          list(remembered))  # fmt: skip
        self._manipulate(goal, "pick")

    def place(self, target: int) -> None:
        """Place the held ``target`` on the table ahead. Raises StepError with the reason."""
        goal = ObjectManipulationGoal(modality=False)
        goal.target_object.object_id = target
        self._manipulate(goal, "place")

    def _manipulate(self, goal: ObjectManipulationGoal, what: str) -> None:
        state, text = run_goal(
            self.client,
            goal,
            float(self.timeouts["manipulation"]),
            float(self.timeouts["start"]),
        )
        result = self.client.get_result()
        if SERVER_LOST in text:
            raise ServerLostError(f"{what}: {text}")
        if state != GoalStatus.SUCCEEDED or result is None or not result.is_succeeded:
            raise StepError(f"{what}: {text or GoalStatus.to_string(state)}")
