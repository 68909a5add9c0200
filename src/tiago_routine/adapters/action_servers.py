"""actionlib servers that outlive a restarted simulator."""

from __future__ import annotations

import rospy


def keep_status_through_clock_jumps(server) -> None:
    """actionlib's ActionServer publishes its status on a rospy.Timer that dies when sim time
    moves back (a restarted simulator); without its status a client cannot tell a live
    server from a dead one. Replace it with one that survives the jump. ``server`` is a
    SimpleActionServer, started."""
    inner = server.action_server
    if inner.status_timer is None:  # status publishing is off (actionlib_status_frequency 0)
        return
    inner.status_timer.shutdown()
    inner.status_timer = rospy.Timer(
        rospy.Duration(1.0 / inner.status_frequency), inner.publish_status_async, reset=True
    )
