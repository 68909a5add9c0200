"""The stand-in types hash as their upstream ROS 1 originals (docs/interfaces.md).

ROS 1 matches a connection by the type's md5, so these figures are what lets Node C's arm
client talk to a real TIAGo's controllers, or Node B read a real apriltag_ros. An edit of a
stand-in's fields changes its md5 and fails here, naming the type.
"""

import pytest

import tiago_routine.msg as msg
import tiago_routine.srv as srv

# type -> (upstream original, its md5 as the released ROS 1 package defines it)
UPSTREAM_MD5 = {
    # control_msgs 1.5 (noetic)
    msg.JointTolerance: ("control_msgs/JointTolerance", "f544fe9c16cf04547e135dd6063ff5be"),
    msg.FollowJointTrajectoryAction: (
        "control_msgs/FollowJointTrajectoryAction",
        "bc4f9b743838566551c0390c65f1a248",
    ),
    msg.FollowJointTrajectoryGoal: (
        "control_msgs/FollowJointTrajectoryGoal",
        "69636787b6ecbde4d61d711979bc7ecb",
    ),
    msg.FollowJointTrajectoryActionGoal: (
        "control_msgs/FollowJointTrajectoryActionGoal",
        "cff5c1d533bf2f82dd0138d57f4304bb",
    ),
    msg.FollowJointTrajectoryResult: (
        "control_msgs/FollowJointTrajectoryResult",
        "493383b18409bfb604b4e26c676401d2",
    ),
    msg.FollowJointTrajectoryActionResult: (
        "control_msgs/FollowJointTrajectoryActionResult",
        "c4fb3b000dc9da4fd99699380efcc5d9",
    ),
    msg.FollowJointTrajectoryFeedback: (
        "control_msgs/FollowJointTrajectoryFeedback",
        "10817c60c2486ef6b33e97dcd87f4474",
    ),
    msg.FollowJointTrajectoryActionFeedback: (
        "control_msgs/FollowJointTrajectoryActionFeedback",
        "d8920dc4eae9fc107e00999cce4be641",
    ),
    # apriltag_ros as released for ROS 1 (without the corner-pixel fields of later master)
    msg.AprilTagDetection: ("apriltag_ros/AprilTagDetection", "090173a6e2b6c8fd96ce000fe9378b4e"),
    msg.AprilTagDetectionArray: (
        "apriltag_ros/AprilTagDetectionArray",
        "2b6c03434883a5c9897c13b5594dbd91",
    ),
    # gazebo_msgs (noetic)
    msg.ModelState: ("gazebo_msgs/ModelState", "9330fd35f2fcd82d457e54bd54e10593"),
    msg.ModelStates: ("gazebo_msgs/ModelStates", "48c080191eb15c41858319b4d8a609c2"),
    srv.GetModelState: ("gazebo_msgs/GetModelState", "4c515e936d3319c9610c559c60bfc3d4"),
    srv.SetModelState: ("gazebo_msgs/SetModelState", "5b3ab0281d4f5445def017e3a2e4a07b"),
    # gazebo_ros_link_attacher (pal-robotics)
    srv.Attach: ("gazebo_ros_link_attacher/Attach", "c91fb3be70ce66d19130d40294cf4bd5"),
}


@pytest.mark.parametrize("stand_in", list(UPSTREAM_MD5), ids=lambda t: t._type)
def test_each_stand_in_hashes_as_its_upstream_original(stand_in):
    original, md5 = UPSTREAM_MD5[stand_in]
    assert stand_in._md5sum == md5, f"{stand_in._type} no longer hashes as {original}"
