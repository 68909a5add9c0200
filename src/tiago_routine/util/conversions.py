"""Messages <-> numbers (the original's PointParser): geometry_msgs poses, transforms and
quaternions to planar poses and numpy arrays, and back. Duck-typed on the messages' fields,
so it imports no ROS; the nodes and adapters convert here, the operations see numbers only.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation


def yaw_of(q) -> float:
    """Yaw of a geometry_msgs Quaternion (x, y, z, w attributes)."""
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def from_transform(transform) -> tuple[float, float, float]:
    """(x, y, yaw) of a geometry_msgs TransformStamped."""
    t = transform.transform.translation
    return (t.x, t.y, yaw_of(transform.transform.rotation))


def set_pose(pose_message, xy_yaw: tuple) -> None:
    """Fill a geometry_msgs Pose (position and a yaw-only orientation)."""
    pose_message.position.x, pose_message.position.y = float(xy_yaw[0]), float(xy_yaw[1])
    pose_message.position.z = 0.0
    pose_message.orientation.x = pose_message.orientation.y = 0.0
    pose_message.orientation.z = math.sin(xy_yaw[2] / 2)
    pose_message.orientation.w = math.cos(xy_yaw[2] / 2)


def pose_of(pose_message) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """(position, quaternion x y z w) of a geometry_msgs Pose."""
    p, q = pose_message.position, pose_message.orientation
    return (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)


def set_pose3d(pose_message, position, quaternion_xyzw) -> None:
    """Fill a geometry_msgs Pose from a position and a quaternion (x, y, z, w)."""
    p, q = pose_message.position, pose_message.orientation
    p.x, p.y, p.z = (float(v) for v in position)
    q.x, q.y, q.z, q.w = (float(v) for v in quaternion_xyzw)


def rotation_translation(transform) -> tuple[np.ndarray, np.ndarray]:
    """(3x3 rotation, translation) of a geometry_msgs Transform."""
    t, q = transform.translation, transform.rotation
    return Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix(), np.array([t.x, t.y, t.z])


def transform_points3d(transform, points: np.ndarray) -> np.ndarray:
    """(N, 3) ``points`` through a geometry_msgs/Transform (source frame into target)."""
    rotation, translation = rotation_translation(transform)
    return np.asarray(points, float) @ rotation.T + translation
