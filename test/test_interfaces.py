"""Every generated message, service and action class exists with the ported fields and types.

The expected fields are those of the original (DESIGN.md) and of the packages the stand-ins
replace (apriltag_ros, control_msgs, gazebo_msgs, gazebo_ros_link_attacher, the human node).
"""

import pytest

from tiago_routine import msg, srv

HEADER = "std_msgs/Header"
POSE = "geometry_msgs/Pose"

EXPECTED = {
    msg.PickUpObject: {"object_id": "int32", "object_position": POSE},
    msg.PickUpObstacle: {"obstacle_id": "int32", "obstacle_position": POSE},
    msg.AprilTagDetection: {
        "id": "int32[]",
        "size": "float64[]",
        "pose": "geometry_msgs/PoseWithCovarianceStamped",
    },
    msg.AprilTagDetectionArray: {
        "header": HEADER,
        "detections": "tiago_routine/AprilTagDetection[]",
    },
    msg.JointTolerance: {
        "name": "string",
        "position": "float64",
        "velocity": "float64",
        "acceleration": "float64",
    },
    msg.ModelState: {
        "model_name": "string",
        "pose": POSE,
        "twist": "geometry_msgs/Twist",
        "reference_frame": "string",
    },
    msg.ModelStates: {
        "name": "string[]",
        "pose": "geometry_msgs/Pose[]",
        "twist": "geometry_msgs/Twist[]",
    },
    srv.DetectedObjectsRequest: {"header": HEADER, "is_ready": "bool", "expected_ids": "int32[]"},
    srv.DetectedObjectsResponse: {
        "header": HEADER,
        "objects": "tiago_routine/PickUpObject[]",
        "obstacles": "tiago_routine/PickUpObstacle[]",
        "message": "string",
    },
    srv.ObjsRequest: {"ready": "bool", "all_objs": "bool"},
    srv.ObjsResponse: {"ids": "int32[]"},
    srv.AttachRequest: {
        "model_name_1": "string",
        "link_name_1": "string",
        "model_name_2": "string",
        "link_name_2": "string",
    },
    srv.AttachResponse: {"ok": "bool"},
    srv.GetModelStateRequest: {"model_name": "string", "relative_entity_name": "string"},
    srv.GetModelStateResponse: {
        "header": HEADER,
        "pose": POSE,
        "twist": "geometry_msgs/Twist",
        "success": "bool",
        "status_message": "string",
    },
    srv.SetModelStateRequest: {"model_state": "tiago_routine/ModelState"},
    srv.SetModelStateResponse: {"success": "bool", "status_message": "string"},
    msg.NavigationGoal: {"header": HEADER, "target_pose": POSE},
    msg.NavigationResult: {"header": HEADER, "obstacle_positions": "geometry_msgs/Pose[]"},
    msg.NavigationFeedback: {"header": HEADER, "status": "string"},
    msg.ObjectManipulationGoal: {
        "header": HEADER,
        "modality": "bool",
        "target_object": "tiago_routine/PickUpObject",
        "objects": "tiago_routine/PickUpObject[]",
        "obstacles": "tiago_routine/PickUpObstacle[]",
    },
    msg.ObjectManipulationResult: {"header": HEADER, "is_succeeded": "bool"},
    msg.ObjectManipulationFeedback: {"header": HEADER, "status": "string"},
    msg.FollowJointTrajectoryGoal: {
        "trajectory": "trajectory_msgs/JointTrajectory",
        "path_tolerance": "tiago_routine/JointTolerance[]",
        "goal_tolerance": "tiago_routine/JointTolerance[]",
        "goal_time_tolerance": "duration",
    },
    msg.FollowJointTrajectoryResult: {"error_code": "int32", "error_string": "string"},
    msg.FollowJointTrajectoryFeedback: {
        "header": HEADER,
        "joint_names": "string[]",
        "desired": "trajectory_msgs/JointTrajectoryPoint",
        "actual": "trajectory_msgs/JointTrajectoryPoint",
        "error": "trajectory_msgs/JointTrajectoryPoint",
    },
}


@pytest.mark.parametrize("cls", list(EXPECTED), ids=lambda c: c.__name__)
def test_fields_by_name_and_type(cls):
    assert dict(zip(cls.__slots__, cls._slot_types, strict=True)) == EXPECTED[cls]


def test_service_and_action_wrappers_exist():
    for name in ("DetectedObjects", "Objs", "Attach", "GetModelState", "SetModelState"):
        service = getattr(srv, name)
        assert service._request_class.__name__ == f"{name}Request"
        assert service._response_class.__name__ == f"{name}Response"
    for name in ("Navigation", "ObjectManipulation", "FollowJointTrajectory"):
        action = getattr(msg, f"{name}Action")
        goal, result, feedback = (
            action().action_goal,
            action().action_result,
            action().action_feedback,
        )
        assert type(goal.goal).__name__ == f"{name}Goal"
        assert type(result.result).__name__ == f"{name}Result"
        assert type(feedback.feedback).__name__ == f"{name}Feedback"


def test_follow_joint_trajectory_error_codes_match_control_msgs():
    result = msg.FollowJointTrajectoryResult
    assert (
        result.SUCCESSFUL,
        result.INVALID_GOAL,
        result.INVALID_JOINTS,
        result.OLD_HEADER_TIMESTAMP,
        result.PATH_TOLERANCE_VIOLATED,
        result.GOAL_TOLERANCE_VIOLATED,
    ) == (0, -1, -2, -3, -4, -5)


def test_messages_round_trip_through_serialization():
    from io import BytesIO

    original = msg.PickUpObject(object_id=3)
    original.object_position.position.x = 1.25
    buffer = BytesIO()
    original.serialize(buffer)
    decoded = msg.PickUpObject().deserialize(buffer.getvalue())
    assert decoded.object_id == 3
    assert decoded.object_position.position.x == 1.25
