"""localization: map -> odom on /tf (AMCL's role) by matching each scan to the map's walls
(``/localization_map``, the walls finer than ``/map``; operations.scan_matcher), with the
pose estimate and its covariance on ``/amcl_pose``.

The initial pose comes from ``~initial_pose`` [x, y, yaw] (config default) or
``/initialpose``. A scan whose fit has too few beams on walls does not move the estimate
(odometry carries it) and is reported, throttled, as lost; ``~status`` (std_msgs/String)
says "tracking" or "lost: <why>".
"""

from __future__ import annotations

import threading
import time

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseWithCovarianceStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from tiago_routine.adapters.direct_publisher import direct_publisher
from tiago_routine.adapters.tf_lookup import TF_ERRORS, lookup
from tiago_routine.models.occupancy_grid import grid_from_message
from tiago_routine.operations.scan_matcher import ScanMatcher, ScanMatcherSettings, moved_enough
from tiago_routine.util.conversions import from_transform, set_pose, yaw_of
from tiago_routine.util.names import BASE_FRAME, MAP_FRAME, ODOM_FRAME, SCAN_TOPIC
from tiago_routine.util.navigation_config import load_navigation_config
from tiago_routine.util.planar import compose, inverse, transform_points

TF_RATE = 20.0  # Hz (sim): map -> odom is re-sent between scans
TF_TIMEOUT = 0.3  # s (wall)
# wall s after a simulator restart when scans wait and then the tf buffer is cleared once more:
# the dead simulator's last transforms may still arrive after tf's own clear, and a lookup mixed
# both (map -> odom 1.4 m off, bridge_restart.test)
RESTART_DRAIN_S = 1.0
SETTLE_ITERATIONS = 3  # fits of the first scan after an initial pose (the guess may be cm off)


