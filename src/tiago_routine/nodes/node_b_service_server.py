"""NodeBServiceServer: ``/detected_objects`` (DetectedObjects.srv), the original's Node B.

On ``is_ready`` it runs ObjectsDetector (sweeping while one of the request's
``expected_ids`` is missing) and answers with the objects (ids 1-3) and obstacles
(the rest) in base_footprint; ``message`` says why a list is short or empty (camera down,
nothing seen, ids not found). It never hangs: every wait inside is bounded.
Parameters: ``~head_pan``, ``~head_tilt``, ``~frames``, ``~settle``, ``~timeout``, ``~sweep_pans``,
``~sweep_tilts``, ``~expected_ids`` (the ids whose absence makes it sweep; default: every
catalogued id).
"""

from __future__ import annotations

import threading

import rospy
import tf2_ros
from geometry_msgs.msg import Pose

from tiago_routine.adapters.objects_detector import (
    BASE_FRAME,
    DetectionSettings,
    ObjectsDetector,
)
from tiago_routine.adapters.tiago_head_controller import TiagoHeadController
from tiago_routine.errors import TiagoRoutineError
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.msg import PickUpObject, PickUpObstacle
from tiago_routine.operations.object_poses import ObjectPose
from tiago_routine.srv import DetectedObjects, DetectedObjectsRequest, DetectedObjectsResponse
from tiago_routine.util.conversions import set_pose3d

SERVICE = "/detected_objects"


def pose_message(pose: ObjectPose) -> Pose:
    message = Pose()
    set_pose3d(message, pose.position, pose.quaternion_xyzw)
    return message


class NodeBServiceServer:
    """Serves detections one request at a time (the head is one resource)."""

    def __init__(self) -> None:
        self.catalog = load_catalog()
        self.settings = DetectionSettings(
            pan=float(rospy.get_param("~head_pan", 0.0)),
            tilt=float(rospy.get_param("~head_tilt", -0.65)),
            frames=int(rospy.get_param("~frames", DetectionSettings.frames)),
            settle=float(rospy.get_param("~settle", DetectionSettings.settle)),
            timeout=float(rospy.get_param("~timeout", 10.0)),
            sweep_pans=tuple(float(p) for p in rospy.get_param("~sweep_pans", [-0.5, 0.5])),
            sweep_tilts=tuple(float(t) for t in rospy.get_param("~sweep_tilts", [-0.4])),
            expected_ids=tuple(int(i) for i in rospy.get_param("~expected_ids", [])),
        )
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self._detector = None
        self._busy = threading.Lock()
        self.service = rospy.Service(SERVICE, DetectedObjects, self.handle)

    def _get_detector(self) -> ObjectsDetector:
        if self._detector is None:
            head = TiagoHeadController(self.tf_buffer, server_timeout=10.0)
            self._detector = ObjectsDetector(head, self.tf_buffer, self.catalog, self.settings)
        return self._detector

    def handle(self, request: DetectedObjectsRequest) -> DetectedObjectsResponse:
        response = DetectedObjectsResponse()
        response.header.frame_id = BASE_FRAME
        response.header.stamp = rospy.Time.now()
        if not request.is_ready:
            response.message = "not ready (is_ready: false): nothing detected"
            return response
        unknown = sorted(set(request.expected_ids) - set(self.catalog.ids))
        if unknown:
            response.message = (
                f"unknown expected ids {unknown}; known ids: {list(self.catalog.ids)}"
            )
            rospy.logerr("node_b: %s", response.message)
            return response
        with self._busy:
            try:
                result = self._get_detector().detect(tuple(request.expected_ids))
            except TiagoRoutineError as error:
                response.message = f"detection failed: {error}"
                rospy.logerr("node_b: %s", response.message)
                return response
            finally:
                if rospy.is_shutdown():  # killed mid-request: an error, not a poor answer
                    raise rospy.ServiceException("node_b shut down during the detection")
        response.header.stamp = result.stamp or response.header.stamp
        response.objects = [
            PickUpObject(object_id=p.tag_id, object_position=pose_message(p))
            for p in result.objects
        ]
        response.obstacles = [
            PickUpObstacle(obstacle_id=p.tag_id, obstacle_position=pose_message(p))
            for p in result.obstacles
        ]
        response.message = result.message
        (rospy.logwarn if result.message else rospy.loginfo)(
            "node_b: objects %s, obstacles %s%s",
            [p.tag_id for p in result.objects],
            [p.tag_id for p in result.obstacles],
            f" ({result.message})" if result.message else "",
        )
        return response


def main() -> None:
    rospy.init_node("node_b_service_server")
    NodeBServiceServer()
    rospy.loginfo("node_b: %s ready", SERVICE)
    rospy.spin()
