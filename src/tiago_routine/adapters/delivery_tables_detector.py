"""DeliveryTablesDetector (the original's extra part): where the delivery tables stand, from
the laser, and which colour each has, from the camera.

Positions: ObstaclesDetector's circles (map frame) whose radius is a delivery table's.
Colours: each table's axis is projected into the camera image (camera_info + tf) with the head
pointed at it, and the patch around it is classified in HSV; the three colours are then assigned
one-to-one (Hungarian method on the colour fractions), which also drops an extra circle (a cone
of about the same radius is not coloured). The original instead sorted the tables by x and the
colour blobs by image column, which needs all three in one view and in a row.
The pure functions (operations.computer_vision_utils) take numbers; DeliveryTablesDetector
wires them to the head and camera.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

import numpy as np
import rospy
from geometry_msgs.msg import PointStamped
from sensor_msgs.msg import CameraInfo, Image

from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup
from tiago_routine.operations.computer_vision_utils import (
    DeliveryTablesError,
    TableLooks,
    TablesSettings,
    colour_fractions,
    project,
    table_candidates,
    tell_colours,
)
from tiago_routine.util.circle import Circle
from tiago_routine.util.conversions import from_transform, transform_points3d
from tiago_routine.util.names import BASE_FRAME, MAP_FRAME, RGB_INFO_TOPIC, RGB_TOPIC


class DeliveryTablesDetector:
    """Colours of laser-found tables: points the head at each and classifies what it sees.
    A table behind the robot (beyond the head's pan) is faced first with ``turn_to(yaw)``
    (the base turning on the spot); ``robot_pose()`` is the robot's map pose (by default from
    tf), ``looks`` what every look saw (a table told, or not told from a spot, is not looked
    at again)."""

    def __init__(
        self,
        head,
        tf_buffer,
        settings: TablesSettings,
        colours: list[str],
        turn_to: Callable[[float], None],
        robot_pose: Callable[[], tuple[float, float, float]] | None = None,
    ) -> None:
        self.head = head
        self.tf = tf_buffer
        self.settings = settings
        self.colours = colours
        self.turn_to = turn_to
        self.robot_pose = robot_pose or self._robot_from_tf
        self.looks = TableLooks(settings.merge_distance, settings.min_fraction)

    def detect(self, circles: list[Circle]) -> dict[str, Circle]:
        """The table of each colour; raises DeliveryTablesError with the reason."""
        candidates = table_candidates(circles, self.settings, len(self.colours))
        if len(candidates) < len(self.colours):
            raise DeliveryTablesError(
                f"{len(candidates)} circle(s) of radius {self.settings.radius} m "
                f"(± {self.settings.loose_tolerance}) among "
                f"{[(round(c.x, 2), round(c.y, 2), round(c.radius, 3)) for c in circles]}; "
                f"{len(self.colours)} delivery tables needed"
            )
        x, y, yaw = self.robot_pose()
        offsets = [math.remainder(math.atan2(c.y - y, c.x - x) - yaw, math.tau) for c in candidates]
        assignment = tell_colours(
            candidates, offsets, self._look, self.colours, self.settings.min_fraction,
            self.settings.max_bearing,
        )  # fmt: skip
        return {colour: candidates[index] for colour, index in assignment.items()}

    def _robot_from_tf(self) -> tuple[float, float, float]:
        try:
            return from_transform(lookup(self.tf, MAP_FRAME, BASE_FRAME, rospy.Time(0), 2.0))
        except TF_ERRORS as error:
            raise DeliveryTablesError(
                f"no transform {MAP_FRAME} -> {BASE_FRAME}: {error}"
            ) from error

    def _look(self, table: Circle) -> dict[str, float]:
        """The colour fractions at the table's axis, best of ``looks`` images (the base
        turned to face it first when it is beyond the head's reach); an earlier look's that
        stands for it (TableLooks.recall) instead."""
        x, y, yaw = self.robot_pose()
        recalled = self.looks.recall(table, (x, y))
        if recalled is not None:
            return recalled
        best = dict.fromkeys(self.colours, 0.0)
        middle = float(np.mean(self.settings.sample_heights))
        bearing = math.atan2(table.y - y, table.x - x)
        if abs(math.remainder(bearing - yaw, math.tau)) > self.settings.max_bearing:
            self.turn_to(bearing)
        for _ in range(self.settings.looks):
            target = PointStamped()
            target.header.frame_id = MAP_FRAME
            target.point.x, target.point.y, target.point.z = table.x, table.y, middle
            self.head.look_at(target, tolerance=self.settings.aim_tolerance)
            image, info = self._fresh_image()
            rgb = np.frombuffer(image.data, np.uint8).reshape(image.height, image.width, 3)
            if image.encoding == "bgr8":
                rgb = rgb[:, :, ::-1]
            try:
                transform = lookup(
                    self.tf, image.header.frame_id, MAP_FRAME, image.header.stamp, 2.0
                )
            except TF_ERRORS as error:
                raise DeliveryTablesError(
                    f"no transform {MAP_FRAME} -> {image.header.frame_id}: {error}"
                ) from error
            points = np.array([[table.x, table.y, z] for z in self.settings.sample_heights])
            camera = transform_points3d(transform.transform, points)
            fractions = colour_fractions(
                rgb, project(camera, np.reshape(info.K, (3, 3))), self.settings
            )
            if max(fractions.values()) > max(best.values()):
                best = fractions
            if max(best.values()) >= self.settings.min_fraction:
                break
        rospy.loginfo(
            "delivery tables: (%.2f, %.2f) r %.3f: %s", table.x, table.y, table.radius,
            {c: round(f, 2) for c, f in best.items()},
        )  # fmt: skip
        self.looks.record(table, (x, y), best)
        return best

    def _fresh_image(self) -> tuple[Image, CameraInfo]:
        """The first image stamped after now (the head has stopped), with its camera_info."""
        since = rospy.Time.now()
        got: list[Image] = []
        ready = threading.Event()

        def on_image(message: Image) -> None:
            if message.header.stamp >= since and not got:
                got.append(message)
                ready.set()

        subscriber = rospy.Subscriber(RGB_TOPIC, Image, on_image, queue_size=1, buff_size=2**24)
        try:
            deadline = time.monotonic() + self.settings.timeout
            while not ready.wait(0.05):
                if time.monotonic() > deadline or rospy.is_shutdown():
                    raise DeliveryTablesError(
                        f"no image on {RGB_TOPIC} within {self.settings.timeout} s"
                    )
        finally:
            subscriber.unregister()
        try:
            info = rospy.wait_for_message(RGB_INFO_TOPIC, CameraInfo, timeout=self.settings.timeout)
        except rospy.ROSException as error:
            raise DeliveryTablesError(f"no {RGB_INFO_TOPIC}: {error}") from error
        image = got[0]
        if image.encoding not in ("rgb8", "bgr8"):
            raise DeliveryTablesError(f"unsupported image encoding {image.encoding!r}")
        return image, info