class Localization:
    def __init__(self) -> None:
        config = load_navigation_config()["localization"]
        self.settings = ScanMatcherSettings.from_config(load_navigation_config())
        initial = rospy.get_param("~initial_pose", config["initial_pose"])
        self.tolerance = rospy.Duration(float(config["transform_tolerance"]))
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        # tf2_ros's TransformBroadcaster queues: a thread and a GIL hand-over a /tf reader
        self.tf_pub = direct_publisher("/tf", TFMessage)
        self.pose_pub = rospy.Publisher("/amcl_pose", PoseWithCovarianceStamped, queue_size=2)
        self.status_pub = rospy.Publisher("~status", String, queue_size=1, latch=True)
        self.lock = threading.Lock()
        self.map_to_odom: tuple | None = None
        self.pending_initial: tuple | None = tuple(float(v) for v in initial)
        self.laser_in_base: tuple | None = None
        self.fitted_at: tuple | None = None  # odom -> base_footprint at the last fit
        self.matcher: ScanMatcher | None = None
        self.last_sent = rospy.Time(0)
        self.last_scan: rospy.Time | None = None
        self.restarted_at: float | None = None  # wall s of a simulator restart being drained
        rospy.Subscriber("/localization_map", OccupancyGrid, self.on_map, queue_size=1)
        rospy.Subscriber("/initialpose", PoseWithCovarianceStamped, self.on_initial_pose)
        rospy.Subscriber(SCAN_TOPIC, LaserScan, self.on_scan, queue_size=1)
        # reset: a restarted simulator (sim time moving back) must not stop the timer
        rospy.Timer(rospy.Duration(1.0 / TF_RATE), self.publish_transform, reset=True)

    def on_map(self, message: OccupancyGrid) -> None:
        self.matcher = ScanMatcher(grid_from_message(message), self.settings)
        rospy.loginfo("localization: map %dx%d received", message.info.width, message.info.height)

    def on_initial_pose(self, message: PoseWithCovarianceStamped) -> None:
        p = message.pose.pose
        with self.lock:
            self.pending_initial = (p.position.x, p.position.y, yaw_of(p.orientation))
        rospy.loginfo("localization: initial pose %s", np.round(self.pending_initial, 3))

    def _lookup(self, target: str, source: str, stamp: rospy.Time) -> tuple | None:
        try:
            return from_transform(lookup(self.tf_buffer, target, source, stamp, TF_TIMEOUT))
        except TF_ERRORS as error:
            rospy.logwarn_throttle(5.0, "localization: no %s -> %s: %s", target, source, error)
            return None

    def _draining(self, stamp: rospy.Time) -> bool:
        """True while a simulator restart's old transforms may still come in (the restart
        seen as a scan stamped before the last one)."""
        if self.last_scan is not None and stamp < self.last_scan:
            self.restarted_at = time.monotonic()
        self.last_scan = stamp
        if self.restarted_at is None:
            return False
        if time.monotonic() - self.restarted_at < RESTART_DRAIN_S:
            return True
        self.tf_buffer.clear()
        self.restarted_at = None
        return True

    def on_scan(self, scan: LaserScan) -> None:
        if self._draining(scan.header.stamp):
            return
        if self.matcher is None:
            rospy.logwarn_throttle(5.0, "localization: waiting for /localization_map")
            return
        if self.laser_in_base is None:
            self.laser_in_base = self._lookup(BASE_FRAME, scan.header.frame_id, rospy.Time(0))
            if self.laser_in_base is None:
                return
        odom_to_base = self._lookup(ODOM_FRAME, BASE_FRAME, scan.header.stamp)
        if odom_to_base is None:
            return
        if self.pending_initial is None and not moved_enough(
            self.fitted_at, odom_to_base, self.settings
        ):
            return
        self.fitted_at = odom_to_base
        points = transform_points(
            self.laser_in_base,
            self.matcher.beam_points(scan.ranges, scan.angle_min, scan.angle_increment),
        )
        with self.lock:
            iterations = 1
            if self.pending_initial is not None:
                self.map_to_odom = compose(self.pending_initial, inverse(odom_to_base))
                self.pending_initial = None
                iterations = SETTLE_ITERATIONS
            for _ in range(iterations):
                predicted = compose(self.map_to_odom, odom_to_base)
                fit = self.matcher.fit(points, predicted)
                if fit.lost:
                    break
                self.map_to_odom = compose(fit.pose, inverse(odom_to_base))
        if fit.lost:
            reason = (
                f"lost: only {fit.inlier_fraction:.0%} of the beams lie on mapped walls "
                f"(need {self.settings.min_inlier_fraction:.0%}); odometry carries the pose"
            )
            rospy.logwarn_throttle(5.0, "localization: %s", reason)
            self.status_pub.publish(reason)
        else:
            self.status_pub.publish("tracking")
        self.publish_pose(fit, scan.header.stamp)

    def publish_pose(self, fit, stamp: rospy.Time) -> None:
        message = PoseWithCovarianceStamped()
        message.header.frame_id, message.header.stamp = MAP_FRAME, stamp
        set_pose(message.pose.pose, fit.pose)
        covariance = np.zeros((6, 6))
        index = [0, 1, 5]
        covariance[np.ix_(index, index)] = fit.covariance
        message.pose.covariance = covariance.ravel().tolist()
        self.pose_pub.publish(message)

    def publish_transform(self, _event) -> None:
        with self.lock:
            if self.map_to_odom is None:
                return
            x, y, yaw = self.map_to_odom
        transform = TransformStamped()
        transform.header.frame_id, transform.child_frame_id = MAP_FRAME, ODOM_FRAME
        # Future-dated as amcl does, so lookups at "now" succeed between updates.
        transform.header.stamp = rospy.Time.now() + self.tolerance
        if transform.header.stamp + self.tolerance < self.last_sent:
            rospy.logwarn("localization: sim time moved back (the simulator restarted)")
            self.last_sent = rospy.Time(0)
        if transform.header.stamp <= self.last_sent:
            return  # sim time has not moved since the last one (tf2 would warn)
        self.last_sent = transform.header.stamp
        transform.transform.translation.x, transform.transform.translation.y = x, y
        transform.transform.rotation.z = float(np.sin(yaw / 2))
        transform.transform.rotation.w = float(np.cos(yaw / 2))
        self.tf_pub.publish(TFMessage(transforms=[transform]))


def main() -> None:
    rospy.init_node("localization")
    Localization()
    rospy.loginfo("localization: ready (scan matching on /localization_map)")
    rospy.spin()
