"""ObjectsDetector: the objects and obstacles on the pick-up table, found by their AprilTags
(the original's ObjectsDetector, detect_objects_on_pick_up_table).

It tilts the head to the detection pose, collects several ``/tag_detections`` frames,
transforms each tag into base_footprint with tf2 *at its image's stamp*, fuses the frames
(object_poses), and turns tags into object centres by the known shapes. When an expected id
is missing it sweeps the head's pan and looks again before giving up. Every wait is bounded
in sim time and in wall time (so a stopped clock cannot hang it).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np
import rospy
import tf2_ros

from tiago_routine.adapters.tf_lookup import TF_ERRORS, camera_steady, lookup
from tiago_routine.adapters.tiago_head_controller import TiagoHeadController
from tiago_routine.errors import SimRestartedError
from tiago_routine.models.object_catalog import ObjectCatalog
from tiago_routine.msg import AprilTagDetectionArray
from tiago_routine.operations.object_poses import ObjectPose, TagObservation, detect_objects
from tiago_routine.util.conversions import rotation_matrix, rotation_translation
from tiago_routine.util.names import BASE_FRAME

TF_TIMEOUT = 1.0  # wall s for the transform at an image's stamp
DETECTIONS_TOPIC = "/tag_detections"


@dataclass
class DetectionSettings:
    """How to look (defaults as the original: head_1 0, head_2 -0.65)."""

    pan: float = 0.0
    tilt: float = -0.65
    # Frames fused per view, and sim s after a head move before they count (each is placed by
    # tf at its image's stamp, so a head still converging costs no accuracy): 3 and 0.25 s took
    # 7.0 s a six-view sweep, 2 and 0.1 s 5.5 s with 1.83 -> 1.89 mm mean centre error (max
    # 3.18 -> 3.23; bench_node_b --seeds 3 --camera-sync: the same detections per id)
    frames: int = 2
    timeout: float = 10.0  # sim s to gather the frames of one view
    wall_timeout: float = 30.0  # wall s, in case sim time stops
    sweep_pans: tuple[float, ...] = (-0.5, 0.5)
    # A second row of views (every pan at each of these tilts) for what is still missing: at
    # -0.65 the view ends about 0.7 m ahead, short of the table's far half.
    sweep_tilts: tuple[float, ...] = (-0.4,)
    settle: float = 0.1
    expected_ids: tuple[int, ...] = ()


def detection_views(settings: DetectionSettings) -> list[tuple[float, float]]:
    """(pan, tilt) of each view, in the order they are tried."""
    pans = (settings.pan, *settings.sweep_pans)
    return [(pan, tilt) for tilt in (settings.tilt, *settings.sweep_tilts) for pan in pans]


@dataclass
class DetectionResult:
    objects: list[ObjectPose] = field(default_factory=list)
    obstacles: list[ObjectPose] = field(default_factory=list)
    stamp: rospy.Time | None = None
    message: str = ""


class ObjectsDetector:
    """Detects the tagged bodies in view, in base_footprint."""

    def __init__(
        self,
        head: TiagoHeadController,
        tf_buffer: tf2_ros.Buffer,
        catalog: ObjectCatalog,
        settings: DetectionSettings | None = None,
    ) -> None:
        self.head = head
        self.tf = tf_buffer
        self.catalog = catalog
        self.settings = settings or DetectionSettings()

    def detect(self, expected_ids: tuple[int, ...] = ()) -> DetectionResult:
        """Look, gather, sweep while an expected id (``expected_ids``, else the settings')
        is missing, fuse; never raises for 'nothing seen' (the result's message says why)."""
        settings = self.settings
        expected = set(expected_ids or settings.expected_ids or self.catalog.ids)
        frames, stamp, received = [], None, 0
        arrays: list[AprilTagDetectionArray] = []
        arrived = threading.Event()

        def on_array(array: AprilTagDetectionArray) -> None:
            arrays.append(array)
            arrived.set()

        # One subscription for the whole request: the detector and the camera stay warm while
        # the head moves between views.
        subscriber = rospy.Subscriber(
            DETECTIONS_TOPIC, AprilTagDetectionArray, on_array, queue_size=5
        )
        try:
            for pan, tilt in detection_views(settings):
                self.head.move(pan, tilt)
                view, view_stamp, count = self._gather(arrays, arrived, settings.frames)
                rospy.loginfo(
                    "node_b: view (pan %.2f, tilt %.2f): %d frames, ids %s",
                    pan, tilt, len(view), sorted({o.tag_id for frame in view for o in frame}),
                )  # fmt: skip
                frames += view
                received += count
                stamp = view_stamp or stamp
                if expected <= {o.tag_id for frame in frames for o in frame}:
                    break
        finally:
            subscriber.unregister()
        self.head.move(settings.pan, settings.tilt)
        objects, obstacles = detect_objects(frames, self.catalog)
        seen = {p.tag_id for p in objects + obstacles}
        if received == 0:
            message = (
                f"no tag detections on {DETECTIONS_TOPIC} within {settings.timeout} s "
                f"(camera or tag_detector down?)"
            )
        elif not seen:
            message = "no tags seen"
        elif expected - seen:
            message = f"not found after the head sweep: ids {sorted(expected - seen)}"
        else:
            message = ""
        return DetectionResult(objects, obstacles, stamp, message)

    def _gather(
        self, arrays: list, arrived: threading.Event, wanted: int
    ) -> tuple[list[list[TagObservation]], rospy.Time | None, int]:
        """Up to ``wanted`` frames in base_footprint, from images taken after now (the head
        has stopped) with the camera still on the robot, bounded in sim and wall time, and the
        number of fresh frames received (those skipped included)."""
        begun = rospy.Time.now()
        start = begun + rospy.Duration(self.settings.settle)
        deadline_sim = start + rospy.Duration(self.settings.timeout)
        deadline_wall = time.monotonic() + self.settings.wall_timeout
        frames, stamp, looked = [], None, 0
        fresh: list = []
        while (
            len(frames) < wanted
            and rospy.Time.now() < deadline_sim
            and time.monotonic() < deadline_wall
            and not rospy.is_shutdown()
        ):
            if rospy.Time.now() < begun:  # no frame would be fresh until sim time caught up
                raise SimRestartedError("sim time moved back: the simulator restarted")
            fresh = [a for a in list(arrays) if a.header.stamp >= start]
            for array in fresh[looked:]:
                looked += 1
                frame = self._to_base(array)
                if frame is not None:
                    frames.append(frame)
                    stamp = array.header.stamp
                if len(frames) >= wanted:
                    break
            else:
                arrived.wait(0.05)
                arrived.clear()
        return frames, stamp, len(fresh)

    def _to_base(self, array: AprilTagDetectionArray) -> list[TagObservation] | None:
        """The frame's tags in base_footprint, with tf at the image's stamp (None if tf has
        no transform for that instant, or puts the camera moving then: tf_lookup)."""
        if not camera_steady(
            self.tf, BASE_FRAME, array.header.frame_id, array.header.stamp, TF_TIMEOUT
        ):
            rospy.logwarn_throttle(
                5.0, "ObjectsDetector: the camera was moving at %.3f; frame skipped",
                array.header.stamp.to_sec(),
            )  # fmt: skip
            return None
        try:
            transform = lookup(
                self.tf, BASE_FRAME, array.header.frame_id, array.header.stamp, TF_TIMEOUT
            )
        except TF_ERRORS as error:
            rospy.logwarn_throttle(
                5.0,
                "ObjectsDetector: no transform %s -> %s at %.3f: %s",
                array.header.frame_id,
                BASE_FRAME,
                array.header.stamp.to_sec(),
                error,
            )
            return None
        rotation, translation = rotation_translation(transform.transform)
        observations = []
        for detection in array.detections:
            p = detection.pose.pose.pose.position
            o = detection.pose.pose.pose.orientation
            tag_rotation = rotation_matrix((o.x, o.y, o.z, o.w))
            observations.append(
                TagObservation(
                    int(detection.id[0]),
                    rotation @ np.array([p.x, p.y, p.z]) + translation,
                    rotation @ tag_rotation,
                )
            )
        return observations
