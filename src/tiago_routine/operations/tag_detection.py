"""TagDetector: AprilTag 36h11 detection and pose on camera pixels (apriltag_ros' role), no ROS.

The tags are decoded by the AprilTag 3 library that apriltag_ros wraps, through its own Python
bindings (``apriltag-python``; full resolution, edge refinement on). Each tag's pose comes from a
square-marker PnP (``SOLVEPNP_IPPE_SQUARE``, the better of its two solutions) with the tag's
size from the object catalogue, and its range is corrected with the depth image
(``refine_with_depth``). Poses are those of apriltag_ros: in the camera's optical frame, the
tag frame with x to the tag's right, y up as printed and z out of its face.

``backend="opencv"`` decodes with OpenCV's ArUco module instead (``DICT_APRILTAG_36h11``,
``CORNER_REFINE_APRILTAG`` on a 2x upscale of the image): it decodes the tags of this camera at
about 5x the cost, and fewer of the small ones (docs/perception.md); it is kept to
measure the two side by side.
"""

from __future__ import annotations

from dataclasses import dataclass

import apriltag
import cv2
import numpy as np

BACKENDS = ("apriltag3", "opencv")
DEFAULT_BACKEND = "apriltag3"
# Upscaling before decoding: small tags (2.6 cm at 0.8 m, ~18 px) decode far more reliably so
# with OpenCV's decoder; AprilTag 3 decodes them as well without it.
DEFAULT_UPSCALE = {"apriltag3": 1.0, "opencv": 2.0}
# AprilTag 3 puts (0, 0) at the top-left corner of the first pixel; OpenCV and camera_info's K
# at that pixel's centre.
APRILTAG_PIXEL_OFFSET = 0.5
# AprilTag's corners (labelled "lb-rb-rt-lt") run counter-clockwise in the image from the
# printed top-right one; this orders them TL, TR, BR, BL as printed, as OpenCV's (checked on
# both libraries' detections of the same tags, and by the poses' ground-truth tests).
PRINTED_ORDER = [1, 0, 3, 2]
# Tags with a corner this close to the image's edge are dropped: cut by the border, their
# corners (and so their poses) are unreliable.
BORDER_MARGIN_PX = 4.0
# Depth pixels over a tag's inner half needed to fit the plane that picks its PnP pose
MIN_PLANE_POINTS = 12


@dataclass(frozen=True)
class TagDetection:
    """One decoded tag: its id and size, its corners (TL, TR, BR, BL as printed, pixels) and
    its pose in the optical frame (rotation matrix columns = the tag frame's axes)."""

    tag_id: int
    size: float
    corners: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    reprojection_error: float  # pixels, RMS over the four corners
    # The square's other PnP pose (position, rotation): a small tag seen at a slant has two
    # whose reprojection errors can differ by a few per cent, the wrong one tilted tens of
    # degrees; the depth image tells them apart (``refine_with_depth``).
    alternative: tuple[np.ndarray, np.ndarray] | None = None


def _plane_normal(
    camera_matrix: np.ndarray, u: np.ndarray, v: np.ndarray, z: np.ndarray
) -> np.ndarray:
    """Unit normal (optical frame) of the plane through the depth pixels (u, v, z)."""
    (fx, _, cx), (_, fy, cy) = camera_matrix[0], camera_matrix[1]
    points = np.column_stack([(u - cx) * z / fx, (v - cy) * z / fy, z])
    return np.linalg.svd(points - points.mean(axis=0), full_matrices=False)[2][-1]


def square_object_points(size: float) -> np.ndarray:
    """The corners TL, TR, BR, BL of a tag of edge ``size`` in its own frame (y up)."""
    half = size / 2.0
    return np.array(
        [[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]], dtype=np.float64
    )


