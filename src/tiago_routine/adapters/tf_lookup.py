"""tf2 lookups that wait in wall time: with sim time running many times faster than real time
(or stopped), a sim-time timeout is either far too short or never ends.

``camera_steady`` guards a frame taken by a camera that moves on the robot: the head's tf comes
from robot_state_publisher, which keeps only the latest joint state, so on a loaded machine it
skips some, and tf interpolates between two far-apart ones. While the head turns that puts an
image's pose partway between them (centimetres off at a metre); a frame counts only if the
camera stood still on the robot for a moment before it."""

from __future__ import annotations

import math
import time

import rospy
import tf2_ros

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


STEADY_WINDOW = 0.1  # s (sim) before a frame's stamp the camera must have stood still ...
STEADY_ANGLE = 0.005  # rad: ... turning less than this on the robot


def camera_steady(
    buffer: tf2_ros.Buffer, base: str, camera: str, stamp: rospy.Time, wall_timeout: float
) -> bool:
    """Whether ``camera`` turned less than STEADY_ANGLE in ``base`` over the STEADY_WINDOW
    before ``stamp`` (False also when tf has no transform for either instant)."""
    try:
        before, now = (
            lookup(buffer, base, camera, at, wall_timeout).transform.rotation
            for at in (stamp - rospy.Duration(STEADY_WINDOW), stamp)
        )
    except TF_ERRORS:
        return False
    dot = abs(before.x * now.x + before.y * now.y + before.z * now.z + before.w * now.w)
    return 2.0 * math.acos(min(1.0, dot)) <= STEADY_ANGLE
