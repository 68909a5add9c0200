"""DeliveryTablesDetector (the original's extra part): where the delivery tables stand, from
the laser, and which colour each has, from the camera.

Positions: ObstaclesDetector's circles (map frame) whose radius is a delivery table's.
Colours: each table's axis is projected into the camera image (camera_info + tf) with the head
pointed at it, and the patch around it is classified in HSV; the three colours are then assigned
one-to-one (Hungarian method on the colour fractions), which also drops an extra circle (a cone
of about the same radius is not coloured). The original instead sorted the tables by x and the
colour blobs by image column, which needs all three in one view and in a row.
The pure functions take numbers; DeliveryTablesDetector wires them to the head and camera.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np
import rospy
from geometry_msgs.msg import PointStamped
from scipy.optimize import linear_sum_assignment
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import CameraInfo, Image

from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup
from tiago_routine.errors import TiagoRoutineError
from tiago_routine.util.circle import Circle
from tiago_routine.util.names import BASE_FRAME, MAP_FRAME, RGB_INFO_TOPIC, RGB_TOPIC
from tiago_routine.util.planar import from_transform
from tiago_routine.util.settings import from_section

SAME_SPOT = 0.3  # m: looks from robot positions this near see a table alike


class DeliveryTablesError(TiagoRoutineError):
    """The delivery tables or their colours could not be told apart."""


@dataclass(frozen=True)
class TablesSettings:
    radius: float = 0.21  # a delivery table's (room.yaml)
    radius_tolerance: float = 0.02  # circles within this of ``radius`` are candidates
    # ... and within this when those are too few: a far table's fit is off by more (0.233 m at
    # 4.1 m in bench seed 6: five more looks); a cone let in is told apart by its colour
    loose_tolerance: float = 0.04
    merge_distance: float = 0.15  # circles nearer than this are one table
    sample_heights: tuple[float, ...] = (0.2, 0.35, 0.5)  # m: points of the axis projected
    patch_half: int = 6  # px around each projected point
    min_saturation: int = 90  # OpenCV HSV, 0-255
    min_value: int = 40
    # OpenCV hue (0-180) ranges of each colour.
    hues: dict = field(
        default_factory=lambda: {
            "red": [[0, 10], [170, 180]],
            "green": [[40, 85]],
            "blue": [[100, 130]],
        }
    )
    min_fraction: float = 0.5  # of a patch's pixels in the assigned colour
    looks: int = 2  # images per table before giving up on its colour
    max_bearing: float = 1.1  # rad off the robot's heading the head looks (pan limit 1.31)
    # rad the aim may miss a table by: its patch is found by projection, it need only be in view
    # (a table 0.7 m ahead lies 1.5 deg below the head's tilt limit)
    aim_tolerance: float = 0.17
    timeout: float = 10.0  # wall s for an image after the head moved

    @classmethod
    def from_config(cls, config: dict) -> TablesSettings:
        return from_section(cls, config)


def table_candidates(
    circles: list[Circle], settings: TablesSettings, needed: int = 0
) -> list[Circle]:
    """The circles of a delivery table's radius, duplicates (seen from two headings) merged
    into their mean; when fewer than ``needed``, those within ``loose_tolerance`` of it."""
    found = _within(circles, settings, settings.radius_tolerance)
    if len(found) < needed:
        found = _within(circles, settings, settings.loose_tolerance)
    return found


def _within(circles: list[Circle], settings: TablesSettings, tolerance: float) -> list[Circle]:
    kept: list[list[Circle]] = []
    for circle in circles:
        if abs(circle.radius - settings.radius) > tolerance:
            continue
        for group in kept:
            if math.hypot(group[0].x - circle.x, group[0].y - circle.y) < settings.merge_distance:
                group.append(circle)
                break
        else:
            kept.append([circle])
    return [
        Circle(
            float(np.mean([c.x for c in g])),
            float(np.mean([c.y for c in g])),
            float(np.mean([c.radius for c in g])),
        )
        for g in kept
    ]


def project(points_camera: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Pixels (u, v) of points in the optical frame (z forward); NaN for points behind."""
    points = np.atleast_2d(points_camera).astype(float)
    pixels = np.full((len(points), 2), np.nan)
    ahead = points[:, 2] > 1e-6
    homogeneous = (k @ points[ahead].T).T
    pixels[ahead] = homogeneous[:, :2] / homogeneous[:, 2:3]
    return pixels


