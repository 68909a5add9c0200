"""ObstaclesDetector on the live laser: ``/scan`` through tf into the map frame, circles per
scan (operations.obstacles_detector), merged over several scans. Used by the navigation server
after each goal and by Node A's DeliveryTablesDetector; ScanStream also gives Node C its scans."""

from __future__ import annotations

import threading
from collections import deque

import numpy as np
import rospy
from sensor_msgs.msg import LaserScan

from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup
from tiago_routine.operations.obstacles_detector import ObstaclesSettings, circles_in_scan, merge
from tiago_routine.util.circle import Circle
from tiago_routine.util.conversions import from_transform
from tiago_routine.util.names import MAP_FRAME, SCAN_TOPIC
from tiago_routine.util.planar import scan_points, transform_points

SCAN_TIMEOUT = 5.0  # s (wall) per scan


class ScanBuffer:
    """The last ``keep`` scans, and a wait for fresh ones (tf2's Buffer to ScanStream's
    listener: fed by hand, it needs no master)."""

    def __init__(self, keep: int) -> None:
        self._scans: deque[LaserScan] = deque(maxlen=keep)
        self._arrived = threading.Condition()

    def add(self, scan: LaserScan) -> None:
        with self._arrived:
            if self._scans and scan.header.stamp < self._scans[-1].header.stamp:
                self._scans.clear()  # sim time moved back (a restart): the rest are stale
            self._scans.append(scan)
            self._arrived.notify_all()

    def latest_scans(self, count: int, until: rospy.Time) -> list[LaserScan]:
        """The last ``count`` scans stamped at ``until`` or before (fewer if it holds fewer)."""
        with self._arrived:
            return [scan for scan in self._scans if scan.header.stamp <= until][-count:]

    def next_scans(
        self, count: int, since: rospy.Time, timeout: float = SCAN_TIMEOUT
    ) -> list[LaserScan]:
        """The first ``count`` scans stamped at ``since`` or later (at most ``keep``);
        ``timeout`` wall s for each. Raises RuntimeError without them."""
        with self._arrived:
            while True:
                fresh = [scan for scan in self._scans if scan.header.stamp >= since]
                if len(fresh) >= count:
                    return fresh[:count]
                if not self._arrived.wait(timeout):
                    raise RuntimeError(f"no {SCAN_TOPIC} within {timeout} s")


class ScanStream(ScanBuffer):
    """A ScanBuffer fed by ``/scan`` through one subscription for the node's life: a wait for
    fresh scans pays no connection (a subscription per detection paid it after every
    navigation goal)."""

    def __init__(self, keep: int) -> None:
        super().__init__(keep)
        self._subscriber = rospy.Subscriber(SCAN_TOPIC, LaserScan, self.add, queue_size=1)


def scan_circles(
    tf_buffer,
    wall_distance,
    settings: ObstaclesSettings,
    stream: ScanBuffer,
    arrived: rospy.Time | None = None,
) -> list[Circle]:
    """The movable obstacles in ``settings.scans`` scans (map frame), merged, each scan through
    tf at its own stamp. With ``arrived`` (when a navigation goal succeeded) the last scans
    before it: the settle's and the approach's last, already in the buffer, so the result
    waits for no new scan (or, fewer there, the scans from ``settings.standing`` before it);
    without it the next scans (the robot stands still). Raises RuntimeError naming the
    missing scan or transform."""
    if arrived is None:
        scans = stream.next_scans(settings.scans, rospy.Time.now())
    else:
        scans = stream.latest_scans(settings.scans, arrived)
        if len(scans) < settings.scans:  # a buffer emptied by a restart
            since = arrived - rospy.Duration(settings.standing)
            scans = stream.next_scans(settings.scans, since)
    per_scan = []
    for scan in scans:
        try:
            laser = from_transform(
                lookup(tf_buffer, MAP_FRAME, scan.header.frame_id, scan.header.stamp, 0.5)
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
