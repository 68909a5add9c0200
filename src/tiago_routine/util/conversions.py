"""Messages <-> numbers (the original's PointParser): geometry_msgs poses, transforms and
quaternions to planar poses and numpy arrays, and back. Duck-typed on the messages' fields,
so it imports no ROS; the nodes and adapters convert here, the operations see numbers only.
"""

from __future__ import annotations

import math

import numpy as np
from transforms3d.quaternions import mat2quat, qmult, quat2mat

# Quaternions here are ROS's (x, y, z, w); transforms3d's are (w, x, y, z). transforms3d, not
# scipy's Rotation: every node converts poses, and scipy.spatial costs each process about a
# third of a second of CPU to import (docs/decisions.md).


def rotation_matrix(quaternion_xyzw) -> np.ndarray:
    """3x3 rotation of a unit quaternion (x, y, z, w)."""
    x, y, z, w = quaternion_xyzw
    return quat2mat((w, x, y, z))


def quaternion_of(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of a 3x3 rotation."""
    w, x, y, z = mat2quat(np.asarray(rotation, float))
    return float(x), float(y), float(z), float(w)


def mean_rotation(rotations) -> np.ndarray:
    """The mean of 3x3 rotations (the chordal L2 mean, as scipy's Rotation.mean): the unit
    quaternion nearest all of theirs, the principal eigenvector of the sum of their outer
    products (so q and -q count alike)."""
    quaternions = np.array([mat2quat(np.asarray(r, float)) for r in rotations])
    _, vectors = np.linalg.eigh(quaternions.T @ quaternions)
    return quat2mat(vectors[:, -1])


def yaw_rotation(yaw: float) -> np.ndarray:
    """3x3 rotation of ``yaw`` about the vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def turned_by_yaw(yaw: float, quaternion_xyzw) -> tuple[float, float, float, float]:
    """The rotation (x, y, z, w) followed by a turn of ``yaw`` about the vertical."""
    x, y, z, w = quaternion_xyzw
    w, x, y, z = qmult((math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)), (w, x, y, z))
    return float(x), float(y), float(z), float(w)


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
    return rotation_matrix((q.x, q.y, q.z, q.w)), np.array([t.x, t.y, t.z])


def transform_points3d(transform, points: np.ndarray) -> np.ndarray:
    """(N, 3) ``points`` through a geometry_msgs/Transform (source frame into target)."""
    rotation, translation = rotation_translation(transform)
    return np.asarray(points, float) @ rotation.T + translation
