"""The bridge's ROS messages built from the simulation's numbers (sim time, poses, images)."""

from __future__ import annotations

import numpy as np
import rospy
from geometry_msgs.msg import Pose, TransformStamped
from sensor_msgs.msg import CameraInfo, Image


def sim_stamp(sim_time: float) -> rospy.Time:
    return rospy.Time.from_sec(sim_time)


def pose_msg(position, quaternion) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    w, x, y, z = (float(v) for v in quaternion)
    pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = w, x, y, z
    return pose


def transform_msg(parent: str, child: str, position, quaternion, stamp) -> TransformStamped:
    message = TransformStamped()
    message.header.stamp = stamp
    message.header.frame_id = parent
    message.child_frame_id = child
    t = message.transform
    t.translation.x, t.translation.y, t.translation.z = (float(v) for v in position)
    w, x, y, z = (float(v) for v in quaternion)
    t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z = w, x, y, z
    return message


def image_msg(array: np.ndarray, encoding: str, stamp, frame_id: str) -> Image:
    image = Image()
    image.header.stamp = stamp
    image.header.frame_id = frame_id
    image.height, image.width = array.shape[:2]
    image.encoding = encoding
    image.is_bigendian = 0
    image.step = array.strides[0]
    image.data = np.ascontiguousarray(array).tobytes()
    return image


def camera_info_msg(intrinsics: np.ndarray, width: int, height: int, frame_id: str) -> CameraInfo:
    """camera_info whose K and P are exactly the rendering's (no distortion)."""
    info = CameraInfo()
    info.header.frame_id = frame_id
    info.width, info.height = width, height
    info.distortion_model = "plumb_bob"
    info.D = [0.0] * 5
    info.K = intrinsics.reshape(-1).tolist()
    info.R = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
    info.P = np.hstack([intrinsics, np.zeros((3, 1))]).reshape(-1).tolist()
    return info