class TagDetector:
    """Finds tag36h11 tags of known sizes in grey images.

    Args:
        sizes: tag id -> edge of the black square (m); other ids are reported as unknown.
        upscale: detection runs on the image scaled by this factor (1 = as is; None: the
            backend's default).
        backend: "apriltag3" (the AprilTag 3 library) or "opencv" (OpenCV's ArUco module).
    """

    def __init__(
        self,
        sizes: dict[int, float],
        upscale: float | None = None,
        backend: str = DEFAULT_BACKEND,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"unknown tag detector backend {backend!r}; known: {BACKENDS}")
        upscale = DEFAULT_UPSCALE[backend] if upscale is None else upscale
        if upscale < 1.0:
            raise ValueError(f"upscale must be >= 1, got {upscale}")
        self.sizes = dict(sizes)
        self.upscale = upscale
        self.backend = backend
        if backend == "apriltag3":
            self._decode = self._apriltag3(apriltag.apriltag("tag36h11", threads=1, decimate=1.0))
        else:
            parameters = cv2.aruco.DetectorParameters()
            parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
            dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
            self._decode = self._opencv(cv2.aruco.ArucoDetector(dictionary, parameters))

    @staticmethod
    def _apriltag3(detector: apriltag.apriltag):
        def decode(image: np.ndarray) -> list[tuple[int, np.ndarray]]:
            tags = detector.detect(np.ascontiguousarray(image))
            return [
                (
                    int(t["id"]),
                    np.asarray(t["lb-rb-rt-lt"], float)[PRINTED_ORDER] - APRILTAG_PIXEL_OFFSET,
                )
                for t in tags
            ]

        return decode

    @staticmethod
    def _opencv(detector: cv2.aruco.ArucoDetector):
        def decode(image: np.ndarray) -> list[tuple[int, np.ndarray]]:
            corners, ids, _ = detector.detectMarkers(image)
            if ids is None:
                return []
            return [(int(i), c.reshape(4, 2)) for i, c in zip(ids.ravel(), corners, strict=True)]

        return decode

    def find_corners(self, gray: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """(id, 4x2 corners in the original image's pixels) of every decoded tag."""
        if gray.ndim != 2:
            raise ValueError(f"expected a grey image, got shape {gray.shape}")
        image = gray
        if self.upscale > 1.0:
            image = cv2.resize(
                gray, None, fx=self.upscale, fy=self.upscale, interpolation=cv2.INTER_LINEAR
            )
        # Pixel centres: x_original = (x_scaled + 0.5) / scale - 0.5.
        scale = self.upscale
        return [(i, (c + 0.5) / scale - 0.5) for i, c in self._decode(image)]

    def detect(
        self, gray: np.ndarray, camera_matrix: np.ndarray, distortion: np.ndarray | None = None
    ) -> tuple[list[TagDetection], list[int]]:
        """Decoded tags of known size with their poses, and the ids of unknown size seen."""
        detections, unknown = [], []
        distortion = np.zeros(5) if distortion is None else np.asarray(distortion, float)
        height, width = gray.shape[:2]
        low, high = BORDER_MARGIN_PX, np.array([width, height]) - 1 - BORDER_MARGIN_PX
        for tag_id, corners in self.find_corners(gray):
            if tag_id not in self.sizes:
                unknown.append(tag_id)
                continue
            if (corners < low).any() or (corners > high).any():
                continue
            detection = self._pose(tag_id, corners, camera_matrix, distortion)
            if detection is not None:
                detections.append(detection)
        return detections, unknown

    def _pose(
        self, tag_id: int, corners: np.ndarray, camera_matrix: np.ndarray, distortion: np.ndarray
    ) -> TagDetection | None:
        size = self.sizes[tag_id]
        objects = square_object_points(size)
        count, rvecs, tvecs, errors = cv2.solvePnPGeneric(
            objects,
            corners.astype(np.float64),
            camera_matrix,
            distortion,
            flags=cv2.SOLVEPNP_IPPE_SQUARE,
        )
        if count == 0:
            return None
        order = np.argsort(np.asarray(errors).ravel())
        poses = [(np.asarray(tvecs[k], float).ravel(), cv2.Rodrigues(rvecs[k])[0]) for k in order]
        position, rotation = poses[0]
        if position[2] <= 0.0:
            return None
        return TagDetection(
            tag_id=tag_id,
            size=size,
            corners=corners,
            position=position,
            rotation=rotation,
            reprojection_error=float(np.ravel(errors)[order[0]]),
            alternative=poses[1] if len(poses) > 1 and poses[1][0][2] > 0.0 else None,
        )

    @staticmethod
    def refine_with_depth(
        detection: TagDetection, depth: np.ndarray, camera_matrix: np.ndarray
    ) -> TagDetection:
        """Correct the tag's orientation and range with a registered depth image (metres,
        NaN = no reading; ``camera_matrix`` the image's K).

        Of the square's two PnP poses the one whose face is nearer the depth's plane over the
        tag is kept (the better reprojection error alone picks a pose tilted tens of degrees
        off when the two errors are close). A small tag's PnP range is its least certain part
        (a 0.1 px corner error is ~0.5 % of its range); the depth camera measures the range
        directly. The position slides along its own viewing ray until its depth matches the
        median depth over the tag's inner half. Without valid depth the detection is
        unchanged.
        """
        centre = detection.corners.mean(axis=0)
        inner = centre + 0.5 * (detection.corners - centre)
        mask = np.zeros(depth.shape[:2], np.uint8)
        cv2.fillConvexPoly(mask, np.round(inner).astype(np.int32), 1)
        rows, columns = np.nonzero(mask)
        values = depth[rows, columns]
        valid = np.isfinite(values)
        if valid.sum() < 4 or detection.position[2] <= 0:
            return detection
        position, rotation = detection.position, detection.rotation
        if detection.alternative is not None and valid.sum() >= MIN_PLANE_POINTS:
            normal = _plane_normal(camera_matrix, columns[valid], rows[valid], values[valid])
            other_position, other_rotation = detection.alternative
            if abs(normal @ other_rotation[:, 2]) > abs(normal @ rotation[:, 2]):
                position, rotation = other_position, other_rotation
        # The tag plane's depth at the centre pixel, from the median over the inner area: on
        # a tilted tag the median pixel is the centre's, as depth varies linearly over it.
        scale = float(np.median(values[valid])) / position[2]
        return TagDetection(
            detection.tag_id,
            detection.size,
            detection.corners,
            position * scale,
            rotation,
            detection.reprojection_error,
        )

    @staticmethod
    def draw(
        image_rgb: np.ndarray, detections: list[TagDetection], camera_matrix: np.ndarray
    ) -> np.ndarray:
        """A copy of the image with each tag's outline, id and axes drawn (for humans)."""
        canvas = image_rgb.copy()
        for detection in detections:
            cv2.polylines(canvas, [detection.corners.astype(np.int32)], True, (0, 255, 0), 1)
            rvec, _ = cv2.Rodrigues(detection.rotation)
            cv2.drawFrameAxes(
                canvas, camera_matrix, np.zeros(5), rvec, detection.position, detection.size / 2
            )
            x, y = detection.corners[0]
            cv2.putText(
                canvas,
                str(detection.tag_id),
                (int(x), int(y) - 4),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.5,
                (255, 255, 0),
                1,
            )
        return canvas
