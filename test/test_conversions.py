"""Messages <-> numbers (util.conversions), on real geometry_msgs types (no master)."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import Pose, Transform, TransformStamped
from scipy.spatial.transform import Rotation

from tiago_routine.util.conversions import (
    from_transform,
    mean_rotation,
    pose_of,
    quaternion_of,
    rotation_matrix,
    rotation_translation,
    set_pose,
    set_pose3d,
    transform_points3d,
    turned_by_yaw,
    yaw_of,
    yaw_rotation,
)


def test_a_planar_pose_goes_into_a_message_and_back():
    message = Pose()
    set_pose(message, (1.5, -2.0, 3.0))
    assert message.position.z == 0.0 and message.orientation.x == message.orientation.y == 0.0
    assert yaw_of(message.orientation) == pytest.approx(math.remainder(3.0, math.tau))
    stamped = TransformStamped()
    stamped.transform.translation.x, stamped.transform.translation.y = 1.5, -2.0
    stamped.transform.rotation = message.orientation
    assert from_transform(stamped) == pytest.approx((1.5, -2.0, 3.0))


def test_a_3d_pose_goes_into_a_message_and_back():
    message = Pose()
    quaternion = (0.0, math.sin(0.25), 0.0, math.cos(0.25))
    set_pose3d(message, np.array([0.1, 0.2, 0.3]), quaternion)
    assert pose_of(message) == ((0.1, 0.2, 0.3), pytest.approx(quaternion))


def test_points_go_through_a_transform_rotation_first():
    transform = Transform()
    transform.translation.x = 1.0
    transform.rotation.z, transform.rotation.w = math.sin(math.pi / 4), math.cos(math.pi / 4)
    rotation, translation = rotation_translation(transform)
    assert rotation @ [1.0, 0.0, 0.0] == pytest.approx([0.0, 1.0, 0.0])
    assert translation == pytest.approx([1.0, 0.0, 0.0])
    points = transform_points3d(transform, np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 2.0]]))
    assert points == pytest.approx(np.array([[1.0, 1.0, 0.0], [1.0, 0.0, 2.0]]))


def test_quaternions_and_matrices_agree_with_scipy():
    """The nodes' own conversions (transforms3d, ROS's x y z w order) against scipy's
    Rotation on random rotations, the quaternion's sign aside."""
    rotations = Rotation.random(20, random_state=7)
    for rotation, quaternion in zip(rotations, rotations.as_quat(), strict=True):
        assert rotation_matrix(quaternion) == pytest.approx(rotation.as_matrix(), abs=1e-12)
        back = np.array(quaternion_of(rotation.as_matrix()))
        assert abs(back @ quaternion) == pytest.approx(1.0, abs=1e-12)
        turned = Rotation.from_euler("z", 0.7) * rotation
        assert rotation_matrix(turned_by_yaw(0.7, quaternion)) == pytest.approx(
            turned.as_matrix(), abs=1e-12
        )
    assert yaw_rotation(0.7) == pytest.approx(Rotation.from_euler("z", 0.7).as_matrix())


def test_the_mean_rotation_is_scipys_whatever_the_quaternions_signs():
    noise = Rotation.from_rotvec(np.random.default_rng(3).normal(0.0, 0.05, (9, 3)))
    rotations = noise * Rotation.from_euler("xyz", [0.3, -0.2, 2.5])
    matrices = rotations.as_matrix()
    assert mean_rotation(matrices) == pytest.approx(rotations.mean().as_matrix(), abs=1e-9)