def colour_fractions(
    rgb: np.ndarray, pixels: np.ndarray, settings: TablesSettings
) -> dict[str, float]:
    """Fraction of the patches' pixels (around each pixel in ``pixels``) in each colour."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
    height, width = hsv.shape[:2]
    h = settings.patch_half
    patches = []
    for u, v in pixels:
        if not (np.isfinite(u) and np.isfinite(v)):
            continue
        u, v = round(float(u)), round(float(v))
        if h <= u < width - h and h <= v < height - h:
            patches.append(hsv[v - h : v + h + 1, u - h : u + h + 1].reshape(-1, 3))
    if not patches:
        return dict.fromkeys(settings.hues, 0.0)
    pixels_hsv = np.concatenate(patches)
    vivid = (pixels_hsv[:, 1] >= settings.min_saturation) & (pixels_hsv[:, 2] >= settings.min_value)
    fractions = {}
    for colour, ranges in settings.hues.items():
        inside = np.zeros(len(pixels_hsv), bool)
        for low, high in ranges:
            inside |= (pixels_hsv[:, 0] >= low) & (pixels_hsv[:, 0] <= high)
        fractions[colour] = float(np.mean(inside & vivid))
    return fractions


def assign_colours(
    scores: list[dict[str, float]], colours: list[str], min_fraction: float
) -> dict[str, int]:
    """Each colour to a different candidate (index into ``scores``), maximizing the summed
    fractions; raises DeliveryTablesError naming what is missing or unsure."""
    if len(scores) < len(colours):
        raise DeliveryTablesError(
            f"{len(scores)} delivery table(s) found by the laser, {len(colours)} needed"
        )
    matrix = np.array([[s.get(c, 0.0) for c in colours] for s in scores])
    rows, cols = linear_sum_assignment(-matrix)
    assignment = {colours[c]: int(r) for r, c in zip(rows, cols, strict=True)}
    unsure = [
        f"{colour} ({matrix[index, colours.index(colour)]:.0%} at candidate {index})"
        for colour, index in assignment.items()
        if matrix[index, colours.index(colour)] < min_fraction
    ]
    if unsure:
        raise DeliveryTablesError(
            "unsure of the colours: " + ", ".join(unsure) + f"; fractions {np.round(matrix, 2)}"
        )
    return assignment


def tell_colours(
    candidates: list[Circle],
    offsets: list[float],
    look: Callable[[Circle], dict[str, float]],
    colours: list[str],
    min_fraction: float,
    max_bearing: float,
) -> dict[str, int]:
    """Each colour's candidate (index), looking (``look``: its colour fractions) at those
    within the head's reach first (``offsets``: bearing off the robot's heading; beyond
    ``max_bearing`` the base must turn) and stopping once the colours are told one-to-one:
    an extra circle (a cone behind) is then not faced at all. Raises DeliveryTablesError
    when every candidate has been looked at and they still are not."""
    order = sorted(
        range(len(candidates)), key=lambda i: (abs(offsets[i]) > max_bearing, offsets[i])
    )
    scores: dict[int, dict[str, float]] = {}
    for index in order:
        scores[index] = look(candidates[index])
        if len(scores) < len(colours):
            continue
        looked = list(scores)
        try:
            assignment = assign_colours([scores[i] for i in looked], colours, min_fraction)
        except DeliveryTablesError:
            if len(scores) == len(candidates):
                raise
            continue
        return {colour: looked[row] for colour, row in assignment.items()}
    return assign_colours([], colours, min_fraction)  # fewer candidates than colours: raises


class DeliveryTablesDetector:
    """Colours of laser-found tables: points the head at each and classifies what it sees.
    A table behind the robot (beyond the head's pan) is faced first with ``turn_to(yaw)``
    (the base turning on the spot)."""

    def __init__(
        self,
        head,
        tf_buffer,
        settings: TablesSettings,
        colours: list[str],
        turn_to: Callable[[float], None],
    ) -> None:
        self.head = head
        self.tf = tf_buffer
        self.settings = settings
        self.colours = colours
        self.turn_to = turn_to
        # (table, robot position, fractions) of every look: a colour told stays told, and what
        # a look could not tell it cannot tell from the same spot either (the cone behind the
        # robot faced three times from one spot in bench seed 2: 2-3 s a turn)
        self._looks: list[tuple[Circle, tuple[float, float], dict[str, float]]] = []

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
        x, y, yaw = self._robot()
        offsets = [math.remainder(math.atan2(c.y - y, c.x - x) - yaw, math.tau) for c in candidates]
        assignment = tell_colours(
            candidates, offsets, self._look, self.colours, self.settings.min_fraction,
            self.settings.max_bearing,
        )  # fmt: skip
        return {colour: candidates[index] for colour, index in assignment.items()}

    def _robot(self) -> tuple[float, float, float]:
        try:
            return from_transform(lookup(self.tf, MAP_FRAME, BASE_FRAME, rospy.Time(0), 2.0))
        except TF_ERRORS as error:
            raise DeliveryTablesError(
                f"no transform {MAP_FRAME} -> {BASE_FRAME}: {error}"
            ) from error

    def _look(self, table: Circle) -> dict[str, float]:
        """The colour fractions at the table's axis, best of ``looks`` images (the base
        turned to face it first when it is beyond the head's reach); those of an earlier look
        of a table at the same place (``merge_distance``) that told its colour, or that did
        not from where the robot stands (within SAME_SPOT)."""
        x, y, yaw = self._robot()
        for looked, (lx, ly), fractions in self._looks:
            same_table = math.hypot(looked.x - table.x, looked.y - table.y)
            if same_table < self.settings.merge_distance and (
                max(fractions.values()) >= self.settings.min_fraction
                or math.hypot(lx - x, ly - y) < SAME_SPOT
            ):
                return fractions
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
            camera = _apply(transform, points)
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
        self._looks.append((table, (x, y), best))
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


def _apply(transform, points: np.ndarray) -> np.ndarray:
    """Points through a geometry_msgs/TransformStamped (target <- source)."""
    t, q = transform.transform.translation, transform.transform.rotation
    rotation = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    return points @ rotation.T + np.array([t.x, t.y, t.z])
