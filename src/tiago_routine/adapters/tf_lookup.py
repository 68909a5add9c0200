"""tf2 lookups that wait in wall time: with sim time running many times faster than real time
(or stopped), a sim-time timeout is either far too short or never ends."""

from __future__ import annotations

import time

import numpy as np
import rospy
import tf2_ros
from scipy.spatial.transform import Rotation

TF_ERRORS = (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException)
POLL_S = 0.005


def lookup(
    buffer: tf2_ros.Buffer, target: str, source: str, stamp: rospy.Time, wall_timeout: float
):
    """The TransformStamped target <- source at ``stamp``; raises the last tf2 error once
    ``wall_timeout`` wall seconds have passed without it."""
    deadline = time.monotonic() + wall_timeout
    while True:
        try:
            return buffer.lookup_transform(target, source, stamp)
        except TF_ERRORS:
            if time.monotonic() >= deadline or rospy.is_shutdown():
                raise
            time.sleep(POLL_S)


def transform_points3d(transform, points: np.ndarray) -> np.ndarray:
    """(N, 3) ``points`` through a geometry_msgs/Transform (source frame into target)."""
    t, q = transform.translation, transform.rotation
    return Rotation.from_quat([q.x, q.y, q.z, q.w]).apply(points) + np.array([t.x, t.y, t.z])
