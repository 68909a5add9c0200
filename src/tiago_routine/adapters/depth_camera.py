"""The head camera's depth frames as points in a tf frame, over ROS: Node C's planning scene
and Node A's survey of the pick-up table read it. A frame is waited for (bounded) with the
topic subscribed only for the wait: the bridge renders only what someone listens to."""

from __future__ import annotations

import time

import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo, Image

from tiago_routine.adapters.tf_lookup import TF_ERRORS, camera_steady, lookup
from tiago_routine.errors import TiagoRoutineError
from tiago_routine.util.conversions import rotation_translation
from tiago_routine.util.depth_image import DepthFrame
from tiago_routine.util.names import BASE_FRAME, DEPTH_INFO_TOPIC, DEPTH_TOPIC

DEPTH_TIMEOUT = 3.0  # wall s for a depth frame


class DepthCameraError(TiagoRoutineError):
    """No depth frame, no camera_info, or no transform at the frame's stamp."""


class DepthCamera:
    def __init__(self, tf_buffer) -> None:
        self.tf_buffer = tf_buffer
        self._info: CameraInfo | None = None
        rospy.Subscriber(DEPTH_INFO_TOPIC, CameraInfo, self._on_info, queue_size=1)

    def _on_info(self, message: CameraInfo) -> None:
        self._info = message

    def points(self, frame: str, stride: int, max_range: float) -> np.ndarray:
        """A fresh frame's points (every ``stride``-th pixel, nearer than ``max_range``) in
        ``frame``."""
        return self.frame(frame, stride).points(max_range)

    def frame(self, frame: str, stride: int) -> DepthFrame:
        """A fresh frame (every ``stride``-th pixel) placed in ``frame`` through tf at its
        stamp; frames taken while the camera moved on the robot are passed over
        (tf_lookup.camera_steady)."""
        if self._info is None:
            raise DepthCameraError(f"no {DEPTH_INFO_TOPIC}")
        deadline = time.monotonic() + DEPTH_TIMEOUT
        while True:
            left = deadline - time.monotonic()
            try:
                image = rospy.wait_for_message(DEPTH_TOPIC, Image, max(left, 0.01))
            except rospy.ROSException as error:
                raise DepthCameraError(
                    f"no {DEPTH_TOPIC} with the camera still within {DEPTH_TIMEOUT} s"
                ) from error
            stamp, source = image.header.stamp, image.header.frame_id
            if camera_steady(self.tf_buffer, BASE_FRAME, source, stamp, 1.0):
                break
        if image.encoding != "32FC1":
            raise DepthCameraError(f"{DEPTH_TOPIC} is {image.encoding}, not 32FC1")
        try:
            transform = lookup(self.tf_buffer, frame, source, stamp, 1.0).transform
        except TF_ERRORS as error:
            raise DepthCameraError(f"no {frame} -> {source}: {error}") from error
        depth = np.frombuffer(image.data, np.float32).reshape(image.height, image.width)
        rotation, origin = rotation_translation(transform)
        return DepthFrame(depth, np.reshape(self._info.K, (3, 3)), rotation, origin).strided(stride)
