"""TagDetectorNode: ``/tag_detections`` from the head camera, standing in for apriltag_ros.

Subscribes to the camera image only while someone listens to its outputs (so the camera is
not rendered for nothing), keeps just the latest frame (stale frames are dropped, not
queued), and publishes AprilTagDetectionArray with the image's header, poses in the image's
optical frame. ``/tag_detections_image`` (annotated) is drawn only while subscribed. Tag sizes
come from the object catalogue; ids without a size are ignored with one warning each.
With ``~use_depth`` (default true) each tag's range is corrected with the registered depth
image of the same stamp (TagDetector.refine_with_depth); an image whose depth frame does not
come is skipped (util/depth_pairing.py), and only while the depth stream is down do the PnP
ranges stand.
Parameters: ``~image_topic``, ``~camera_info_topic``, ``~depth_topic``, ``~use_depth``,
``~backend`` (apriltag3: the AprilTag 3 library, as apriltag_ros; opencv: OpenCV's ArUco),
``~upscale`` (empty: the backend's default).
"""

from __future__ import annotations

import threading

import cv2
import numpy as np
import rospy
from geometry_msgs.msg import PoseWithCovarianceStamped
from sensor_msgs.msg import CameraInfo, Image

from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.msg import AprilTagDetection, AprilTagDetectionArray
from tiago_routine.operations.tag_detection import DEFAULT_BACKEND, TagDetection, TagDetector
from tiago_routine.util.conversions import quaternion_of
from tiago_routine.util.depth_pairing import DEPTH_FRAMES_KEPT, DepthFrames, Pairing
from tiago_routine.util.names import DEPTH_TOPIC, RGB_INFO_TOPIC, RGB_TOPIC

IMAGE_BUFFER_BYTES = 2**24  # large enough that queue_size=1 really keeps only the latest
DEPTH_WAIT_S = 0.3  # wall s to wait for the depth frame of an image's stamp (a hang guard)


def detection_message(detection: TagDetection, header) -> AprilTagDetection:
    """An AprilTagDetection (apriltag_ros' fields) from a TagDetection."""
    message = AprilTagDetection(id=[detection.tag_id], size=[detection.size])
    pose = PoseWithCovarianceStamped()
    pose.header = header
    position = pose.pose.pose.position
    position.x, position.y, position.z = (float(v) for v in detection.position)
    x, y, z, w = quaternion_of(detection.rotation)
    orientation = pose.pose.pose.orientation
    orientation.x, orientation.y, orientation.z, orientation.w = x, y, z, w
    message.pose = pose
    return message


def image_to_gray(image: Image) -> tuple[np.ndarray, np.ndarray]:
    """(RGB, grey) arrays of an rgb8/bgr8/mono8 sensor_msgs/Image."""
    if image.encoding == "mono8":
        gray = np.frombuffer(image.data, np.uint8).reshape(image.height, image.width)
        return cv2.cvtColor(gray, cv2.COLOR_GRAY2RGB), gray
    if image.encoding not in ("rgb8", "bgr8"):
        raise ValueError(f"unsupported image encoding {image.encoding!r}")
    pixels = np.frombuffer(image.data, np.uint8).reshape(image.height, image.width, 3)
    rgb = pixels if image.encoding == "rgb8" else pixels[:, :, ::-1]
    return rgb, cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)


