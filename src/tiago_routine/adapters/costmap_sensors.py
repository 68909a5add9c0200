"""move_base's costmap and its sensor feed (costmap_2d's static, obstacle and voxel layers'
subscriptions): the costmap is made from ``/map``; ``/scan`` marks and clears it, every scan
while the base drives and one every ``idle_scan_period`` otherwise (a still robot's scans mark
the same cells: ray clearing is most of this node's time at rest); the decimated depth stream
marks it while the base drives (frames taken with the head still; points
between ``camera_height_band`` above the floor, projected down: the pick-up table's top,
which the laser's plane passes under)."""

from __future__ import annotations

import threading

import numpy as np
import rospy
import tf2_ros
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import CameraInfo, Image, LaserScan

from tiago_routine.adapters.tf_lookup import TF_ERRORS, camera_steady, lookup
from tiago_routine.models.occupancy_grid import grid_from_message
from tiago_routine.operations.costmap import Costmap, CostmapSettings
from tiago_routine.util.conversions import from_transform, transform_points3d
from tiago_routine.util.depth_image import binned_camera_matrix, depth_points
from tiago_routine.util.names import (
    BASE_FRAME,
    DECIMATED_DEPTH_INFO_TOPIC,
    DECIMATED_DEPTH_TOPIC,
    MAP_FRAME,
    SCAN_TOPIC,
)
from tiago_routine.util.planar import scan_points, transform_points

SELF_FILTER = 0.1  # m beyond the robot's radius: camera points this near are the robot itself
TF_TIMEOUT = 0.3  # s (wall)


class CostmapSensors:
    """``costmap`` (None before ``/map``), marked by the sensors under ``lock``."""

    def __init__(self, config: dict, settings: CostmapSettings, tf_buffer: tf2_ros.Buffer) -> None:
        costmap = config["costmap"]
        self.settings = settings
        self.height_band = tuple(costmap["camera_height_band"])
        self.camera_range = float(costmap["camera_range"])
        self.camera_stride = int(costmap["camera_stride"])
        self.idle_scan_period = float(costmap["idle_scan_period"])
        self._last_scan_marked: rospy.Time | None = None
        self.tf_buffer = tf_buffer
        self.lock = threading.Lock()
        self.costmap: Costmap | None = None
        self.camera_matrix: np.ndarray | None = None
        self._depth_sub = None
        rospy.Subscriber("/map", OccupancyGrid, self._on_map, queue_size=1)
        rospy.Subscriber(SCAN_TOPIC, LaserScan, self._on_scan, queue_size=1)
        rospy.Subscriber(DECIMATED_DEPTH_INFO_TOPIC, CameraInfo, self._on_info)

    def driving(self, on: bool) -> None:
        """While a goal drives the base: every scan marks, and the depth stream; otherwise
        scans at the idle period and no depth frames (they then cost the simulator and this
        node nothing)."""
        if on and self._depth_sub is None:
            self._depth_sub = rospy.Subscriber(
                DECIMATED_DEPTH_TOPIC, Image, self._on_depth, queue_size=1, buff_size=2**22
            )
        elif not on and self._depth_sub is not None:
            self._depth_sub.unregister()
            self._depth_sub = None

    def pose(self, frame: str, stamp: rospy.Time) -> tuple | None:
        """``frame``'s (x, y, yaw) in the map at ``stamp``; None without the transform."""
        try:
            return from_transform(lookup(self.tf_buffer, MAP_FRAME, frame, stamp, TF_TIMEOUT))
        except TF_ERRORS:
            return None

    def _on_map(self, message: OccupancyGrid) -> None:
        with self.lock:
            self.costmap = Costmap(grid_from_message(message), self.settings)
        rospy.loginfo("move_base: costmap %dx%d", message.info.width, message.info.height)

    def _on_info(self, info: CameraInfo) -> None:
        self.camera_matrix = binned_camera_matrix(
            info.K, info.binning_x, info.binning_y, (info.roi.x_offset, info.roi.y_offset)
        )

    def _on_scan(self, scan: LaserScan) -> None:
        if self.costmap is None:
            return
        driving = self._depth_sub is not None  # subscribed while a goal drives (``driving``)
        if not driving and self._marked_within_idle_period(scan.header.stamp):
            return
        laser = self.pose(scan.header.frame_id, scan.header.stamp)
        if laser is None:
            return
        ranges = np.asarray(scan.ranges, float)
        no_hit = ~np.isfinite(ranges)
        ranges = np.where(no_hit, self.settings.laser_clear_range + 1.0, ranges)
        points = transform_points(laser, scan_points(ranges, scan.angle_min, scan.angle_increment))
        with self.lock:
            self.costmap.mark_laser(laser[:2], points[~no_hit], misses=points[no_hit])
        self._last_scan_marked = scan.header.stamp

    def _marked_within_idle_period(self, stamp: rospy.Time) -> bool:
        last = self._last_scan_marked  # a clock that went back (a reset) counts as long ago
        return last is not None and last <= stamp < last + rospy.Duration(self.idle_scan_period)

    def _on_depth(self, depth: Image) -> None:
        if self.costmap is None or self.camera_matrix is None or depth.encoding != "32FC1":
            return
        if not camera_steady(
            self.tf_buffer, BASE_FRAME, depth.header.frame_id, depth.header.stamp, TF_TIMEOUT
        ):
            return  # tf may put a turning head's frame where it was not (tf_lookup)
        try:
            transform = lookup(
                self.tf_buffer, MAP_FRAME, depth.header.frame_id, depth.header.stamp, TF_TIMEOUT
            )
        except TF_ERRORS:
            return
        image = np.frombuffer(depth.data, np.float32).reshape(depth.height, depth.width)
        points = depth_points(image, self.camera_matrix, self.camera_stride, self.camera_range)
        world = transform_points3d(transform.transform, points)
        band = (world[:, 2] > self.height_band[0]) & (world[:, 2] < self.height_band[1])
        base = self.pose(BASE_FRAME, depth.header.stamp)
        if base is not None:
            near = np.hypot(world[:, 0] - base[0], world[:, 1] - base[1])
            band &= near > self.settings.robot_radius + SELF_FILTER
        with self.lock:
            self.costmap.mark_camera(world[band, :2])
