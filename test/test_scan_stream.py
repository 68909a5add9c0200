"""The scan buffer's wait for fresh scans, fed by hand (no master)."""

from __future__ import annotations

import threading

import pytest
import rospy
from sensor_msgs.msg import LaserScan

from tiago_routine.adapters.scan_obstacles import ScanBuffer


def scan(stamp: float) -> LaserScan:
    message = LaserScan()
    message.header.stamp = rospy.Time.from_sec(stamp)
    return message


def stream(keep: int) -> ScanBuffer:
    return ScanBuffer(keep)


def stamps(scans) -> list[float]:
    return [round(s.header.stamp.to_sec(), 3) for s in scans]


def test_only_scans_stamped_since_the_request_count_and_the_wait_ends_when_enough_came():
    fed = stream(keep=3)
    for t in (1.0, 1.1, 1.2):
        fed.add(scan(t))
    feeder = threading.Timer(0.05, lambda: [fed.add(scan(t)) for t in (1.3, 1.4)])
    feeder.start()
    assert stamps(fed.next_scans(3, rospy.Time.from_sec(1.15))) == [1.2, 1.3, 1.4]
    feeder.join()


def test_the_latest_scans_are_the_last_ones_up_to_the_instant_asked_for():
    fed = stream(keep=5)
    for t in (1.0, 1.1, 1.2, 1.3, 1.4):
        fed.add(scan(t))
    assert stamps(fed.latest_scans(3, rospy.Time.from_sec(1.35))) == [1.1, 1.2, 1.3]
    assert stamps(fed.latest_scans(3, rospy.Time.from_sec(1.05))) == [1.0]  # fewer held


def test_no_fresh_scans_raise_with_the_topic():
    fed = stream(keep=2)
    fed.add(scan(1.0))
    with pytest.raises(RuntimeError, match=r"/scan within 0\.05 s"):
        fed.next_scans(2, rospy.Time.from_sec(0.5), timeout=0.05)


def test_scans_from_before_a_sim_restart_are_dropped():
    fed = stream(keep=3)
    for t in (50.0, 50.1):
        fed.add(scan(t))
    fed.add(scan(0.2))  # sim time started again
    fed.add(scan(0.3))
    assert stamps(fed.next_scans(2, rospy.Time.from_sec(0.1))) == [0.2, 0.3]