class TagDetectorNode(rospy.SubscribeListener):
    """Wires a TagDetector to the camera topics; the listener part starts and stops the
    image subscription with the outputs' subscribers."""

    def __init__(self) -> None:
        super().__init__()
        catalog = load_catalog()
        upscale = rospy.get_param("~upscale", "")
        self.detector = TagDetector(
            {s.id: s.tag_size for s in catalog.specs},
            upscale=float(upscale) if upscale != "" else None,
            backend=str(rospy.get_param("~backend", DEFAULT_BACKEND)),
        )
        self.image_topic = rospy.get_param("~image_topic", RGB_TOPIC)
        info_topic = rospy.get_param("~camera_info_topic", RGB_INFO_TOPIC)
        self.depth_topic = rospy.get_param("~depth_topic", DEPTH_TOPIC)
        self.use_depth = bool(rospy.get_param("~use_depth", True))
        self._lock = threading.Lock()
        self._image_sub = None
        self._depth_sub = None
        self._depths = DepthFrames()
        self._depth_arrived = threading.Condition()
        self._camera_matrix = None
        self._warned: set[int] = set()
        self.detections_pub = rospy.Publisher(
            "/tag_detections", AprilTagDetectionArray, queue_size=5, subscriber_listener=self
        )
        self.image_pub = rospy.Publisher(
            "/tag_detections_image", Image, queue_size=1, subscriber_listener=self
        )
        rospy.Subscriber(info_topic, CameraInfo, self.on_camera_info, queue_size=1)

    # rospy.SubscribeListener
    def peer_subscribe(self, topic_name, topic_publish, peer_publish) -> None:
        self._update_subscription()

    def peer_unsubscribe(self, topic_name, num_peers) -> None:
        self._update_subscription()

    def _update_subscription(self) -> None:
        wanted = (
            self.detections_pub.get_num_connections() + self.image_pub.get_num_connections()
        ) > 0
        with self._lock:
            if wanted and self._image_sub is None:
                self._image_sub = rospy.Subscriber(
                    self.image_topic,
                    Image,
                    self.on_image,
                    queue_size=1,
                    buff_size=IMAGE_BUFFER_BYTES,
                )
                if self.use_depth:
                    with self._depth_arrived:
                        self._depths.listen_from(rospy.Time.now().to_sec())
                    self._depth_sub = rospy.Subscriber(
                        self.depth_topic,
                        Image,
                        self.on_depth,
                        queue_size=DEPTH_FRAMES_KEPT,
                        buff_size=IMAGE_BUFFER_BYTES,
                    )
            elif not wanted and self._image_sub is not None:
                self._image_sub.unregister()
                self._image_sub = None
                if self._depth_sub is not None:
                    self._depth_sub.unregister()
                    self._depth_sub = None

    def on_camera_info(self, info: CameraInfo) -> None:
        self._camera_matrix = np.array(info.K, dtype=float).reshape(3, 3)
        self._distortion = np.array(info.D if info.D else [0.0] * 5, dtype=float)

    def on_depth(self, depth: Image) -> None:
        if depth.encoding != "32FC1":
            rospy.logwarn_throttle(
                10.0, "tag_detector: depth encoding %s, expected 32FC1", depth.encoding
            )
            return
        array = np.frombuffer(depth.data, np.float32).reshape(depth.height, depth.width)
        with self._depth_arrived:
            self._depths.add(depth.header.stamp.to_sec(), array)
            self._depth_arrived.notify_all()

    def _depth_for(self, stamp: rospy.Time) -> tuple[Pairing, np.ndarray | None]:
        """The depth frame rendered with the image of ``stamp`` (waiting a little for it while
        it may still come), or why there is none."""
        seconds = stamp.to_sec()
        with self._depth_arrived:
            self._depth_arrived.wait_for(
                lambda: self._depths.pair(seconds)[0] is not Pairing.WAIT, timeout=DEPTH_WAIT_S
            )
            return self._depths.pair(seconds)

    def on_image(self, image: Image) -> None:
        if self._camera_matrix is None:
            rospy.logwarn_throttle(5.0, "tag_detector: no camera_info yet; skipping images")
            return
        try:
            rgb, gray = image_to_gray(image)
        except ValueError as error:
            rospy.logerr_throttle(5.0, "tag_detector: %s", error)
            return
        detections, unknown = self.detector.detect(gray, self._camera_matrix, self._distortion)
        depth = None
        if self.use_depth and detections:
            pairing, depth = self._depth_for(image.header.stamp)
            if pairing in (Pairing.WAIT, Pairing.MISSED):
                rospy.logwarn_throttle(
                    5.0, "tag_detector: no depth frame of the image at %.3f; image skipped",
                    image.header.stamp.to_sec(),
                )  # fmt: skip
                return
            if pairing is Pairing.DOWN:
                rospy.logwarn_throttle(
                    10.0, "tag_detector: no depth frames on %s; tags keep their PnP ranges",
                    self.depth_topic,
                )  # fmt: skip
        if depth is not None and depth.shape == gray.shape:
            detections = [
                TagDetector.refine_with_depth(d, depth, self._camera_matrix) for d in detections
            ]
        for tag_id in set(unknown) - self._warned:
            rospy.logwarn("tag_detector: tag id %d has no configured size; ignored", tag_id)
            self._warned.add(tag_id)
        array = AprilTagDetectionArray(header=image.header)
        array.detections = [detection_message(d, image.header) for d in detections]
        self.detections_pub.publish(array)
        if self.image_pub.get_num_connections():
            drawn = TagDetector.draw(rgb, detections, self._camera_matrix)
            annotated = Image(
                header=image.header,
                height=image.height,
                width=image.width,
                encoding="rgb8",
                step=image.width * 3,
                data=drawn.tobytes(),
            )
            self.image_pub.publish(annotated)


def main() -> None:
    rospy.init_node("tag_detector")
    try:
        node = TagDetectorNode()
    except ValueError as error:  # a bad ~backend or ~upscale
        rospy.logfatal("tag_detector: %s", error)
        raise SystemExit(1) from error
    rospy.loginfo(
        "tag_detector: ready (tag36h11 with %s, sizes from config/objects.yaml)",
        node.detector.backend,
    )
    rospy.spin()
