"""ScanStream's wait for fresh scans, fed by hand (no master)."""

from __future__ import annotations

import threading

import pytest
import rospy
from sensor_msgs.msg import LaserScan

from tiago_routine.adapters import scan_obstacles
from tiago_routine.adapters.scan_obstacles import ScanStream


def scan(stamp: float) -> LaserScan:
    message = LaserScan()
    message.header.stamp = rospy.Time.from_sec(stamp)
    return message


def stream(keep: int) -> ScanStream:
    fed = ScanStream.__new__(ScanStream)  # no subscription: scans come through _on_scan
    fed._scans = scan_obstacles.deque(maxlen=keep)
    fed._arrived = threading.Condition()
    return fed


def stamps(scans) -> list[float]:
    return [round(s.header.stamp.to_sec(), 3) for s in scans]


def test_only_scans_stamped_since_the_request_count_and_the_wait_ends_when_enough_came():
    fed = stream(keep=3)
    for t in (1.0, 1.1, 1.2):
        fed._on_scan(scan(t))
    feeder = threading.Timer(0.05, lambda: [fed._on_scan(scan(t)) for t in (1.3, 1.4)])
    feeder.start()
    assert stamps(fed.next_scans(3, rospy.Time.from_sec(1.15))) == [1.2, 1.3, 1.4]
    feeder.join()


def test_no_fresh_scans_raise_with_the_topic(monkeypatch):
    monkeypatch.setattr(scan_obstacles, "SCAN_TIMEOUT", 0.05)
    fed = stream(keep=2)
    fed._on_scan(scan(1.0))
    with pytest.raises(RuntimeError, match="/scan"):
        fed.next_scans(2, rospy.Time.from_sec(0.5))


def test_scans_from_before_a_sim_restart_are_dropped():
    fed = stream(keep=3)
    for t in (50.0, 50.1):
        fed._on_scan(scan(t))
    fed._on_scan(scan(0.2))  # sim time started again
    fed._on_scan(scan(0.3))
    assert stamps(fed.next_scans(2, rospy.Time.from_sec(0.1))) == [0.2, 0.3]
