"""ObstaclesDetector on the live laser: ``/scan`` through tf into the map frame, circles per
scan (operations.obstacles_detector), merged over several scans. Used by the navigation server
after each goal and by Node A's DeliveryTablesDetector."""

from __future__ import annotations

import threading

import numpy as np
import rospy
from sensor_msgs.msg import LaserScan

from tiago_routine.operations.obstacles_detector import ObstaclesSettings, circles_in_scan, merge
from tiago_routine.util.circle import Circle
from tiago_routine.util.planar import from_transform, scan_points, transform_points
from tiago_routine.util.tf_lookup import TF_ERRORS, lookup

MAP_FRAME = "map"
SCAN_TIMEOUT = 5.0  # s (wall) per scan


def scan_circles(tf_buffer, wall_distance, settings: ObstaclesSettings) -> list[Circle]:
    """The movable obstacles in ``settings.scans`` scans (map frame), merged; the robot stands
    still. Raises RuntimeError naming the missing scan or transform."""
    per_scan = []
    for scan in _next_scans(settings.scans):
        try:
            # The robot stands still: the latest transform is the scan's.
            laser = from_transform(
                lookup(tf_buffer, MAP_FRAME, scan.header.frame_id, rospy.Time(0), 0.5)
            )
        except TF_ERRORS as error:
            raise RuntimeError(f"no transform map -> {scan.header.frame_id}: {error}") from error
        ranges = np.asarray(scan.ranges, float)
        valid = np.isfinite(ranges) & (ranges < settings.max_range)
        points = transform_points(
            laser, scan_points(ranges, scan.angle_min, scan.angle_increment)[valid]
        )
        per_scan.append(circles_in_scan(points, wall_distance, settings))
    return merge(per_scan)


def _next_scans(count: int) -> list[LaserScan]:
    """The next ``count`` scans, through one subscription (a wait_for_message per scan paid
    the connection each time: 0.5-1 s a goal); SCAN_TIMEOUT wall s for each."""
    scans: list[LaserScan] = []
    arrived = threading.Event()

    def on_scan(scan: LaserScan) -> None:
        scans.append(scan)
        arrived.set()

    subscriber = rospy.Subscriber("/scan", LaserScan, on_scan, queue_size=count)
    try:
        while len(scans) < count:
            if not arrived.wait(SCAN_TIMEOUT):
                raise RuntimeError(f"no /scan within {SCAN_TIMEOUT} s")
            arrived.clear()
    finally:
        subscriber.unregister()
    return scans[:count]
