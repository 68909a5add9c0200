"""actionlib servers whose status publishing costs nothing between publishes and outlives a
restarted simulator."""

from __future__ import annotations

import threading
import time

import rospy


class _WallTimer:
    """Calls ``callback(None)`` (rospy.Timer's callbacks take an event) every ``period`` wall
    seconds on a daemon thread, until ``shutdown`` (rospy.Timer's, which actionlib's ``stop``
    calls) or rospy's."""

    def __init__(self, period: float, callback, name: str) -> None:
        self._period = period
        self._callback = callback
        self._stopped = threading.Event()
        threading.Thread(target=self._run, name=name, daemon=True).start()

    def _run(self) -> None:
        next_time = time.monotonic()
        while not self._stopped.is_set() and not rospy.is_shutdown():
            next_time += self._period
            self._stopped.wait(max(0.0, next_time - time.monotonic()))
            if self._stopped.is_set() or rospy.is_shutdown():
                return
            try:
                self._callback(None)
            except rospy.ROSException:  # the node shut down between the check and the publish
                return

    def shutdown(self) -> None:
        self._stopped.set()


def publish_status_in_wall_time(server) -> None:
    """actionlib's ActionServer publishes its status from a rospy.Timer, in sim time. That
    timer dies when sim time moves back (a restarted simulator: a client then cannot tell a
    live server from a dead one), and its thread wakes at every /clock message, because
    rospy's sim-time sleep waits on the one condition each clock tick notifies: at the tests'
    real-time factor about 150 wake-ups a wall second a server, for five publishes. The same
    frequency in wall time instead, on a thread that sleeps until its next publish (goal
    transitions publish at once, as before). ``server`` is a SimpleActionServer, started."""
    inner = server.action_server
    if inner.status_timer is None:  # status publishing is off (actionlib_status_frequency 0)
        return
    inner.status_timer.shutdown()
    inner.status_timer = _WallTimer(
        1.0 / inner.status_frequency, inner.publish_status_async, f"{inner.ns}/status"
    )
